# "Don't steal my candy" (paper sec. V, Fig. 7): the humanoid picks up the cup from the right
# side of the table and places it at the table's middle, beside the obstacle, while a human hand
# reaches for the cup three times, each at a moment where another reaction is the right one:
#   1. while the right hand approaches the cup (cup on the right, not grasped): cover it with the
#      right hand;
#   2. while the cup is carried: retract it towards the body;
#   3. after it is placed in the middle: cover it with the left hand.
# After each disturbance the task resumes. Behaviour and parameters: candy-behaviour.yaml.
name: candy
include: candy-behaviour.yaml
parameters:
  duration: 36.0
# The hand comes from the far side of the table, stops about 25 cm from the cup, waits and leaves.
# Tracked with 5 mm noise; one 0.3 s dropout of the tracker during the second approach.
human_hand:
  radius: 0.05
  noise: 0.005
  seed: 7
  dropouts: [[13.0, 13.3]]
  waypoints:
    - {t: 0.0, position: [1.4, -0.8, 1.0]}
    - {t: 1.0, position: [1.4, -0.8, 1.0]}
    - {t: 2.0, position: [0.74, -0.32, 0.86]}   # 1: at the cup while the hand approaches it
    - {t: 4.0, position: [0.74, -0.32, 0.86]}
    - {t: 5.0, position: [1.4, -0.8, 1.0]}
    - {t: 11.5, position: [1.4, -0.8, 1.0]}
    - {t: 12.7, position: [0.68, -0.12, 1.0]}   # 2: beside the path of the carried cup
    - {t: 14.2, position: [0.68, -0.12, 1.0]}
    - {t: 15.2, position: [1.4, -0.8, 1.0]}
    - {t: 26.0, position: [1.4, 0.6, 1.0]}
    - {t: 27.2, position: [0.78, 0.05, 0.86]}   # 3: at the placed cup
    - {t: 29.5, position: [0.78, 0.05, 0.86]}
    - {t: 30.5, position: [1.4, 0.6, 1.0]}
