#pragma once
/// @file
/// The kinematic simulation of the MP layer (paper sec. II-C): one control step advances the
/// CTRNN and attractor ODE with the situation assessment held, maps the MPs' commands to joint
/// motion with RMRC, and moves grasped objects with the hand. The same step serves the reactive
/// run and the kinematic prediction of T steps (Q, A, task and object trajectories).
///
/// Grasp heuristic (as in the paper): an object is grasped when the hand's grasp point is within
/// `attach_distance` of the object and all grasp joints are below `closed_below`; it then keeps
/// its pose in the hand frame, and stays where it is when the grasp joints open above `open_above`.

#include <algorithm>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "control/rmrc.hpp"
#include "motion/hierarchy.hpp"
#include "ode/integrator.hpp"
#include "risk/risk.hpp"
#include "robot/collision_model.hpp"

namespace rhomp::predict {

struct Graspable {
  int object = -1;
  int hand_link = -1;
  Eigen::Vector3d grasp_point = Eigen::Vector3d::Zero();  ///< in the hand frame
  Eigen::Vector3d object_point = Eigen::Vector3d::Zero(); ///< in the object frame: where the grasp point should be
  /// A hand with fingers: grasped when all grasp joints are below closed_below (and the grasp
  /// point within attach_distance), released when their mean is above open_above.
  std::vector<int> grasp_joints;                          ///< q indices
  double closed_below = 0.6;                              ///< [rad] all grasp joints below: closed
  double open_above = 0.8;                                ///< [rad] mean above: open (release)
  /// A hand without fingers (a suction cup, a magnet) grasps by attachment: when MP attach_mp is
  /// active (a > 0.5) with the grasp point within attach_distance; it releases when MP
  /// release_mp is active. Used when grasp_joints is empty.
  int attach_mp = -1, release_mp = -1;
  double attach_distance = 0.03;                          ///< [m]
};

/// Eq. 12 inside predictions, from the predicted world (a prediction's risk follows its hand and
/// objects instead of holding one value): at each step, between the hand object moving with its
/// velocity for its motion time left (WorldState) and each protected object moving with its last
/// step (SimulationState::object_step: a carried cup moves with the hand), over T_rho.
struct WorldRisk {
  int hand_object = -1;                ///< -1: none (the risk is held)
  std::vector<int> protected_objects;  ///< the largest risk counts
  risk::RiskParams params;
  int horizon_steps = 20;              ///< T_rho
};

struct SimulationState {
  double t = 0.0;
  Eigen::VectorXd q;
  Eigen::VectorXd motion;                        ///< ODE state of the MotionModel
  motion::WorldState world;
  std::vector<Eigen::Isometry3d> grasp_offset;   ///< per object: its pose in the hand frame while grasped
  /// Continuity in velocity where a block takes over (KinematicSimulator::startJoinBlend).
  Eigen::VectorXd last_step;     ///< q_k - q_{k-1} of the last step (empty: none yet, at rest)
  Eigen::VectorXd join_offset;   ///< the blend's Delta: the last step before the join - the MP step at it
  int join_step = 0, join_steps = 0;  ///< the blend's next step and length (join_step >= join_steps: none)
  std::vector<Eigen::Vector3d> object_step;  ///< per object: its displacement over the last step (empty: none yet)
};

/// Work memory of one simulator user (a run, a prediction thread).
struct SimulatorWorkspace {
  robot::KinematicsData kinematics;
  robot::CollisionData collision;
  motion::MotionData motion;
  control::RmrcData rmrc;
  std::unique_ptr<ode::Integrator> integrator;
  Eigen::VectorXd next_q;
  ode::AdvanceStats last_advance;
};

/// Recorded by predict(), as in the paper's Q = (q_0, ..., q_{T-1}) and A = (a_0, ..., a_{T-1}):
/// column t holds q_t and the object positions at step t, the activations a_t and task offsets
/// e(q_t) that step t used (q_{t+1} = f(q_t, a_t)); final_state is the state after T steps.
struct Prediction {
  Eigen::MatrixXd q;                 ///< dof x T
  Eigen::MatrixXd activation;        ///< MPs x T
  std::vector<Eigen::Matrix3Xd> object_position;  ///< per object: 3 x T
  std::vector<Eigen::MatrixXd> offset;            ///< per MP: task offset e_i, dim x T
  Eigen::VectorXd risk;                           ///< per t: the risk step t used (KinematicSimulator::stepRisk)
  std::vector<SimulationState> states;            ///< per t: the state before step t
  std::vector<Eigen::VectorXd> commands;          ///< per t: the ODE state RMRC used in step t (after its advance)
  Eigen::MatrixXd join_offset;                    ///< dof x T: the join blend added to q_{t+1} in step t (0 after it)
  int join_steps = 0;                             ///< the steps of the join blend left at the start
  SimulationState final_state;
};

class KinematicSimulator {
 public:
  /// Keeps references to the models (they must outlive it).
  KinematicSimulator(const robot::RobotModel& robot, const robot::CollisionModel& collision, const motion::MotionModel& motion,
                     const control::Rmrc& rmrc, const ode::IntegratorSettings& integrator, std::vector<Graspable> graspables,
                     double dt);

