# A partner 1.1 times the observer's size (recall only).
recall:
  partner:
    scale: 1.1
