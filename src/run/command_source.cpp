#include "run/command_source.hpp"

#include "common/input_error.hpp"
#include "horizon/block_planner.hpp"
#include "horizon/receding_horizon.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::run {

namespace {

/// The scenario, if --mode optimized can run it (T_h > T_s), else InputError.
const scenario::Scenario& forOptimizedMode(const scenario::Scenario& scenario) {
  if (scenario.horizon_steps <= scenario.block_steps)
    throw InputError(scenario.file + ": parameters.horizon_steps (" + std::to_string(scenario.horizon_steps) +
                     ") must exceed parameters.block_steps (" + std::to_string(scenario.block_steps) + ") for --mode optimized");
  return scenario;
}

/// The MP layer alone: q_{k+1} = q_k + its RMRC step under the sensed risk.
class ReactiveSource final : public CommandSource {
 public:
  explicit ReactiveSource(const predict::KinematicSimulator& simulator) : simulator_(simulator) {}
  SourceStep advance(int, predict::SimulationState& state, double risk, double, DisturbanceEvent,
                     predict::SimulatorWorkspace& workspace) override {
    simulator_.step(state, risk, workspace);
    return {};
  }
  Eigen::Ref<const Eigen::MatrixXd> blockTrajectory() const override { return empty_; }
  Eigen::Ref<const Eigen::MatrixXd> blockPrior() const override { return empty_; }

 private:
  const predict::KinematicSimulator& simulator_;
  Eigen::MatrixXd empty_;
};

/// Every T_s steps a block predicted and optimized from the state it starts in; the MP layer
/// executes its commands under the sensed risk.
class OptimizedSource final : public CommandSource {
 public:
  explicit OptimizedSource(const scenario::Scenario& scenario)
      : simulator_(*scenario.simulator), block_steps_(scenario.block_steps), planner_(scenario::horizonConfig(forOptimizedMode(scenario))) {}
  void prepare(int k, const predict::SimulationState& state, double held_risk) override {
    planned_ = k % block_steps_ == 0;
    if (!planned_) return;
    plan_ = &planner_.plan(state, held_risk, plan_ ? &plan_->result.states : nullptr);
    block_start_ = k;
  }
  SourceStep advance(int k, predict::SimulationState& state, double risk, double, DisturbanceEvent,
                     predict::SimulatorWorkspace& workspace) override {
    const int j = k - block_start_ + 1;
    simulator_.stepTo(state, risk, plan_->q(j), workspace);
    prior_column_ = plan_->prior.q.col(j);
    return {plan_->optimized, planned_ && k > 0, planned_, &prior_column_, 0.0};
  }
  Eigen::Ref<const Eigen::MatrixXd> blockTrajectory() const override {
    if (!plan_) return empty_;
    return plan_->optimized ? plan_->result.states.topRows(plan_->prior.q.rows()) : plan_->prior.q;
  }
  Eigen::Ref<const Eigen::MatrixXd> blockPrior() const override { return plan_ ? plan_->prior.q : empty_; }
  const horizon::BlockPlan* plan() const override { return plan_; }

 private:
  const predict::KinematicSimulator& simulator_;
  int block_steps_;
  horizon::BlockPlanner planner_;
  const horizon::BlockPlan* plan_ = nullptr;
  int block_start_ = 0;
  bool planned_ = false;
  Eigen::VectorXd prior_column_;  ///< the plan's prior at the command's step
  Eigen::MatrixXd empty_;         ///< before the first block
};

/// The interruptible receding horizon: the scheduler's command, executed by the MP layer under
/// the risk its block was predicted with.
class RhoSource final : public CommandSource {
 public:
  RhoSource(const scenario::Scenario& scenario, const predict::SimulationState& initial, bool wall_clock)
      : simulator_(*scenario.simulator),
        scheduler_(scenario::horizonConfig(scenario), wall_clock ? horizon::Clock::Wall : horizon::Clock::Simulated) {
    scheduler_.start(initial, 0.0);  // before the clock starts, with no disturbance known yet
  }
  SourceStep advance(int k, predict::SimulationState& state, double, double held_risk, DisturbanceEvent event,
                     predict::SimulatorWorkspace& workspace) override {
    const horizon::RiskEvent risk_event = event == DisturbanceEvent::Onset     ? horizon::RiskEvent::Onset
                                          : event == DisturbanceEvent::Release ? horizon::RiskEvent::Release
                                                                               : horizon::RiskEvent::None;
    const Eigen::VectorXd& next = scheduler_.command(k, state, held_risk, risk_event);
    simulator_.stepTo(state, scheduler_.blockRisk(), next, workspace);
    return {scheduler_.source() == horizon::BlockSource::Optimized, k > 0 && scheduler_.blockJoin(), false,
            &scheduler_.priorCommand(), scheduler_.lastWaitMs()};
  }
  Eigen::Ref<const Eigen::MatrixXd> blockTrajectory() const override { return scheduler_.currentBlockQ(); }
  Eigen::Ref<const Eigen::MatrixXd> blockPrior() const override { return scheduler_.currentBlockPrior(); }
  const horizon::RecedingHorizonScheduler* scheduler() const override { return &scheduler_; }

 private:
  const predict::KinematicSimulator& simulator_;
  horizon::RecedingHorizonScheduler scheduler_;
};

}  // namespace

std::unique_ptr<CommandSource> makeCommandSource(RunMode mode, const scenario::Scenario& scenario, const predict::SimulationState& initial,
                                                 bool wall_clock) {
  switch (mode) {
    case RunMode::Reactive: return std::make_unique<ReactiveSource>(*scenario.simulator);
    case RunMode::Optimized: return std::make_unique<OptimizedSource>(scenario);
    case RunMode::Rho: return std::make_unique<RhoSource>(scenario, initial, wall_clock);
  }
  throw std::logic_error("makeCommandSource: unknown mode");
}

}  // namespace rhomp::run
