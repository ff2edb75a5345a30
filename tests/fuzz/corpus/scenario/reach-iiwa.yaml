# A reaching task for a robot that is not the humanoid: the KUKA iiwa 14 of
# models/robots/third_party moves its flange to a point in front of it, then to a second point,
# sequenced by one CTRNN skill. Same format as candy.yaml (see README.md beside this file).
name: reach-iiwa
robot:
  urdf: ../robots/third_party/iiwa14_no_collision.urdf
  initial: {iiwa_joint_2: 0.5, iiwa_joint_4: -1.2, iiwa_joint_6: 0.6}
objects:
  - {name: target_a, shape: sphere, radius: 0.02, position: [0.55, 0.25, 0.45]}
  - {name: target_b, shape: sphere, radius: 0.02, position: [0.45, -0.30, 0.65]}
# This iiwa model has no collision shapes: the reach runs without collision avoidance.
collision: {enabled: false}
parameters:
  dt: 0.025
  duration: 8.0
  integrator: {method: cvode_bdf}
  rmrc: {lambda: 0.001, alpha: 0.002}
  neuron: {tau: 0.15, kappa: 0.0, slope: 4.0}
mps:
  - name: reach_a
    task: {type: position, link: iiwa_link_ee, reference: target_a}
    goal: [0, 0, 0]
    gain: 2.0
    distance_scale: 0.1
  - name: reach_b
    task: {type: position, link: iiwa_link_ee, reference: target_b}
    goal: [0, 0, 0]
    gain: 2.0
    distance_scale: 0.1
skills:
  - name: main
    goal: reach_b
    children:
      # A neuron (h = -1.8, w0 = 3.6, slope 4) is bistable for stimuli s in (-0.9, 0.9): it
      # switches on above 0.9 and off below -0.9. reach_a starts on (s = 2.5) and is switched off
      # by reach_b (s = 2.5 - 5 = -2.5). reach_b sees s = 1.2 - 1.2 g_a: 0 at the start (stays off),
      # above 0.9 once reach_a is within a quarter of its distance scale (switches on), and never
      # below -0.9 afterwards (stays on although the hand leaves target_a).
      - node: reach_a
        excitation: 2.5
        inhibition: {reach_b: 5.0}
      - node: reach_b
        excitation: 1.2
        goal_distance: {reach_a: 1.2}
