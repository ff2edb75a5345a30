#pragma once
/// @file
/// One block of the receding horizon (paper sec. III-IV): from the state a block starts in, the
/// kinematic prediction of the MP layer over T_h steps is the prior (Q, A); the horizon problem
/// of eq. 11 around it is optimized by the EKS; the first T_s steps of the result are executed.
/// The EKS starts from the better (lower J) of the prior and the previous solution shifted by
/// T_s (its missing tail taken from the prior): the warm start.

#include <atomic>
#include <memory>

#include <Eigen/Core>

#include "eks/extended_kalman_smoother.hpp"
#include "predict/kinematic_simulator.hpp"
#include "optimize/horizon_problem.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::horizon {

struct BlockPlan {
  predict::Prediction prior;        ///< the MP prediction, T_h steps
  eks::EksResult result;            ///< result.states: the optimized (q; a), n x T_h
  double prior_objective = 0.0;     ///< J of the prior
  bool warm_started = false;        ///< the EKS started from the shifted previous solution
  double prediction_ms = 0.0, optimization_ms = 0.0;

  /// q_t of the optimized horizon.
  auto q(int t) const { return result.states.col(t).head(prior.q.rows()); }
};

class BlockPlanner {
 public:
  /// Keeps a reference to the scenario (it must outlive the planner).
  /// `threads`: of the EKS, the caller's included (-1: the scenario's optimizer.eks.threads).
  explicit BlockPlanner(const scenario::Scenario& scenario, int threads = -1);

  /// Predicts T_h steps from `start` with the risk held, optimizes, and returns the plan (valid
  /// until the next call). `previous`: the optimized states of the block before, which started
  /// T_s steps earlier (nullptr: none), for the warm start. `interrupt` is passed to the EKS.
  const BlockPlan& plan(const predict::SimulationState& start, double risk, const Eigen::MatrixXd* previous = nullptr,
                        const std::atomic<bool>* interrupt = nullptr);

  /// The warm start of the next block: `previous` shifted by T_s, its missing last T_s states and
  /// x_0 (the state the block starts in) taken from the new prior's states.
  static Eigen::MatrixXd warmStart(const Eigen::Ref<const Eigen::MatrixXd>& previous,
                                   const Eigen::Ref<const Eigen::MatrixXd>& prior_states, int block_steps);

 private:
  const scenario::Scenario& scenario_;
  predict::SimulatorWorkspace workspace_;
  eks::ExtendedKalmanSmoother smoother_;
  BlockPlan plan_;
  std::unique_ptr<optimize::HorizonProblem> problem_;  ///< one for every block (the EKS keeps its workspace)
  std::unique_ptr<problem::ChainData> data_;
};

}  // namespace rhomp::horizon
