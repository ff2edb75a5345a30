# The behaviour of the "don't steal my candy" experiment (paper sec. V, Fig. 5 and 7), shared by
# candy.yaml (with the human) and candy-undisturbed.yaml: 17 linear-attractor MPs and 9 skills.
#
# How the skills switch. A neuron (eq. 4 with h = -1.8, w0 = 3.6, sigmoid slope 4, kappa 0) is
# bistable for stimuli s in (-0.9, 0.9): from rest it switches on when s > 0.9, once on it
# switches off only when s < -0.9. The weights below are chosen from that: an always-on neuron
# gets s = 2.5; a step of a sequence gets s = 1.2 - 1.2 g_prev (0 while the previous MP is far:
# stays off; above 0.9 when it is within a quarter of its distance scale: switches on; never
# below -0.9 after: stays on) and switches its predecessor off with an inhibition of 5 (the
# first step is inhibited by every later one, or it would come back); a
# reaction gets s = -3 + 6 rho - 4 (1 - r): off without risk, on when the risk of eq. 12 is high
# and its responsibility r holds.
#
# Phases of the task follow the state of the world (responsibilities), so that after a reaction
# the right step resumes:
#   pregrasp             cup not grasped and not at the target
#   grasp_and_lift       cup not at the target; gated by the hand being at the pregrasp pose or
#                        the cup in the hand (s = 2.6 - 1.5 g_pregrasp - 1.5 g_grasp)
#   transport_and_place  cup away from its start; gated by the lift being reached
# Reactions: cover_right (cup on the right half, not grasped), cover_left (cup on the left half,
# not grasped), retract (cup grasped).
#
# The behaviour names the robot's parts only through the robot section's frames, joint groups and
# poses: another robot runs it with its own robot section (candy-romeo.yaml), and the collision
# exclusions and the graspable where its hand differs.

robot:
  urdf: ../robots/humanoid/humanoid.urdf
  # Rest pose (r_rest, l_rest): upper arms hanging, forearms raised forward, hands above the
  # table's front edge (grasp points at about (0.41, +-0.22, 0.91)).
  initial: {r_shoulder_roll: -0.3, l_shoulder_roll: 0.3, r_elbow: -1.8, l_elbow: -1.8, r_finger_a: 0.3, r_finger_b: 0.3, l_finger_a: 0.3, l_finger_b: 0.3}
  # The grip frames sit at the point between the finger tips: x along the fingers, z up when the
  # hand is level for a side grasp (the fingers then close along y).
  frames:
    right_grip: {link: r_hand_link, point: [0, 0, -0.15], rpy: [1.5707963, 1.5707963, 0]}
    left_grip: {link: l_hand_link, point: [0, 0, -0.15], rpy: [-1.5707963, 1.5707963, 0]}
    eyes: head_link     # x: the line of sight
  joint_groups:
    right_arm: [r_shoulder_pitch, r_shoulder_roll, r_shoulder_yaw, r_elbow, r_wrist_yaw, r_wrist_pitch, r_wrist_roll]
    left_arm: [l_shoulder_pitch, l_shoulder_roll, l_shoulder_yaw, l_elbow, l_wrist_yaw, l_wrist_pitch, l_wrist_roll]
    right_fingers: [r_finger_a, r_finger_b]
    left_fingers: [l_finger_a, l_finger_b]
  poses:
    right_arm_rest: {r_shoulder_pitch: 0, r_shoulder_roll: -0.3, r_shoulder_yaw: 0, r_elbow: -1.8, r_wrist_yaw: 0, r_wrist_pitch: 0, r_wrist_roll: 0}
    left_arm_rest: {l_shoulder_pitch: 0, l_shoulder_roll: 0.3, l_shoulder_yaw: 0, l_elbow: -1.8, l_wrist_yaw: 0, l_wrist_pitch: 0, l_wrist_roll: 0}
    right_fingers_open: {r_finger_a: 0.9, r_finger_b: 0.9}
    right_fingers_closed: {r_finger_a: 0.45, r_finger_b: 0.45}
scene: ../scenes/candy_table.yaml

