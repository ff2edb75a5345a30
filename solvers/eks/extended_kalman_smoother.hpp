#pragma once
/// @file
/// The iterated extended Kalman smoother of the paper's sec. III-B on a ChainProblem: each sweep
/// linearizes the costs and transitions at the current trajectory and solves the Gauss-Newton
/// step exactly. The normal equations of a chain are block tridiagonal; their block Cholesky
/// factorization is the forward (filter) pass and the back substitution the backward (RTS) pass,
/// O(T n^3) (notes/optimization.md). Levenberg-Marquardt damping mu diag(H) (Marquardt's scaling:
/// the precisions of q, a and x_0 differ by orders of magnitude) with accept/reject on the true
/// objective and Nielsen's update from the gain ratio rho = actual / predicted decrease:
/// accepted (rho > 0): mu *= max(1/3, 1 - (2 rho - 1)^3); rejected: mu *= nu, nu *= 2 (a rejected
/// sweep refactorizes the same linearization). Before a rejection the half step is evaluated (an
/// evaluation costs a fraction of a refactorization): where it lowers J it is accepted, mu *= 2.
///
/// Parallel over time steps on a ThreadPool (blocking, so it degrades gracefully on shared
/// cores): the steps are linearized in parallel, and the forward pass runs behind them on
/// whichever thread finds the next step ready (a pipeline: step t needs step t - 1 factorized);
/// the candidates' objectives are evaluated in parallel. Results do not depend on the number of
/// threads. The transition's carried rows (ChainProblem::carriedDimension, a_{t+1} = a_t) are
/// not formed as matrices. All work memory is sized at the first solve of a problem size and
/// reused: a sweep allocates nothing.
///
/// Transition Jacobians may be reused while a state stays within `relinearization_tolerance` of
/// where they were taken (AICO's relocation rule); values and cost Jacobians are always exact.
/// Each candidate is rolled out through the transition (EksSettings::rollout) and projected onto
/// the problem's stateDomain (the activations onto [0, 1]),
/// and variables on a face of it whose descent leaves it are held. Stops on a small step, a small
/// relative decrease, a small decrease against the progress so far or the sweep limit; an interruption flag, checked between sweeps, returns
/// the best trajectory found so far.

#include <atomic>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "problem/chain_problem.hpp"

namespace rhomp::problem {
class ThreadPool;
}

