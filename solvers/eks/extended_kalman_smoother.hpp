#pragma once
/// @file
/// The iterated extended Kalman smoother of the paper's sec. III-B on a ChainProblem: each sweep
/// linearizes the residuals and transitions at the current trajectory and solves the Gauss-Newton
/// step exactly. The normal equations of a chain are block tridiagonal; their block Cholesky
/// factorization is the forward (filter) pass and the back substitution the backward (RTS) pass,
/// O(T n^3) (notes/optimization.md). Levenberg-Marquardt damping mu diag(H) (Marquardt's scaling:
/// the precisions of q, a and x_0 differ by orders of magnitude) with accept/reject on the true
/// objective and Nielsen's update from the gain ratio rho = actual / predicted decrease:
/// accepted (rho > 0): mu *= max(1/3, 1 - (2 rho - 1)^3); rejected: mu *= nu, nu *= 2.
/// Transition Jacobians (the costly part: finite differences of the RMRC step) may be reused
/// while a state stays within `relinearization_tolerance` of where they were taken (AICO's
/// relocation rule, notes/optimization.md); values and residual Jacobians are always exact.
/// Each candidate is projected onto the problem's stateDomain (the activations onto [0, 1]).
/// Stops on a small step, a small relative decrease or the sweep limit; an interruption flag,
/// checked between sweeps, returns the best trajectory found so far.

#include <atomic>
#include <vector>

#include <Eigen/Core>

#include "problem/chain_problem.hpp"

namespace rhomp::eks {

struct EksSettings {
  int max_sweeps = 20;
  double initial_damping = 1e-3;  ///< mu of the first sweep (0: a plain Gauss-Newton sweep)
  double step_tolerance = 1e-8;   ///< stop when max |delta| falls below it
  double relative_decrease_tolerance = 1e-10;  ///< stop when an accepted sweep lowers J by less, relative
  double relinearization_tolerance = 0.0;      ///< max |x_t - x_lin,t| to reuse df/dx (0: always relinearize)
};

struct EksResult {
  Eigen::MatrixXd states;          ///< n x T, the best trajectory found
  double initial_objective = 0.0;
  double objective = 0.0;
  std::vector<double> objective_history;  ///< J after each accepted sweep, starting with J(initial)
  int sweeps = 0;                  ///< linearizations solved
  double final_damping = 0.0;      ///< mu after the last sweep
  int accepted = 0;
  int transition_linearizations = 0;  ///< df_t/dx_t evaluated (at most sweeps * (T - 1))
  bool converged = false;
  bool interrupted = false;
};

class ExtendedKalmanSmoother {
 public:
  explicit ExtendedKalmanSmoother(const EksSettings& settings = {}) : settings_(settings) {}

  /// Optimizes from `initial` (n x T, e.g. the prior or the previous solution shifted). If
  /// `interrupt` becomes true the best trajectory so far is returned at the next sweep boundary.
  EksResult solve(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& initial,
                  const std::atomic<bool>* interrupt = nullptr) const;

  /// Transition Jacobians kept between sweeps, with the states they were taken at.
  struct LinearizationCache {
    double tolerance = 0.0;
    std::vector<Eigen::MatrixXd> jacobian;
    std::vector<Eigen::VectorXd> point;
    int evaluations = 0;
  };
  /// The Gauss-Newton step with damping mu at `states`: delta (n x T) solving
  /// (H + mu diag(H)) delta = -g, H and g of the linearized objective, with the variables held
  /// that sit on a face of the domain and descend out of it. `predicted_decrease` (optional)
  /// receives the decrease of the quadratic model, -g^T delta / 2 + mu delta^T diag(H) delta / 2;
  /// `cache` (optional) reuses transition Jacobians within its tolerance.
  static Eigen::MatrixXd calcStep(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& states,
                                  double damping, double* predicted_decrease = nullptr, LinearizationCache* cache = nullptr);

  /// Shifts a solution by `steps` for the next receding-horizon problem: x_t <- x_{t+steps}, the
  /// last states repeated (warm start).
  static Eigen::MatrixXd shifted(const Eigen::Ref<const Eigen::MatrixXd>& states, int steps);

 private:
  EksSettings settings_;
};

}  // namespace rhomp::eks
