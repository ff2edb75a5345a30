#pragma once
/// @file
/// The structure every horizon problem of rhomp has (eq. 11 as a MAP problem): states
/// x_0 .. x_{T-1}, a transition x_{t+1} = f_t(x_t) + noise, and a cost of each state. With
/// whitened residuals (precisions folded in as square roots) the negative log posterior is
///   J(x) = sum_t l_t(x_t) + 1/2 sum_{t<T-1} |L_t (x_{t+1} - f_t(x_t))|^2,
///   l_t(x_t) = 1/2 sum_k |r_{t,k}(x_t)|^2  (a named sum of residual terms, Crocoddyl's CostModelSum),
/// L_t = diag of the transition's square-root precision. The EKS (solvers/eks) and the Ipopt
/// reference read this one interface, so their results are comparable by construction.
///
/// Model / data split (Crocoddyl, Pinocchio): a problem is immutable; every evaluator (a solver
/// thread) owns a ChainData from createData() and the calc functions write only into it. The value
/// functions (calcCost, calcTransition) serve objective evaluations and line-search trials; the
/// Diff variants also give the derivatives of a linearization.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rhomp::problem {

/// How a cost term's Jacobian is stored in ChainData::term_jacobian.
enum class TermShape {
  Dense,     ///< dimension x variables
  Diagonal,  ///< dimension == variables and r_i depends on x[first + i] only: one column, dr_i/dx_{first+i}
};

/// How a term's residual r becomes its cost (Crocoddyl's activation models).
enum class TermActivation {
  Quadratic,    ///< l = 1/2 |r|^2 (r whitened): Gauss-Newton Hessian J^T J
  Elementwise,  ///< l = sum_i a_i(r_i), the problem gives a_i, a_i' and a_i'' (ChainData::activation*):
                ///< gradient J^T a', Hessian J^T diag(a'') J, exact but for the residual's own curvature
};

/// One named item of the state cost: a residual of `dimension` rows that depends on the variables
/// [first, first + variables) of x_t, and its activation.
struct CostTerm {
  std::string name;
  int dimension = 0;
  int first = 0, variables = 0;
  TermShape shape = TermShape::Dense;
  TermActivation activation = TermActivation::Quadratic;
  int offset = 0;  ///< its first row in ChainData::residual (set by ChainProblem::setCostTerms)
};

/// The workspace of one evaluator of a ChainProblem. Problems derive their own from it.
struct ChainData {
  virtual ~ChainData() = default;
  Eigen::VectorXd residual;                    ///< r_t, the terms stacked in costTerms() order
  std::vector<Eigen::MatrixXd> term_jacobian;  ///< per term (TermShape), from calcCostDiff
  /// Per elementwise term: a_i(r_i) (calcCost, calcCostDiff), a_i' and a_i'' (calcCostDiff); empty
  /// for quadratic terms.
  std::vector<Eigen::VectorXd> activation, activation_gradient, activation_hessian;
  Eigen::VectorXd next;                        ///< f_t(x_t)
  /// d f_t / d x_t without the carried rows (ChainProblem::carriedDimension): (n - c) x n
  Eigen::MatrixXd transition_jacobian;
  /// Scratch of the Gauss-Newton accumulation (addCostGaussNewton): the non-zero rows of a dense term.
  Eigen::MatrixXd compact_jacobian;
};

class ChainProblem {
 public:
  virtual ~ChainProblem() = default;
  /// Unique per problem object: solvers keep their workspaces (ChainData) for the same id.
  std::uint64_t id() const { return id_; }
  virtual int steps() const = 0;           ///< T
  virtual int stateDimension() const = 0;  ///< n, the same for every t
  /// The last c components of x are carried unchanged by the transition (as a_{t+1} = a_t of
  /// eq. 11): f_t(x)_i = x_i for them, and their rows of df/dx are those of the identity.
  virtual int carriedDimension() const { return 0; }

  /// The named terms of the state cost, the same for every t (their weights may depend on t).
  const std::vector<CostTerm>& costTerms() const { return terms_; }
  int residualDimension() const { return residual_dimension_; }

  /// A workspace for one evaluator (one per thread), sized once.
  virtual std::unique_ptr<ChainData> createData() const = 0;

