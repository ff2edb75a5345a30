#pragma once
/// @file
/// The Ipopt reference solver of the horizon problem (eq. 11) over any ChainProblem: one NLP in
/// all states x = (x_0, ..., x_{T-1}) stacked (n T variables), with the exact objective J and
/// its gradient from the problem's Jacobians (ipopt/chain_evaluation.hpp).
///  - Formulation::Soft: min J(x) with x_t in the problem's stateDomain only (where J is not
///    flat; this changes no minimum): the problem the EKS solves, the ground truth for both.
///  - Formulation::Hard: min J(x) s.t. lower_t <= x_t <= upper_t (stateBounds, within the
///    domain) and c_t(x_t) >= 0 (calcConstraints; constraint Jacobian dense per state block).
/// Hessian (HessianMode): the sparse Gauss-Newton matrix (block tridiagonal J^T J), the exact
/// Hessian of J (Gauss-Newton plus the residuals' and transitions' second-order terms, from
/// forward differences of the exact first derivatives: ChainEvaluation::evaluateCurvature), the
/// same convexified (its part beyond Gauss-Newton projected per time step onto the positive
/// semidefinite matrices: no inertia correction needed, but the negative curvature is lost), or
/// Ipopt's limited-memory BFGS. In the hard form the constraints' curvature sum_i lambda_i c_i''
/// is left out.
/// Ipopt's headers stay in the .cpp.

#include <string>

#include <Eigen/Core>

#include "problem/chain_problem.hpp"

namespace rhomp::ipopt {

enum class Formulation { Soft, Hard };
enum class HessianMode { GaussNewton, Exact, Convexified, LimitedMemory };

struct IpoptSettings {
  Formulation formulation = Formulation::Soft;
  HessianMode hessian = HessianMode::GaussNewton;
  double tolerance = 1e-8;             ///< Ipopt `tol` (scaled KKT error)
  double acceptable_tolerance = 1e-6;  ///< Ipopt `acceptable_tol`
  int max_iterations = 500;
  double max_cpu_seconds = 1e6;
  int print_level = 0;                 ///< 0 .. 12; the banner is always off (`sb yes`)
  int threads = 0;                     ///< of the evaluations, the caller's included (0: one per core)
  /// Throws InputError for non-positive tolerances or limits, negative threads, or a print level outside 0 .. 12.
  void validate() const;
};

struct IpoptResult {
  Eigen::MatrixXd states;        ///< n x T: Ipopt's last iterate (the initial guess if it never started)
  double initial_objective = 0.0;
  double objective = 0.0;        ///< J(states)
  int iterations = 0;
  bool success = false;          ///< solved, or solved to the acceptable level
  std::string status;            ///< Ipopt's return status as text (with a callback's error, if one failed)
  /// After a failure: `states` is the feasible point of lowest J that Ipopt evaluated (lower
  /// than its last iterate's), not the last iterate.
  bool returned_best_feasible = false;
  double solve_seconds = 0.0;    ///< wall time of the Ipopt call (OptimizeTNLP: no set-up)
  /// Ipopt's scaled KKT error at its last iterate (its `tol` applies to it); NaN if it never iterated.
  double kkt_error = 0.0;
  /// Hard formulation: max violation of the bounds, the domain and c_t >= 0 (Soft: 0).
  double max_constraint_violation = 0.0;
};

class IpoptSolver {
 public:
  /// Throws InputError for invalid settings.
  explicit IpoptSolver(const IpoptSettings& settings = {});

  /// Solves from `initial` (n x T). Throws InputError if `initial` has the wrong size or is not
  /// finite; Ipopt failures are reported in the result (success = false, status).
  IpoptResult solve(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& initial) const;

  const IpoptSettings& settings() const { return settings_; }

 private:
  IpoptSettings settings_;
};

std::string toString(Formulation formulation);
std::string toString(HessianMode mode);

}  // namespace rhomp::ipopt
