# Reach and avoid on a robot no one here wrote: the UR10 of Simbody's example (its URDF, its
# collision meshes as convex hulls) moves its flange to target_a, then to target_b beside a post;
# a human hand comes towards target_b while the arm goes there, waits and leaves. The risk of
# eq. 12 protects target_b (human_hand.risk_objects): the arm withdraws above its base while the
# hand is near, and when it has gone resumes its reach (from target_a: the reach skill's sequence
# starts again once the skill is on again).
name: reach-avoid-ur10
robot:
  urdf: ../robots/third_party/ur10_robot.urdf
  initial: {shoulder_lift_joint: -1.2, elbow_joint: 1.5, wrist_1_joint: -1.9, wrist_2_joint: -1.57}
objects:
  - {name: target_a, shape: sphere, radius: 0.02, position: [0.7, 0.45, 0.35]}
  - {name: target_b, shape: sphere, radius: 0.02, position: [0.7, -0.45, 0.35]}
  - {name: post, shape: box, size: [0.08, 0.08, 0.5], position: [0.55, 0.0, 0.1]}
  - {name: lookout, shape: sphere, radius: 0.02, position: [0.25, 0.0, 1.0]}
collision:
  # The flange touches its targets; the wrist links come close.
  exclude: [[ee_link, target_a], [ee_link, target_b], [wrist_3_link, target_a], [wrist_3_link, target_b],
            [wrist_2_link, target_a], [wrist_2_link, target_b], [wrist_3_link, lookout], [wrist_2_link, lookout]]
human_hand:
  radius: 0.05
  noise: 0.005
  seed: 3
  risk_objects: [target_b]
  waypoints:
    - {t: 0.0, position: [1.5, -1.2, 0.8]}
    - {t: 3.0, position: [1.5, -1.2, 0.8]}
    - {t: 4.0, position: [0.95, -0.6, 0.45]}   # 30 cm from target_b
    - {t: 6.0, position: [0.95, -0.6, 0.45]}
    - {t: 7.0, position: [1.5, -1.2, 0.8]}
reactions: [withdraw]
parameters:
  dt: 0.025
  duration: 16.0
  # Classic RK4, one step per control step, as in the candy: `rhomp validate stiffness
  # models/scenarios/reach-avoid-ur10.yaml --grid small` gives, at this tau (0.15 s), a max
  # activation error of 0.0018 for RK4 (0.65 ms for the 640 steps) against 0.0066 for CVODE BDF at
  # rtol 1e-4 (22 ms), which this file used before: BDF's steps were most of the control step.
  integrator: {method: rk4}
  rmrc: {lambda: 0.001, alpha: 0.002}
  neuron: {tau: 0.15, kappa: 0.0, slope: 4.0}
mps:
  - {name: reach_a, task: {type: position, link: ee_link, reference: target_a}, goal: [0, 0, 0], gain: 2.0, distance_scale: 0.1}
  - {name: reach_b, task: {type: position, link: ee_link, reference: target_b}, goal: [0, 0, 0], gain: 2.0, distance_scale: 0.1}
  - {name: up, task: {type: position, link: ee_link, reference: lookout}, goal: [0, 0, 0], gain: 2.0, distance_scale: 0.1}
# Neuron weights as in candy-behaviour.yaml: s = 2.5 always on; a sequence step s = 1.2 - 1.2 g_prev;
# the reaction s = -3 + 6 rho (off without risk), and the task inhibited by the risk (w^rho = 5).
skills:
  - name: main
    children:
      - node: reach
        excitation: 2.5
        risk: 5.0
        inhibition: {withdraw: 5.0}
      - node: withdraw
        excitation: -3.0
        risk: -6.0
  - name: reach
    goal: reach_b
    children:
      - {node: reach_a, excitation: 2.5, inhibition: {reach_b: 5.0}}
      - {node: reach_b, excitation: 1.2, goal_distance: {reach_a: 1.2}}
  - name: withdraw
    goal: up
    children:
      - {node: up, excitation: 2.5}