  SimulatorWorkspace createWorkspace() const;
  /// The start of a run: q, neurons at rest, MPs following the robot, objects where the
  /// collision model's environment puts them, nothing grasped.
  SimulationState initialState(const Eigen::VectorXd& q, SimulatorWorkspace& workspace) const;
  /// One control step with the risk rho held: q_{t+1} = q_t + the RMRC step, plus the join
  /// blend while one runs. Objects that are not carried move with their velocity while their
  /// motion time lasts (WorldState::object_velocity), so that a prediction moves a tracked hand
  /// as its filter predicts.
  void step(SimulationState& state, double risk, SimulatorWorkspace& workspace) const;
  /// Starts the join blend of a block that takes over from `state` (the paper's Fig. 6, without
  /// discontinuities: in velocity too). Its first `steps` steps add (1 - j / steps) Delta to the
  /// RMRC step j, Delta = the state's last step - the RMRC step at the join: the first step
  /// continues the executed velocity, and the difference fades linearly (Delta / steps per step),
  /// each step a convex combination of the two, so within the velocity limits both respect.
  /// 0 steps: none.
  static void startJoinBlend(SimulationState& state, int steps);
  /// One control step executing a planned joint position: the ODE advances as in step(), RMRC is
  /// not evaluated, q becomes `next_q`, and grasps follow the hand at `next_q`. Ends a join blend.
  void stepTo(SimulationState& state, double risk, const Eigen::Ref<const Eigen::VectorXd>& next_q, SimulatorWorkspace& workspace) const;
  /// Puts the robot at `q` without a step (the ODE, t and the activations stay): grasped objects
  /// follow the hand, grasps and releases are evaluated there. For the measured state of a plant.
  void setJointPositions(SimulationState& state, const Eigen::Ref<const Eigen::VectorXd>& q, SimulatorWorkspace& workspace) const;
  /// T steps from a copy of `start` (the caller's state is not touched), each with stepRisk(state, held_risk).
  Prediction predict(const SimulationState& start, int steps, double held_risk, SimulatorWorkspace& workspace) const;

  /// Predictions compute eq. 12 at each step from their world (a hand object and protected objects given).
  void setWorldRisk(WorldRisk world_risk) { world_risk_ = std::move(world_risk); }
  bool predictsRisk() const { return world_risk_.hand_object >= 0 && !world_risk_.protected_objects.empty(); }
  /// Eq. 12 at `state` from its world (WorldRisk).
  double worldRisk(const SimulationState& state) const;
  /// The risk of a predicted step from `state`: worldRisk(state), at least `held` (the floor the
  /// prediction's caller gives: held_risk during a disturbance); `held` itself without a world risk.
  double stepRisk(const SimulationState& state, double held) const { return predictsRisk() ? std::max(held, worldRisk(state)) : held; }
  /// One predicted step: step() with stepRisk(state, held); returns the risk it used (a rollout
  /// that repeats a prediction calls this too, so that both stay bit for bit the same).
  double predictStep(SimulationState& state, double held, SimulatorWorkspace& workspace) const {
    const double risk = stepRisk(state, held);
    step(state, risk, workspace);
    return risk;
  }

  double dt() const { return dt_; }
  const std::vector<Graspable>& graspables() const { return graspables_; }
  const robot::RobotModel& robot() const { return robot_; }
  const robot::CollisionModel& collision() const { return collision_; }
  const motion::MotionModel& motion() const { return motion_; }
  const control::Rmrc& rmrc() const { return rmrc_; }

  /// Evaluates signals (g, p, r, offsets) and activations at `state` into the workspace, without
  /// stepping: for recording.
  void evaluate(const SimulationState& state, double risk, SimulatorWorkspace& workspace) const;

 private:
  /// `signals`: the MP activations of this step (attachment grasps).
  void updateGrasps(SimulationState& state, const robot::KinematicsData& kinematics, const motion::MotionData& signals) const;
  /// Moves the objects with a velocity and motion time left (not the carried ones) over dt.
  void moveObjects(SimulationState& state) const;
  /// object_step: -(the positions before a step), then + (after it).
  static void beginObjectSteps(SimulationState& state);
  static void endObjectSteps(SimulationState& state);
  /// Signals at state.q and the ODE advanced over dt (the first half of a step).
  void advanceMotion(SimulationState& state, double risk, SimulatorWorkspace& workspace) const;

  const robot::RobotModel& robot_;
  const robot::CollisionModel& collision_;
  const motion::MotionModel& motion_;
  const control::Rmrc& rmrc_;
  ode::IntegratorSettings integrator_settings_;
  std::vector<Graspable> graspables_;
  double dt_;
  WorldRisk world_risk_;
};

}  // namespace rhomp::predict
