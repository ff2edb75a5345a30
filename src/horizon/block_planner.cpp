#include "horizon/block_planner.hpp"

#include <chrono>

namespace rhomp::horizon {

namespace {
double millisecondsSince(std::chrono::steady_clock::time_point started) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
}
}  // namespace

BlockPlanner::BlockPlanner(const scenario::Scenario& scenario)
    : scenario_(scenario), workspace_(scenario.simulator->createWorkspace()), smoother_(scenario.optimizer.eks) {}

const BlockPlan& BlockPlanner::plan(const predict::SimulationState& start, double risk, const std::atomic<bool>* interrupt) {
  const scenario::Scenario& s = scenario_;
  auto started = std::chrono::steady_clock::now();
  // The previous solution shifted by T_s, before the prior it was built on is replaced.
  Eigen::MatrixXd warm;
  if (has_previous_) warm = eks::ExtendedKalmanSmoother::shifted(plan_.result.states, s.block_steps);
  plan_.prior = s.simulator->predict(start, s.horizon_steps, risk, workspace_);
  plan_.prediction_ms = millisecondsSince(started);

  started = std::chrono::steady_clock::now();
  problem_ = std::make_unique<problem::HorizonProblem>(*s.simulator, plan_.prior, s.optimizer.similarity, s.optimizer.precision,
                                                       s.rmrc->collisionParams(), s.optimizer.joint_limits);
  const Eigen::MatrixXd prior_states = problem_->priorStates();
  plan_.prior_objective = problem_->calcObjective(prior_states);
  plan_.warm_started = false;
  if (has_previous_) {
    const int T = s.horizon_steps, kept = T - s.block_steps;
    warm.rightCols(T - kept) = prior_states.rightCols(T - kept);
    warm.col(0) = prior_states.col(0);  // x_0 is the state the block starts in
    plan_.warm_started = problem_->calcObjective(warm) < plan_.prior_objective;
  }
  plan_.result = smoother_.solve(*problem_, plan_.warm_started ? warm : prior_states, interrupt);
  plan_.optimization_ms = millisecondsSince(started);
  has_previous_ = true;
  return plan_;
}

}  // namespace rhomp::horizon