  /// r_t(x_t) into data.residual.
  virtual void calcCost(ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const = 0;
  /// r_t(x_t) and every term's Jacobian into data.
  virtual void calcCostDiff(ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const = 0;
  /// f_t(x_t) into data.next, t < T - 1.
  virtual void calcTransition(ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const = 0;
  /// f_t(x_t) and df_t/dx_t (the rows that are not carried) into data.
  virtual void calcTransitionDiff(ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const = 0;
  /// The diagonal of L_t, t < T - 1.
  virtual const Eigen::VectorXd& transitionSqrtPrecision(int t) const = 0;
  /// Second-order information of the transition beyond Gauss-Newton, where a problem has it
  /// exactly: after calcTransitionDiff(data, t, x), adds sum_k v_k d^2 f_k / dx^2 (v of size
  /// n - carried) to the lower triangle of `hessian` (n x n) in the variables it covers (the
  /// solvers pass v = -W_t e_t, the weighted transition error). Default: nothing (Gauss-Newton).
  virtual void addTransitionCurvature(ChainData& /*data*/, int /*t*/, const Eigen::Ref<const Eigen::VectorXd>& /*v*/,
                                      Eigen::Ref<Eigen::MatrixXd> /*hessian*/) const {}

  /// Second-order information of the state cost beyond Gauss-Newton, where a problem has it
  /// exactly: after calcCostDiff(data, t, x), adds the residuals' own curvature
  /// sum_i a_i'(r_i) d^2 r_i / dx^2 of its elementwise terms to the lower triangle of `hessian`
  /// (n x n). Default: nothing.
  virtual void addCostCurvature(ChainData& /*data*/, int /*t*/, Eigen::Ref<Eigen::MatrixXd> /*hessian*/) const {}

  /// The box outside which the problem is flat in x_t (e.g. activations the transition clips to
  /// [0, 1]): restricting x_t to it changes no minimum and keeps derivative-based solvers off
  /// the kinks at its faces (the soft Ipopt formulation's bounds). Default: unbounded.
  virtual void stateDomain(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const;

  /// The hard-constraint form (the Ipopt reference's second formulation, solvers/ipopt): bounds
  /// lower <= x_t <= upper and inequalities c_t(x_t) >= 0. Defaults: unbounded, none.
  virtual void stateBounds(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const;
  virtual int constraintDimension(int /*t*/) const { return 0; }
  /// c_t(x_t) and dc_t/dx_t (constraintDimension(t) x n).
  virtual void calcConstraints(ChainData& /*data*/, int /*t*/, const Eigen::Ref<const Eigen::VectorXd>& /*x*/,
                               Eigen::Ref<Eigen::VectorXd> /*values*/, Eigen::Ref<Eigen::MatrixXd> /*jacobian*/) const {}

  // ---- built on the functions above --------------------------------------------------------
  /// J(x) for the stacked states (n x T).
  double calcObjective(ChainData& data, const Eigen::Ref<const Eigen::MatrixXd>& states) const;
  /// J split by term: one entry per cost term, then the transition; they sum to J.
  Eigen::VectorXd calcObjectiveTerms(ChainData& data, const Eigen::Ref<const Eigen::MatrixXd>& states) const;
  /// The names of calcObjectiveTerms' entries ("transition" last).
  std::vector<std::string> objectiveTermNames() const;
  /// The full df_t/dx_t (n x n) from data after calcTransitionDiff: the carried rows added.
  void fullTransitionJacobian(const ChainData& data, Eigen::Ref<Eigen::MatrixXd> jacobian) const;
  /// l_t from data after calcCost or calcCostDiff (every term's cost, summed in order).
  double costValue(const ChainData& data) const;
  /// The cost of term k from data.
  double termCost(const ChainData& data, std::size_t k) const;
  /// After calcCostDiff: gradient += dl_t/dx_t and the lower triangle of hessian += the
  /// Gauss-Newton Hessian of l_t (J^T J, or J^T diag(a'') J for elementwise terms), term by term
  /// over the rows that depend on x_t.
  void addCostGaussNewton(ChainData& data, Eigen::Ref<Eigen::VectorXd> gradient, Eigen::Ref<Eigen::MatrixXd> hessian) const;

 protected:
  ChainProblem();
  /// Sets the named terms (their offsets follow their order). Derived problems call it once.
  void setCostTerms(std::vector<CostTerm> terms);
  /// Sizes the generic fields of `data` for this problem.
  void initData(ChainData& data) const;

 private:
  std::uint64_t id_;
  std::vector<CostTerm> terms_;
  int residual_dimension_ = 0;
};

}  // namespace rhomp::problem