collision:
  margin: 0.05       # d_limit of the collision cost [m]
  slope: 1.0
  weight: 1.0
  # Boxes, cylinders and capsules rounded by 1 mm: distances smooth where the cup's bottom lies
  # parallel to the obstacle's top or a forearm parallel to the table (the optimizer and Ipopt
  # would otherwise sit on a kink of the transition); conservative by at most 3 mm.
  smoothing: 0.001
  # The pedestal and the chest cannot touch within the torso's range (the waist keeps 8 cm
  # between them); as two boxes they would only cost GJK time (and FCL allocations) every step.
  # The cup stands on the table (its other pairs, e.g. with the obstacle, count when it is carried).
  # The two fingers of a hand are 6 mm apart when closed, by design: not a collision to avoid.
  exclude: [[base_link, torso_link], [cup, table], [r_finger_a_link, r_finger_b_link], [l_finger_a_link, l_finger_b_link]]

# The cup is held between the right fingers: grasped when the point between the finger tips is
# within 3 cm of the cup's upper part and both fingers are closed below 0.6 rad.
graspables:
  - {object: cup, hand: right_grip, object_point: [0, 0, 0.03],
     joints: right_fingers, closed_below: 0.6, open_above: 0.8, attach_distance: 0.03}

target: {object: cup, position: [0.50, 0.0, 0.75]}   # the table's middle, beside the obstacle
reactions: [cover_left, cover_right, retract]

parameters:
  dt: 0.025          # control step (paper)
  duration: 26.0
  block_steps: 40    # T_s (paper)
  horizon_steps: 80  # T_h (paper)
  # Classic RK4, one step per control step: chosen by `rhomp validate stiffness` (results in
  # results/candy/stiffness/summary.md). On the replayed candy run at tau 0.15 s it is the fastest
  # integrator with a max activation error below 0.01: 0.0021 against a tight reference, 5 ms for
  # the 1440 steps, where CVODE Adams at rtol 1e-6 needs 127 ms (error 2.3e-4) and CVODE BDF 1.4 s
  # (its dense LU of the 90 x 90 Jacobian; error 6.7e-3 at rtol 1e-6, 0.07 at 1e-4). Its
  # linearized stability limit is 279 ms, 11 times dt (set by the MPs' tracking gain 10 1/s; the
  # neurons alone allow 2.785 tau = 418 ms); it stays bounded down to tau = 19 ms, but its error
  # exceeds 0.01 below tau = 0.15 s (0.016 at 0.075 s) and at kappa = 3 (0.94). There, use
  # cvode_adams with relative_tolerance 1e-6 (rhomp run warns when RK4 is past its limit).
  integrator: {method: rk4}
  rmrc:
    lambda: 2.0e-2       # regularization of eq. 3 (damping near singular arm poses: keeps f smooth for the optimizer)
    alpha: 0.01          # weight of the null-space gradient of joint-limit + collision costs
    collision_weight: 1.0
    joint_limit_weight: 0.2
  joint_limits: {shape: border, margin_fraction: 0.1}
  # tau: neurons settle in about 0.5 s, fast against the 1 s of a reach (Fig. 7) and slow
  # against the 25 ms step. kappa = 0 keeps the paper's fixed points at h and h + w0.
  neuron: {tau: 0.15, kappa: 0.0, slope: 4.0}
  risk: {alpha: 20.0, beta: 0.3, horizon: 0.5}  # eq. 12 (paper) over T_rho = 0.5 s
  # The magnetic tracker is good to about 5 mm. A smaller acceleration density smooths the
  # velocity estimate, which eq. 12 extrapolates over T_rho (at 4 m^2/s^3 the risk flickered
  # between 0.1 and 0.9 from one step to the next).
  tracker: {acceleration_noise: 0.5, measurement_noise: 0.005}

# The horizon problem of eq. 11 (--mode optimized): similarity to the prior's 6D poses of both
# hands (at the point between the finger tips) and the finger joints. Square roots of
# precisions: a joint may leave the MP
# step by ~3 mrad per step (transition_q), the hands stay within ~1 cm of the prior at t = 0
# (task_start) and ~30 cm at the horizon's end (task_end).
optimizer:
  precision: {transition_q: 300, transition_a: 10, task_start: 100, task_end: 3, prior_start: 100, prior_end: 0.3,
              collision: 10, joint_limit: 10}
  similarity:
    frames: [{link: right_grip}, {link: left_grip}]
    joints: [right_fingers, left_fingers]
  # Online budget: stop when a sweep gains less than 1e-4 of J or less than 1e-3 of the solve's
  # gain so far (progress_tolerance, the default); df/dq is reused while a state moves less than
  # 1e-3 (rad, activation) from where it was differenced. The first sweep's damping is the
  # default 1e-3: with exact derivatives the Gauss-Newton model is trusted from the start.
  eks: {max_sweeps: 20, relative_decrease_tolerance: 1.0e-4, relinearization_tolerance: 1.0e-3}