namespace rhomp::eks {

struct EksSettings {
  int max_sweeps = 20;
  double initial_damping = 1e-3;  ///< mu of the first sweep (0: a plain Gauss-Newton sweep)
  double step_tolerance = 1e-8;   ///< stop when max |delta| falls below it
  double relative_decrease_tolerance = 1e-10;  ///< stop when an accepted sweep lowers J by less, relative
  /// Stop when an accepted sweep lowers J by less than this fraction of what the solve has gained
  /// so far, J(initial) - J (0: off). Unlike the relative decrease it does not count the part of J
  /// no step changes (costs of the fixed x_0, pairs that stay in the margin), which on the candy
  /// blocks is most of J. It trades J for time: on `rhomp validate eks-ipopt` of candy (20 cases,
  /// seed 1, all 20 references converged) 1e-3 leaves a median gap of 3e-5 to Ipopt and a p90
  /// of 5.8 %: in the carrying phase (cases 4 .. 9) the EKS still descends slowly (1.4 .. 10 %
  /// at 1e-3; 0.1 .. 3.1 % at 1e-4 within the 20 sweeps).
  double progress_tolerance = 1e-3;
  double relinearization_tolerance = 0.0;      ///< max |x_t - x_lin,t| to reuse df/dx (0: always relinearize)
  int threads = 0;  ///< threads in all, the caller's included (0: one per core)
  /// Roll each candidate out through the transition, keeping the model's transition residuals
  /// (x'_{t+1} = f_t(x'_t) + e_t + delta_{t+1} - F_t delta_t; the gaps of Crocoddyl's FDDP are
  /// kept the same way) instead of adding the step to every state. The stiff transition term
  /// (on the candy blocks sigma_q = 1/300 per step) is then what the model predicts, and the
  /// costs see states that follow f: without it the second-order error of f, weighted by the
  /// transition precision, rejects or damps the steps where f bends (the carrying phase). On
  /// `rhomp validate eks-ipopt` of candy (20 cases, seed 1, the online budget) it lowered the
  /// largest gap to the converged Ipopt reference from 10.1 % to 3.4 % and the p90 from 5.8 % to
  /// 2.4 %. The rollout runs over t in order (serial); the costs are then evaluated in parallel.
  bool rollout = true;
  /// Add the positive part of the problem's exact transition curvature
  /// (ChainProblem::addTransitionCurvature) to the Gauss-Newton model. Off by default: on the candy
  /// blocks it changed the sweeps to converge by -35 % .. +45 % (no gain on the whole) at about a
  /// third more time per linearization (measured with the scenario's optimizer settings).
  bool transition_curvature = false;
  /// Add the positive part of the state cost's residual curvature (ChainProblem::addCostCurvature:
  /// on the horizon problem the collision distances' own Hessians, sum_p c'(d_p) Hess d_p) to the
  /// Gauss-Newton model. Where a pair is near a flat feature (rounded: radius of curvature e^2 / r)
  /// this curvature is large. Off by default: on the carrying-phase cases 4 .. 9 of the study above
  /// it changed the gaps from 5.9 / 3.1 / 0.3 / 10.1 / 2.0 / 5.8 % to 1.4 / 3.2 / 0.4 / 2.1 / 2.5 /
  /// 4.7 % at 30 .. 60 % more time per solve, and raised one short horizon's gap from 1e-6 to 1e-4.
  bool cost_curvature = false;
  /// Throws InputError for a negative sweep limit, damping or tolerance.
  void validate() const;
};

/// Wall time of a solve by phase [ms].
struct EksTimes {
  double linearize = 0.0;  ///< cost and transition derivatives, with the forward pass running behind them
  double factorize = 0.0;  ///< refactorizations after a rejected sweep, and the backward passes
  double evaluate = 0.0;   ///< objectives of the candidates (values only)
};

struct EksResult {
  Eigen::MatrixXd states;          ///< n x T, the best trajectory found
  double initial_objective = 0.0;
  double objective = 0.0;
  std::vector<double> objective_history;  ///< J after each accepted sweep, starting with J(initial)
  int sweeps = 0;                  ///< Gauss-Newton steps solved (linearized or refactorized)
  int linearizations = 0;          ///< of them, at a new trajectory
  int forward_passes = 0;          ///< factorizations: one per sweep, and the re-solves with variables fixed on the domain's faces
  double final_damping = 0.0;      ///< mu after the last sweep
  int accepted = 0;
  int transition_linearizations = 0;  ///< df_t/dx_t evaluated (at most linearizations * (T - 1))
  bool converged = false;
  bool interrupted = false;
  EksTimes times;
};

class ExtendedKalmanSmoother {
 public:
  /// Throws InputError for invalid settings. Starts the settings' threads.
  explicit ExtendedKalmanSmoother(const EksSettings& settings = {});
  ~ExtendedKalmanSmoother();
  ExtendedKalmanSmoother(ExtendedKalmanSmoother&&) noexcept;

  /// Optimizes from `initial` (n x T, e.g. the prior or the previous solution shifted). If
  /// `interrupt` becomes true the best trajectory so far is returned at the next sweep boundary.
  /// One solve at a time per smoother (it owns the work memory).
  EksResult solve(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& initial,
                  const std::atomic<bool>* interrupt = nullptr);

  /// The Gauss-Newton step with damping mu at `states`: delta (n x T) solving
  /// (H + mu diag(H)) delta = -g, H and g of the linearized objective, with the variables held
  /// that sit on a face of the domain and descend out of it. `predicted_decrease` (optional)
  /// receives the decrease of the quadratic model, -g^T delta / 2 + mu delta^T diag(H) delta / 2.
  Eigen::MatrixXd calcStep(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& states, double damping,
                           double* predicted_decrease = nullptr);

  /// Shifts a solution by `steps` for the next receding-horizon problem: x_t <- x_{t+steps}, the
  /// last states repeated (warm start).
  static Eigen::MatrixXd shifted(const Eigen::Ref<const Eigen::MatrixXd>& states, int steps);

  const EksSettings& settings() const { return settings_; }
  int threads() const;

 private:
  struct Workspace;
  EksSettings settings_;
  std::unique_ptr<problem::ThreadPool> pool_;
  std::unique_ptr<Workspace> workspace_;
};

}  // namespace rhomp::eks
