# Reach and avoid on the Franka Emika Panda (models/robots/third_party/panda.urdf, verbatim, with
# its collision meshes from example-robot-data as convex hulls): the point between the finger
# tips goes to target_a, then to target_b beyond a post; a human hand comes towards target_b
# while the arm goes there, waits and leaves. The risk of eq. 12 protects target_b: the arm
# withdraws above its base while the hand is near, and resumes its reach when it has gone.
# The same behaviour as reach-avoid-ur10.yaml (its MPs name the frame `tool`).
name: reach-avoid-panda
robot:
  urdf: ../robots/third_party/panda.urdf
  package_paths: [../robots/third_party/packages]   # example-robot-data's Panda collision meshes
  initial: {panda_joint2: -0.785, panda_joint4: -2.356, panda_joint6: 1.571, panda_joint7: 0.785, panda_finger_joint1: 0.02}
  frames:
    tool: {link: panda_hand, point: [0, 0, 0.1034]}   # between the finger tips
objects:
  - {name: target_a, shape: sphere, radius: 0.02, position: [0.5, 0.3, 0.3]}
  - {name: target_b, shape: sphere, radius: 0.02, position: [0.5, -0.3, 0.3]}
  - {name: post, shape: box, size: [0.06, 0.06, 0.4], position: [0.45, 0.0, 0.1]}
  - {name: lookout, shape: sphere, radius: 0.02, position: [0.4, 0.0, 0.5]}
collision:
  # The targets and the lookout are points the tool goes to, not obstacles; the fingers' meshes
  # touch each other.
  ignore_objects: [target_a, target_b, lookout]
  exclude: [[panda_leftfinger, panda_rightfinger]]
human_hand:
  radius: 0.05
  noise: 0.005
  seed: 3
  risk_objects: [target_b]
  waypoints:
    - {t: 0.0, position: [1.2, -0.9, 0.6]}
    - {t: 3.0, position: [1.2, -0.9, 0.6]}
    - {t: 4.0, position: [0.75, -0.45, 0.35]}   # 30 cm from target_b
    - {t: 6.0, position: [0.75, -0.45, 0.35]}
    - {t: 7.0, position: [1.2, -0.9, 0.6]}
reactions: [withdraw]
parameters:
  dt: 0.025
  duration: 16.0
  integrator: {method: rk4}   # as reach-avoid-ur10.yaml (the same neuron and MP parameters)
  rmrc: {lambda: 0.001, alpha: 0.002}
  neuron: {tau: 0.15, kappa: 0.0, slope: 4.0}
mps:
  - {name: reach_a, task: {type: position, link: tool, reference: target_a}, goal: [0, 0, 0], gain: 2.0, distance_scale: 0.1}
  - {name: reach_b, task: {type: position, link: tool, reference: target_b}, goal: [0, 0, 0], gain: 2.0, distance_scale: 0.1}
  - {name: up, task: {type: position, link: tool, reference: lookout}, goal: [0, 0, 0], gain: 2.0, distance_scale: 0.1}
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
