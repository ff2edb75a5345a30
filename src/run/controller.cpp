#include "run/controller.hpp"

#include <chrono>
#include <limits>

#include "common/input_error.hpp"
#include "risk/disturbance.hpp"
#include "run/command_source.hpp"
#include "scenario/hand_sensor.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::run {

RunMode parseRunMode(const std::string& name) {
  if (name == "reactive") return RunMode::Reactive;
  if (name == "optimized") return RunMode::Optimized;
  if (name == "rho") return RunMode::Rho;
  throw InputError("--mode: '" + name + "' is not available (modes: reactive, optimized, rho)");
}

const char* toString(RunMode mode) {
  switch (mode) {
    case RunMode::Reactive: return "reactive";
    case RunMode::Optimized: return "optimized";
    case RunMode::Rho: return "rho";
  }
  return "?";
}

const std::string Controller::kNoReaction = "none";

struct Controller::Parts {
  explicit Parts(const scenario::Scenario& scenario)
      : workspace(scenario.simulator->createWorkspace()), hand(scenario::handRiskParams(scenario)), detector(scenario.disturbance) {}
  predict::SimulatorWorkspace workspace;
  risk::HandRisk hand;
  risk::DisturbanceDetector detector;
};

Controller::Controller(const scenario::Scenario& scenario, const Options& options) : scenario_(scenario), options_(options) {
  const scenario::Scenario& sc = scenario;
  parts_ = std::make_unique<Parts>(sc);
  state_ = sc.simulator->initialState(sc.initial_q, parts_->workspace);
  placed_.assign(state_.world.object_pose.size(), false);
  command_.q = state_.q;
  command_.qd = Eigen::VectorXd::Zero(state_.q.size());
  source_ = makeCommandSource(options.mode, sc, state_, options.wall_clock);
}

Controller::~Controller() = default;

const robot::KinematicsData& Controller::kinematics() const { return parts_->workspace.kinematics; }
const motion::MotionData& Controller::signals() const { return parts_->workspace.motion; }
bool Controller::disturbed() const { return parts_->detector.active(); }
const risk::HandTracker& Controller::tracker() const { return parts_->hand.tracker(); }
const ode::AdvanceStats& Controller::lastAdvance() const { return parts_->workspace.last_advance; }

Eigen::Ref<const Eigen::MatrixXd> Controller::blockTrajectory() const { return source_->blockTrajectory(); }
Eigen::Ref<const Eigen::MatrixXd> Controller::blockPrior() const { return source_->blockPrior(); }
const horizon::BlockPlan* Controller::plan() const { return source_->plan(); }
const horizon::RecedingHorizonScheduler* Controller::scheduler() const { return source_->scheduler(); }

void Controller::measure(const Eigen::Ref<const Eigen::VectorXd>& q_measured) {
  if (q_measured.size() != state_.q.size() || !q_measured.allFinite()) {
    ++rejected_measurements_;
    return;
  }
  if (q_measured == state_.q) return;  // the command itself (a kinematic plant), or measured already
  scenario_.simulator->setJointPositions(state_, q_measured, parts_->workspace);
}

void Controller::setObjectPosition(int object, const Eigen::Vector3d& position) {
  if (object < 0 || object >= static_cast<int>(placed_.size()))
    throw InputError("controller: no environment object " + std::to_string(object) + " (the scene has " +
                     std::to_string(placed_.size()) + ")");
  state_.world.object_pose[object].translation() = position;
  placed_[object] = true;
}

void Controller::senseHand(const std::optional<Eigen::Vector3d>& hand) {
  const scenario::Scenario& sc = scenario_;
  motion::WorldState& world = state_.world;
  // A plausible sample places the hand object unless the caller did; the tracker, eq. 12.
  const Eigen::Vector3d sample = hand ? *hand : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (sc.hand_object >= 0 && !placed_[sc.hand_object] && risk::plausibleHandSample(sample))
    world.object_pose[sc.hand_object].translation() = sample;
  std::fill(placed_.begin(), placed_.end(), false);
  risk_ = parts_->hand.update(sample, world.object_pose);
  if (sc.hand_object < 0) return;
  // Predictions move the hand as the filter predicts, over T_rho; the live world keeps it where
  // it was seen (restored after the MP step).
  if (world.object_velocity.size() != world.object_pose.size()) {
    world.object_velocity.assign(world.object_pose.size(), Eigen::Vector3d::Zero());
    world.object_motion_time.assign(world.object_pose.size(), 0.0);
  }
  const risk::HandTracker& tracker = parts_->hand.tracker();
  world.object_velocity[sc.hand_object] = tracker.initialized() ? tracker.velocity() : Eigen::Vector3d::Zero();
  world.object_motion_time[sc.hand_object] = tracker.initialized() ? sc.risk_horizon_steps * sc.dt : -1.0;  // -1: not tracked yet
  hand_seen_ = world.object_pose[sc.hand_object].translation();
  hand_motion_time_ = world.object_motion_time[sc.hand_object];
}

double Controller::predictionRisk() const {
  // A prediction that computes eq. 12 from its world needs no sensed floor (a receding hand's
  // risk falls inside it); one that cannot holds the sensed risk.
  return scenario_.simulator->predictsRisk() ? 0.0 : risk_;
}

const Command& Controller::step(double t, const Eigen::Ref<const Eigen::VectorXd>& q_measured,
                                const std::optional<Eigen::Vector3d>& hand) {
  const scenario::Scenario& sc = scenario_;
  Parts& p = *parts_;
  const int k = steps_;
  measure(q_measured);

  senseHand(hand);
  if (options_.observe) options_.observe(k, state_, risk_);
  const bool was_disturbed = p.detector.active();
  const bool onset = p.detector.update(t, risk_, p.hand.recedingSpeed());
  const bool released = was_disturbed && !p.detector.active();
  event_ = onset ? DisturbanceEvent::Onset : released ? DisturbanceEvent::Release : DisturbanceEvent::None;

  // The command q_{k+1}: the MP layer's step (reactive) or the current block's (optimized, rho);
  // the optimized mode plans its blocks without the disturbances' held risk.
  source_->prepare(k, state_, predictionRisk());
  const auto started = std::chrono::steady_clock::now();
  const SourceStep from = source_->advance(k, state_, risk_, p.detector.heldRisk(predictionRisk()), event_, p.workspace);
  optimized_ = from.optimized;
  block_join_ = from.block_join;
  plan_started_ = from.plan_started;
  prior_command_ = from.prior_command;
  if (sc.hand_object >= 0) {  // the live world: the hand where it was seen, its prediction ahead
    state_.world.object_pose[sc.hand_object].translation() = hand_seen_;
    state_.world.object_motion_time[sc.hand_object] = hand_motion_time_;
  }
  // The loop's computation: without a wait for the worker at a block join.
  compute_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - started).count() - 1000.0 * from.wait_ms;
  const motion::MotionData& signals = p.workspace.motion;
  active_reaction_ = &kNoReaction;
  double strongest = 0.5;
  for (const int skill : sc.reaction_skills)
    if (signals.skill_activation[skill] > strongest)
      strongest = signals.skill_activation[skill], active_reaction_ = &sc.motion->skills()[skill].name;
  command_.qd = (state_.q - command_.q) / sc.dt;
  command_.q = state_.q;
  ++steps_;
  return command_;
}

}  // namespace rhomp::run
