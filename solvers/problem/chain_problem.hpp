#pragma once
/// @file
/// The structure every horizon problem of rhomp has (eq. 11 as a MAP problem): states
/// x_0 .. x_{T-1}, a transition x_{t+1} = f_t(x_t) + noise, and residuals of each state. With
/// whitened residuals (their precisions folded in as square roots) the negative log posterior is
///   J(x) = 1/2 sum_t |r_t(x_t)|^2 + 1/2 sum_{t<T-1} |L_t (x_{t+1} - f_t(x_t))|^2,
/// L_t = diag of the transition's square-root precision. The EKS (solvers/eks) and the Ipopt
/// reference read this one interface, so their results are comparable by construction.

#include <Eigen/Core>

namespace rhomp::problem {

class ChainProblem {
 public:
  virtual ~ChainProblem() = default;
  virtual int steps() const = 0;            ///< T
  virtual int stateDimension() const = 0;   ///< n, the same for every t
  virtual int residualDimension(int t) const = 0;
  /// Whitened residual r_t(x_t) and its Jacobian dr_t/dx_t (residualDimension(t) x n).
  virtual void calcResidual(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> residual,
                            Eigen::Ref<Eigen::MatrixXd> jacobian) const = 0;
  /// f_t(x_t) and df_t/dx_t (n x n), t < T - 1.
  virtual void calcTransition(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next,
                              Eigen::Ref<Eigen::MatrixXd> jacobian) const = 0;
  /// f_t(x_t) alone (for objective evaluations); the default calls calcTransition.
  virtual void calcTransitionValue(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next) const;
  /// The diagonal of L_t, t < T - 1.
  virtual Eigen::VectorXd transitionSqrtPrecision(int t) const = 0;

  /// The box outside which the problem is flat in x_t (e.g. activations the transition clips to
  /// [0, 1]): restricting x_t to it changes no minimum and keeps derivative-based solvers off
  /// the kinks at its faces (the soft Ipopt formulation's bounds). Default: unbounded.
  virtual void stateDomain(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const;

  /// The hard-constraint form (the Ipopt reference's second formulation, solvers/ipopt): bounds
  /// lower <= x_t <= upper and inequalities c_t(x_t) >= 0. Defaults: unbounded, none.
  virtual void stateBounds(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const;
  virtual int constraintDimension(int /*t*/) const { return 0; }
  /// c_t(x_t) and dc_t/dx_t (constraintDimension(t) x n).
  virtual void calcConstraints(int /*t*/, const Eigen::Ref<const Eigen::VectorXd>& /*x*/, Eigen::Ref<Eigen::VectorXd> /*values*/,
                               Eigen::Ref<Eigen::MatrixXd> /*jacobian*/) const {}

  /// J(x) for the stacked states (n x T).
  double calcObjective(const Eigen::Ref<const Eigen::MatrixXd>& states) const;
};

}  // namespace rhomp::problem
