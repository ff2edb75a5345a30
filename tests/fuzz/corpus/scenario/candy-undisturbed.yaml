# "Don't steal my candy" without the human (paper sec. V): the humanoid picks up the cup from the
# right side of the table and places it at the centre, beside the obstacle. The behaviour and its
# parameters are in candy-behaviour.yaml.
name: candy-undisturbed
include: candy-behaviour.yaml
# No one comes near: the tracked hand (which the gaze MP can look at) stays 3 m away.
human_hand:
  waypoints: [{t: 0, position: [3.0, -2.0, 1.0]}]