mps:
  # --- right hand, positions of the point between the finger tips ---
  - name: r_pregrasp    # 15 cm behind the cup and 10 cm above the grasp: room to turn the hand
    task: {type: position, link: right_grip, reference: cup}
    goal: [-0.15, 0, 0.12]
    gain: 1.5
    distance_scale: 0.1
  - name: r_grasp       # fingers around the cup, 2 cm above its middle
    task: {type: position, link: right_grip, reference: cup}
    goal: [0, 0, 0.02]
    gain: 1.5
    distance_scale: 0.1
  - name: r_lift
    task: {type: position, link: right_grip, reference: world}
    goal: [0.48, -0.30, 1.0]
    gain: 1.5
    distance_scale: 0.1
  - name: r_carry
    task: {type: position, link: right_grip, reference: world}
    goal: [0.50, 0.0, 1.0]
    gain: 1.5
    distance_scale: 0.1
  - name: r_place
    task: {type: position, link: right_grip, reference: world}
    goal: [0.50, 0.0, 0.77]
    gain: 1.5
    distance_scale: 0.1
  - name: r_withdraw    # up and out of the released cup
    task: {type: position, link: right_grip, reference: world}
    goal: [0.50, 0.0, 1.0]
    gain: 1.5
    distance_scale: 0.1
  - name: r_retract     # pull the grasped cup towards the body
    task: {type: position, link: right_grip, reference: world}
    goal: [0.25, -0.30, 1.0]
    gain: 2.5
    distance_scale: 0.1
  - name: r_cover       # right palm over the cup
    task: {type: position, link: right_grip, reference: cup}
    goal: [0, 0, 0.12]
    gain: 2.5
    distance_scale: 0.1
  # --- left hand ---
  - name: l_cover
    task: {type: position, link: left_grip, reference: cup}
    goal: [0, 0, 0.12]
    gain: 2.5
    distance_scale: 0.1
  # --- hand orientations (rpy of the grip frames): fingers pointing forward, closing sideways ---
  - name: r_hand_forward
    task: {type: orientation, link: right_grip, reference: world}
    goal: [0, 0, 0]
    gain: 1.5
    distance_scale: 0.5
  - name: l_hand_forward
    task: {type: orientation, link: left_grip, reference: world}
    goal: [0, 0, 0]
    gain: 1.5
    distance_scale: 0.5
  # --- grasp joints ---
  - name: r_open
    task: {type: joints, joints: right_fingers}
    goal: right_fingers_open
    gain: 3.0
    distance_scale: 0.3
  - name: r_close
    task: {type: joints, joints: right_fingers}
    goal: right_fingers_closed
    gain: 3.0
    distance_scale: 0.3
  # --- rest poses of the arms ---
  - name: r_rest
    task: {type: joints, joints: right_arm}
    goal: right_arm_rest
    gain: 1.0
    distance_scale: 0.5
    responsibility:     # only once the cup stands at the target
      - {object: cup, grasped: false}
      - {object: cup, inside: {min: [0.42, -0.06, 0.70], max: [0.58, 0.06, 0.80]}}
  - name: l_rest
    task: {type: joints, joints: left_arm}
    goal: left_arm_rest
    gain: 1.0
    distance_scale: 0.5
  # --- head ---
  - name: gaze_cup
    task: {type: gaze, link: eyes, target: cup}
    gain: 3.0
    distance_scale: 0.3
  - name: gaze_hand
    task: {type: gaze, link: eyes, target: human_hand}
    gain: 4.0
    distance_scale: 0.3

