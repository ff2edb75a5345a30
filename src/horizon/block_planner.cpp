#include "horizon/block_planner.hpp"

#include <chrono>
#include <limits>
#include <stdexcept>
#include <thread>

#include "common/fault_injection.hpp"
#include "common/stopwatch.hpp"

namespace rhomp::horizon {

namespace {
eks::EksSettings withThreads(eks::EksSettings settings, int threads) {
  if (threads >= 0) settings.threads = threads;
  return settings;
}
}  // namespace

BlockPlanner::BlockPlanner(const HorizonConfig& config, int threads)
    : config_(config), workspace_(config.simulator->createWorkspace()), smoother_(withThreads(config.optimizer.eks, threads)),
      problem_(makeHorizonProblem(config)), data_(problem_->createData()) {}

const BlockPlan& BlockPlanner::plan(const predict::SimulationState& start, double risk, const Eigen::MatrixXd* previous,
                                    const std::atomic<bool>* interrupt) {
  const HorizonConfig& s = config_;
  auto started = std::chrono::steady_clock::now();
  predict::SimulationState from = start;
  predict::KinematicSimulator::startJoinBlend(from, s.receding_horizon.join_blend_steps);
  plan_.prior = s.simulator->predict(from, s.horizon_steps, risk, workspace_);
  plan_.prediction_ms = millisecondsSince(started);

  started = std::chrono::steady_clock::now();
  problem_->setPrior(plan_.prior);
  const Eigen::MatrixXd prior_states = problem_->priorStates();
  plan_.prior_objective = problem_->calcObjective(*data_, prior_states);  // (summed as the EKS sums it)
  plan_.warm_started = false;
  Eigen::MatrixXd warm;
  if (previous && previous->cols() == prior_states.cols() && previous->rows() == prior_states.rows()) {
    warm = warmStart(*problem_, *data_, *previous, s.block_steps);
    plan_.warm_started = problem_->calcObjective(*data_, warm) < plan_.prior_objective;
  }
  // A failing optimizer costs the block its optimization, never the run: the block is then the
  // MP prediction (optimizedBy is false for no accepted sweep or a non-finite result).
  plan_.optimizer_error.clear();
  try {
    fault_injection::Faults& faults = fault_injection::faults();
    if (faults.optimizer_throws) throw std::runtime_error("injected optimizer failure (fault injection)");
    if (faults.optimizer_delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(faults.optimizer_delay_ms.load()));
    plan_.result = smoother_.solve(*problem_, plan_.warm_started ? warm : prior_states, interrupt);
    if (faults.optimizer_nan) plan_.result.states.setConstant(std::numeric_limits<double>::quiet_NaN());
  } catch (const std::exception& error) {
    plan_.result = eks::EksResult{};
    plan_.result.states = prior_states;
    plan_.result.initial_objective = plan_.result.objective = plan_.prior_objective;
    plan_.optimizer_error = error.what();
  }
  plan_.optimized = BlockPlan::optimizedBy(plan_.result);
  plan_.intervention_rad =
      plan_.optimized ? (plan_.result.states.topRows(plan_.prior.q.rows()) - plan_.prior.q).cwiseAbs().maxCoeff() : 0.0;
  plan_.optimization_ms = millisecondsSince(started);
  const Eigen::VectorXd prior_terms = problem_->calcObjectiveTerms(*data_, prior_states);  // J split by term
  const std::vector<std::string> names = problem_->objectiveTermNames();
  plan_.prior_touches_cost = false;
  for (std::size_t k = 0; k < names.size(); ++k)
    plan_.prior_touches_cost =
        plan_.prior_touches_cost || ((names[k] == "collision" || names[k] == "joint limit") && prior_terms[k] > 0.0);
  return plan_;
}

Eigen::MatrixXd BlockPlanner::warmStart(const optimize::HorizonProblem& problem, problem::ChainData& data,
                                        const Eigen::Ref<const Eigen::MatrixXd>& previous, int block_steps) {
  Eigen::MatrixXd warm = problem.priorStates();
  const int dof = problem.dof(), mps = problem.carriedDimension(), steps = static_cast<int>(warm.cols());
  const int overlap = steps - block_steps;
  if (overlap > 1) warm.bottomRows(mps).middleCols(1, overlap - 1) = previous.bottomRows(mps).middleCols(block_steps + 1, overlap - 1);
  for (int t = 0; t + 1 < steps; ++t) {  // q_{t+1} = f_t(q_t, a_t) of eq. 11
    problem.calcTransition(data, t, warm.col(t));
    warm.col(t + 1).head(dof) = data.next.head(dof);
  }
  return warm;
}

}  // namespace rhomp::horizon
