#pragma once
/// @file
/// rhomp driven step by step by an external clock, as a robot driver, another simulator or a
/// ROS node drives it: built from a scenario (its robot, MPs, optimizer, risk and disturbance
/// parameters; not its plant or its scripted hand), it takes at every control step the measured
/// joint positions and an observation of the human hand and returns the command for the next
/// step. The modes of `rhomp run` (which is this controller in a loop with the scenario's plant
/// and hand): reactive, optimized, rho; rho on the simulated or the wall clock.
///
/// What it does with its inputs:
///  - q_measured: the MP layer goes on from it (RMRC from the measured state; grasped objects
///    follow the hand there). A lagging or jumping measurement is taken as it is: the MP layer
///    pulls back towards its commands, the blocks of the optimized and rho modes are executed as
///    planned. A non-finite measurement (or one of the wrong size) is not used: the MP layer
///    goes on from the last command, and rejectedMeasurements() counts it.
///  - hand: a position sample of the tracked hand. None, non-finite or farther than 100 m
///    (risk::kMaxHandDistance: a tracker fault): a dropout, the Kalman
///    filter predicts and the risk follows its prediction. A finite sample also places the hand
///    object of the scene (the gaze and collision targets) unless setObjectPosition placed it
///    for this step.
///  - t: the time of the step; the MP layer advances by the scenario's dt per step whatever t
///    says, and the disturbance detector's release time runs on t.
/// Step k's command is q_{k+1} (joint positions) with qd = (q_{k+1} - q_k) / dt.

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "predict/kinematic_simulator.hpp"
#include "risk/hand_tracker.hpp"

namespace rhomp::scenario {
struct Scenario;
}
namespace rhomp::horizon {
class RecedingHorizonScheduler;
struct BlockPlan;
}  // namespace rhomp::horizon

namespace rhomp::run {

class CommandSource;

enum class RunMode { Reactive, Optimized, Rho };
/// "reactive", "optimized" or "rho"; throws InputError naming the value otherwise.
RunMode parseRunMode(const std::string& name);
const char* toString(RunMode mode);

/// The command of one control step.
struct Command {
  Eigen::VectorXd q;   ///< joint positions for the next step
  Eigen::VectorXd qd;  ///< (q - the previous command's q) / dt
};

/// Whether a disturbance (risk/disturbance.hpp) started or ended at a step.
enum class DisturbanceEvent { None, Onset, Release };

class Controller {
 public:
  struct Options {
    RunMode mode = RunMode::Reactive;
    bool wall_clock = false;  ///< rho: latencies measured on the wall clock (the caller paces the steps)
    /// Called in every step after the hand is sensed, with the MP layer's state and the risk.
    std::function<void(int k, const predict::SimulationState& state, double risk)> observe = nullptr;
  };

  /// Keeps a reference to the scenario (it must outlive the controller). Throws InputError if the
  /// mode cannot run the scenario (optimized: T_h > T_s; rho: T_h >= T_s + 2). Rho plans its first
  /// block here, from the scenario's initial state.
  Controller(const scenario::Scenario& scenario, const Options& options);
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// Control step k = steps(): the command for the next step.
  const Command& step(double t, const Eigen::Ref<const Eigen::VectorXd>& q_measured, const std::optional<Eigen::Vector3d>& hand);
  /// The measured joint positions between steps (the next step() takes the same ones again).
  void measure(const Eigen::Ref<const Eigen::VectorXd>& q_measured);
  /// Places an environment object (CollisionModel order) for the next step: a tracked obstacle,
  /// or the hand where it is while the tracker gets a noisy sample (a simulation).
  void setObjectPosition(int object, const Eigen::Vector3d& position);

  int steps() const { return steps_; }
  /// The MP layer's state after the last step (the command's q, or the measured q after measure()).
  const predict::SimulationState& state() const { return state_; }
  /// The robot's kinematics at state().q.
  const robot::KinematicsData& kinematics() const;
  /// The MP layer's signals of the last step: activations, goal distances, task offsets.
  const motion::MotionData& signals() const;
  double risk() const { return risk_; }                  ///< eq. 12 at the last step
  /// The reaction skill (scenario reactions) whose activation is above 0.5, the strongest; "none".
  const std::string& activeReaction() const { return *active_reaction_; }
  bool disturbed() const;                                 ///< a disturbance is active
  DisturbanceEvent lastEvent() const { return event_; }  ///< of the last step
  const risk::HandTracker& tracker() const;
  /// The command came from an optimized block (optimized, rho), and whether it was a block's first.
  bool optimized() const { return optimized_; }
  bool blockJoin() const { return block_join_; }
  /// The MP prediction's q at the command's step (optimized, rho: the block's prior), else null.
  const Eigen::VectorXd* priorCommand() const { return prior_command_; }
  /// The current block's commanded joint positions and its MP prior (dof x T_h, column j for the
  /// block's step j; empty prior for a predicted block; a streamed reaction's columns are
  /// computed up to the current step). Empty in the reactive mode.
  Eigen::Ref<const Eigen::MatrixXd> blockTrajectory() const;
  Eigen::Ref<const Eigen::MatrixXd> blockPrior() const;
  /// optimized: the plan of the current block; rho: the scheduler (blocks, interruptions).
  const horizon::BlockPlan* plan() const;
  bool planStarted() const { return plan_started_; }  ///< optimized: the last step planned a block
  const horizon::RecedingHorizonScheduler* scheduler() const;
  /// Wall time of the last step's command [us]: the MP step or the scheduler, without waiting for
  /// the worker and without the optimized mode's block planning.
  double computeMicroseconds() const { return compute_us_; }
  /// The ODE's work in the last step.
  const ode::AdvanceStats& lastAdvance() const;
  int rejectedMeasurements() const { return rejected_measurements_; }

 private:
  struct Parts;
  /// The hand observation into the world and the tracker (risk_), and its prediction's motion.
  void senseHand(const std::optional<Eigen::Vector3d>& hand);
  /// The risk a prediction starting now holds outside a disturbance.
  double predictionRisk() const;
  const scenario::Scenario& scenario_;
  Options options_;
  std::unique_ptr<Parts> parts_;
  std::unique_ptr<CommandSource> source_;  ///< the mode's (run/command_source.hpp)
  predict::SimulationState state_;
  Command command_;
  std::vector<bool> placed_;  ///< per object: setObjectPosition placed it for the next step
  int steps_ = 0, rejected_measurements_ = 0;
  double risk_ = 0.0, compute_us_ = 0.0;
  DisturbanceEvent event_ = DisturbanceEvent::None;
  static const std::string kNoReaction;
  const std::string* active_reaction_ = &kNoReaction;  ///< a skill's name in the scenario
  Eigen::Vector3d hand_seen_ = Eigen::Vector3d::Zero();  ///< where the hand was seen this step
  double hand_motion_time_ = 0.0;
  bool optimized_ = false, block_join_ = false, plan_started_ = false;
  const Eigen::VectorXd* prior_command_ = nullptr;
};

}  // namespace rhomp::run
