# The "don't steal my candy" task of candy.yaml on the Aldebaran Romeo humanoid (31 DoF,
# models/robots/third_party/romeo_small_hulls.urdf): the same behaviour (candy-behaviour.yaml), the
# same table, cup, obstacle and human hand. What differs is this robot section, which binds the
# behaviour's frames, joint groups and poses to Romeo's links and joints, and the grasp: Romeo's
# hands have no finger joints, so it grasps by attachment.
include: candy.yaml
robot:
  urdf: ../robots/third_party/romeo_small_hulls.urdf
  # Romeo's arms (shoulder to grip point 0.48 m) are shorter than the humanoid's and its trunk only
  # turns: its fixed base (the pelvis) is 10 cm nearer the table and 0.80 m high, the legs hang free
  # (the scene has no floor). Rest pose (r_rest, l_rest): grip points at about (0.44, +-0.28, 0.89),
  # beside the obstacle.
  base: {position: [0.10, 0, 0.80]}
  initial: {RShoulderPitch: -0.813, RShoulderYaw: -0.379, RElbowRoll: -1.6, RElbowYaw: 1.311, RWristRoll: 0.935,
            RWristYaw: -0.114, RWristPitch: 0.222,
            LShoulderPitch: -0.813, LShoulderYaw: 0.379, LElbowRoll: 1.6, LElbowYaw: -1.311, LWristRoll: -0.935,
            LWristYaw: 0.114, LWristPitch: 0.222}
  # Grip frames at r_gripper / l_gripper (9 cm in front of the wrist): x along the hand turned
  # 0.9 rad down, so that a level grip frame (the behaviour's side grasp) suits the short arm.
  frames:
    right_grip: {link: r_wrist, point: [0.09, 0, -0.02], rpy: [0, -0.9, 0]}
    left_grip: {link: l_wrist, point: [0.09, 0, -0.02], rpy: [0, -0.9, 0]}
    eyes: gaze
  joint_groups:
    right_arm: [RShoulderPitch, RShoulderYaw, RElbowRoll, RElbowYaw, RWristRoll, RWristYaw, RWristPitch]
    left_arm: [LShoulderPitch, LShoulderYaw, LElbowRoll, LElbowYaw, LWristRoll, LWristYaw, LWristPitch]
    right_fingers: []    # none (the optimizer's similarity names them)
    left_fingers: []
  poses:
    right_arm_rest: {RShoulderPitch: -0.813, RShoulderYaw: -0.379, RElbowRoll: -1.6, RElbowYaw: 1.311, RWristRoll: 0.935,
                     RWristYaw: -0.114, RWristPitch: 0.222}
    left_arm_rest: {LShoulderPitch: -0.813, LShoulderYaw: 0.379, LElbowRoll: 1.6, LElbowYaw: -1.311, LWristRoll: -0.935,
                    LWristYaw: 0.114, LWristPitch: 0.222}
collision:
  # The hulls of a forearm and its hand overlap at the wrist when it bends (each fills the wrist's
  # concavity): parts that touch by design, as the humanoid's fingers.
  exclude: [[cup, table], [RElbowYawLink, r_wrist], [LElbowYawLink, l_wrist]]
# The cup is taken while the close MP is active and the grip point within 3 cm of its upper part,
# and let go when the open MP becomes active; these two MPs wait for the attachment and the
# release, as the humanoid's wait for its fingers.
replace_mps:
  - {name: r_open, task: {type: attachment, object: cup}, goal: released}
  - {name: r_close, task: {type: attachment, object: cup}, goal: attached}
graspables:
  - {object: cup, hand: right_grip, object_point: [0, 0, 0.03], attach_mp: r_close, release_mp: r_open,
     attach_distance: 0.03}
