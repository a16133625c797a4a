# A partner whose arms wear the torso's grey (recall only:
# mns-drake recall --model RUN/model.npz scenarios/partners/grey_arms.yaml).
recall:
  partner:
    colours:
      "*_shoulder": [0.15, 0.15, 0.18, 1.0]
      "*_upper_arm": [0.15, 0.15, 0.18, 1.0]
      "*_forearm": [0.15, 0.15, 0.18, 1.0]
