# A partner 0.9 times the observer's size (recall only).
recall:
  partner:
    scale: 0.9
