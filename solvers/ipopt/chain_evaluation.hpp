#pragma once
/// @file
/// A ChainProblem evaluated at one trajectory x (n x T), the steps in parallel on a ThreadPool
/// with one ChainData per thread: costs l_t with their gradients and Gauss-Newton Hessians,
/// transitions f_t with A_t = df_t/dx_t, and the transition errors e_t = x_{t+1} - f_t(x_t) with
/// weights W_t = diag(L_t)^2. From them:
///   J(x)  = sum_t l_t + 1/2 sum_{t<T-1} e_t^T W_t e_t
///   g_t   = J_t^T r_t - A_t^T W_t e_t + W_{t-1} e_{t-1}                       (dJ/dx_t)
///   H_tt  = J_t^T J_t + A_t^T W_t A_t + W_{t-1},  H_{t+1,t} = -W_t A_t       (Gauss-Newton)
/// The Gauss-Newton Hessian is block tridiagonal; it is exact where residuals and transitions
/// are linear. The exact Hessian has in H_tt, instead of the cost's J_t^T J_t,
///   D_t = d/dx_t [ dl_t/dx_t - A_t(x_t)^T v_t ],  v_t = W_t e_t held fixed
///       = d^2 l_t/dx_t^2 - sum_k (v_t)_k d^2 f_k/dx_t^2
/// (H_{t+1,t} = -W_t A_t is exact: e_t is linear in x_{t+1}); evaluateCurvature() gets D_t by
/// forward differences of the exact first derivatives (n linearizations of step t, a step that
/// would leave the state domain taken backwards), symmetrized.
/// evaluateValues() computes what J needs only (Ipopt's eval_f and line search); evaluate()
/// also the derivatives. The hard-constraint form's inequalities c_t(x_t) >= 0 are
/// evaluated separately.

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "problem/chain_problem.hpp"
#include "problem/thread_pool.hpp"

namespace rhomp::ipopt {

class ChainEvaluation {
 public:
  /// Allocates all work memory; the evaluations then allocate only what the problem does.
  /// `threads` in all (0: one per core).
  explicit ChainEvaluation(const problem::ChainProblem& problem, int threads = 1);

  /// The costs and transition errors at `states` (n x T): objective() only.
  void evaluateValues(const Eigen::Ref<const Eigen::MatrixXd>& states);
  /// The same with their derivatives: objective(), gradient() and the Hessian blocks.
  void evaluate(const Eigen::Ref<const Eigen::MatrixXd>& states);
  /// After evaluate(states): D_t, used by hessianDiagonalBlock until the next evaluation.
  /// `convexify`: D_t's part beyond Gauss-Newton, S_t = D_t - J_t^T J_t, projected onto the
  /// positive semidefinite matrices (its negative eigenvalues set to 0), so that the Hessian
  /// stays positive semidefinite: Gauss-Newton plus the curvature that points the right way.
  void evaluateCurvature(const Eigen::Ref<const Eigen::MatrixXd>& states, bool convexify = false);
  /// c_t and dc_t/dx_t at `states`, stacked over t (constraintCount() rows).
  void evaluateConstraints(const Eigen::Ref<const Eigen::MatrixXd>& states);

  double objective() const;
  /// dJ/dx as n x T (column t = g_t).
  void gradient(Eigen::Ref<Eigen::MatrixXd> gradient) const;
  /// H_tt and H_{t+1,t} of the Gauss-Newton Hessian, with D_t after evaluateCurvature (n x n each).
  void hessianDiagonalBlock(int t, Eigen::Ref<Eigen::MatrixXd> block) const;
  void hessianSubdiagonalBlock(int t, Eigen::Ref<Eigen::MatrixXd> block) const;

  int constraintCount() const { return constraint_offset_.back(); }
  /// First row of c_t in the stacked constraints (t = 0 .. T; the last is the count).
  int constraintOffset(int t) const { return constraint_offset_[t]; }
  const Eigen::VectorXd& constraints() const { return constraint_values_; }
  /// dc_t/dx_t (constraintDimension(t) x n).
  const Eigen::MatrixXd& constraintJacobian(int t) const { return constraint_jacobian_[t]; }

  /// max over t of the violation of the bounds and the domain (lower <= x_t <= upper) and of
  /// c_t(x_t) >= 0 (0 when feasible); evaluates the constraints at `states`.
  double maxViolation(const Eigen::Ref<const Eigen::MatrixXd>& states);

  const problem::ChainProblem& problem() const { return problem_; }
  int threads() const { return pool_.threads(); }

 private:
  void evaluateSteps(const Eigen::Ref<const Eigen::MatrixXd>& states, bool derivatives);
  /// dl_t/dx_t - A_t^T v at x (`hessian`, `jacobian`: scratch).
  void stepGradient(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::VectorXd& v,
                    Eigen::Ref<Eigen::VectorXd> gradient, Eigen::MatrixXd& hessian, Eigen::MatrixXd& jacobian) const;

  /// Per thread: the scratch of evaluateCurvature.
  struct CurvatureScratch {
    Eigen::VectorXd x, v, base, lower, upper;
    Eigen::MatrixXd hessian, jacobian, columns;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen;
  };

  const problem::ChainProblem& problem_;
  int n_, T_;
  problem::ThreadPool pool_;
  std::vector<std::unique_ptr<problem::ChainData>> data_;  ///< per thread
  std::vector<double> cost_;                                ///< l_t
  std::vector<Eigen::VectorXd> cost_gradient_, transition_error_, weight_;
  std::vector<Eigen::MatrixXd> cost_hessian_, transition_jacobian_;  ///< J_t^T J_t (lower), full A_t
  std::vector<Eigen::MatrixXd> curvature_;  ///< D_t (full); used while has_curvature_
  bool has_curvature_ = false;
  std::vector<CurvatureScratch> curvature_scratch_;  ///< per thread, sized on first use
  std::vector<int> constraint_offset_;
  Eigen::VectorXd constraint_values_, lower_, upper_;
  std::vector<Eigen::MatrixXd> constraint_jacobian_;
};

}  // namespace rhomp::ipopt