skills:
  - name: main
    children:
      - node: head
        excitation: 2.5
      - node: pick_and_place
        excitation: 2.5
        risk: 5.0
        inhibition: {cover_left: 5.0, cover_right: 5.0, retract: 5.0, r_rest: 5.0}
      - node: cover_right
        excitation: -3.0
        risk: -6.0
        responsibility: 4.0
        inhibition: {cover_left: 5.0, retract: 5.0}
      - node: cover_left
        excitation: -3.0
        risk: -6.0
        responsibility: 4.0
        inhibition: {cover_right: 5.0, retract: 5.0}
      - node: retract
        excitation: -3.0
        risk: -6.0
        responsibility: 4.0
        inhibition: {cover_left: 5.0, cover_right: 5.0}
      - node: l_rest
        excitation: 2.5
        inhibition: {cover_left: 5.0}
      - node: r_rest      # when the pick-and-place is done: cup placed and the hand withdrawn
        excitation: 1.2
        goal_distance: {pick_and_place: 1.2}
        responsibility: 4.0
        inhibition: {cover_right: 5.0, retract: 5.0}

  - name: head
    children:
      - node: gaze_cup
        excitation: 2.5
        risk: 5.0
      - node: gaze_hand
        excitation: -3.0
        risk: -6.0

  - name: pick_and_place
    goal: transport_and_place
    children:
      - node: pregrasp
        excitation: 2.5
        responsibility: 4.0
        inhibition: {grasp_and_lift: 5.0, transport_and_place: 5.0}
      - node: grasp_and_lift
        excitation: 2.6
        responsibility: 4.0
        goal_distance: {r_pregrasp: 1.5, r_grasp: 1.5}
        inhibition: {transport_and_place: 5.0}
      - node: transport_and_place
        excitation: 1.2
        responsibility: 4.0
        goal_distance: {r_lift: 1.2}

  - name: pregrasp
    responsibility:
      - {object: cup, grasped: false}
      - {object: cup, outside: {min: [0.42, -0.06, 0.70], max: [0.58, 0.06, 0.80]}}
    goal: r_pregrasp
    children:
      - {node: r_open, excitation: 2.5}
      - {node: r_pregrasp, excitation: 2.5}
      - {node: r_hand_forward, excitation: 2.5}

  - name: grasp_and_lift
    responsibility:
      - {object: cup, outside: {min: [0.42, -0.06, 0.70], max: [0.58, 0.06, 0.80]}}
    goal: r_lift
    children:
      - node: r_grasp
        excitation: 2.5
        inhibition: {r_lift: 5.0}
      - node: r_close
        excitation: 1.2
        goal_distance: {r_grasp: 1.2}
      - node: r_lift
        excitation: 1.2
        goal_distance: {r_close: 1.2}
      - {node: r_hand_forward, excitation: 2.5}

  - name: transport_and_place
    responsibility:
      - {object: cup, outside: {min: [0.40, -0.38, 0.69], max: [0.56, -0.22, 0.84]}}
    goal: r_withdraw
    children:
      - node: r_carry       # the first step is switched off by every later one
        excitation: 2.5
        inhibition: {r_place: 5.0, r_withdraw: 5.0}
      - node: r_place
        excitation: 1.2
        goal_distance: {r_carry: 1.2}
        inhibition: {r_withdraw: 5.0}
      - node: r_close       # keep holding until placed
        excitation: 2.5
        inhibition: {r_open: 5.0}
      - node: r_open
        excitation: 1.2
        goal_distance: {r_place: 1.2}
      - node: r_withdraw
        excitation: 1.2
        goal_distance: {r_open: 1.2}
      - {node: r_hand_forward, excitation: 2.5}

  - name: cover_right
    responsibility:
      - {object: cup, grasped: false}
      - {object: cup, inside: {min: [0.2, -0.7, 0.6], max: [1.0, -0.15, 1.2]}}
    goal: r_cover
    children:
      - {node: r_cover, excitation: 2.5}
      - {node: r_hand_forward, excitation: 2.5}
      - {node: r_open, excitation: 2.5}

  - name: cover_left
    responsibility:
      - {object: cup, grasped: false}
      - {object: cup, inside: {min: [0.2, -0.15, 0.6], max: [1.0, 0.7, 1.2]}}
    goal: l_cover
    children:
      - {node: l_cover, excitation: 2.5}
      - {node: l_hand_forward, excitation: 2.5}

  - name: retract
    responsibility:
      - {object: cup, grasped: true}
    goal: r_retract
    children:
      - {node: r_retract, excitation: 2.5}
      - {node: r_close, excitation: 2.5}
      - {node: r_hand_forward, excitation: 2.5}
