#pragma once
/// @file
/// One block of the receding horizon (paper sec. III-IV): from the state a block starts in, the
/// kinematic prediction of the MP layer over T_h steps is the prior (Q, A); the horizon problem
/// of eq. 11 around it is optimized by the EKS; the first T_s steps of the result are executed.
/// The EKS starts from the better (lower J) of the prior and the warm start: the previous
/// solution's activations shifted by T_s, the joint positions simulated anew (warmStart).

#include <atomic>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "eks/extended_kalman_smoother.hpp"
#include "horizon/horizon_config.hpp"
#include "optimize/horizon_problem.hpp"
#include "predict/kinematic_simulator.hpp"

namespace rhomp::horizon {

struct BlockPlan {
  predict::Prediction prior;        ///< the MP prediction, T_h steps
  eks::EksResult result;            ///< result.states: the optimized (q; a), n x T_h
  double prior_objective = 0.0;     ///< J of the prior
  bool warm_started = false;        ///< the EKS started from the shifted previous solution
  /// The block is the EKS's (optimizedBy(result)); false: it is the kinematic prediction.
  bool optimized = false;
  /// Minimal intervention: max_t,i |q*_t,i - q_prior_t,i| [rad] (0 when not optimized), and
  /// whether the prior touched a cost (a pair inside the collision margin, a joint inside its
  /// limit margin: the collision or joint-limit term of eq. 11 is not 0 there).
  double intervention_rad = 0.0;
  bool prior_touches_cost = false;
  double prediction_ms = 0.0, optimization_ms = 0.0;
  /// Non-empty: the optimizer threw this (the block is the MP prediction).
  std::string optimizer_error;

  /// q_t of the block: the optimized horizon's, or the prediction's when not optimized.
  Eigen::Ref<const Eigen::VectorXd> q(int t) const {
    if (optimized) return result.states.col(t).head(prior.q.rows());
    return prior.q.col(t);
  }
  /// At least one accepted sweep and finite states: sweeps that were all rejected changed nothing.
  static bool optimizedBy(const eks::EksResult& result) { return result.accepted > 0 && result.states.allFinite(); }
};

class BlockPlanner {
 public:
  /// Keeps a copy of the config (its simulator must outlive the planner).
  /// `threads`: of the EKS, the caller's included (-1: the config's optimizer.eks.threads).
  explicit BlockPlanner(const HorizonConfig& config, int threads = -1);

  /// Predicts T_h steps from `start`, `risk` the floor of its risk (its first steps blending from start's
  /// last step: receding_horizon.join_blend_steps), optimizes, and returns the plan (valid
  /// until the next call). `previous`: the optimized states of the block before, which started
  /// T_s steps earlier (nullptr: none), for the warm start. `interrupt` is passed to the EKS.
  const BlockPlan& plan(const predict::SimulationState& start, double risk, const Eigen::MatrixXd* previous = nullptr,
                        const std::atomic<bool>* interrupt = nullptr);

  /// The warm start of `problem` (its prior set) from `previous`, the solution of the block that
  /// started T_s steps earlier, shifted as DDP shifts its controls: the activations a_t of
  /// `previous` at t + T_s (the last T_s and a_0 the prior's), x_0 the prior's (the state the
  /// block starts in), and q_{t+1} = f_t(q_t, a_t) simulated with the new prior's held MP commands.
  /// The old joint positions are not kept: they followed the MP commands of the old prediction,
  /// which differ from the new one's (the new prediction starts where the executed block ended).
  static Eigen::MatrixXd warmStart(const optimize::HorizonProblem& problem, problem::ChainData& data,
                                   const Eigen::Ref<const Eigen::MatrixXd>& previous, int block_steps);

 private:
  HorizonConfig config_;
  predict::SimulatorWorkspace workspace_;
  eks::ExtendedKalmanSmoother smoother_;
  BlockPlan plan_;
  std::unique_ptr<optimize::HorizonProblem> problem_;  ///< one for every block (the EKS keeps its workspace)
  std::unique_ptr<problem::ChainData> data_;
};

}  // namespace rhomp::horizon
