#include "ipopt/ipopt_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <string>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include "common/input_error.hpp"
#include "common/stopwatch.hpp"
#include "ipopt/chain_evaluation.hpp"

namespace rhomp::ipopt {
namespace {

using Ipopt::Index;
using Ipopt::Number;

/// Ipopt reads bounds beyond +-1e19 as absent (nlp_lower/upper_bound_inf).
constexpr double kNoBound = 1e20;
/// Of c_t >= 0, for the best feasible iterate (Ipopt's default constr_viol_tol is 1e-4).
constexpr double kFeasibilityTolerance = 1e-9;

std::string statusText(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded: return "solved";
    case Ipopt::Solved_To_Acceptable_Level: return "solved to acceptable level";
    case Ipopt::Infeasible_Problem_Detected: return "infeasible problem detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "search direction became too small";
    case Ipopt::Diverging_Iterates: return "diverging iterates";
    case Ipopt::User_Requested_Stop: return "user requested stop";
    case Ipopt::Feasible_Point_Found: return "feasible point found";
    case Ipopt::Maximum_Iterations_Exceeded: return "maximum iterations exceeded";
    case Ipopt::Restoration_Failed: return "restoration failed";
    case Ipopt::Error_In_Step_Computation: return "error in step computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "maximum CPU time exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "not enough degrees of freedom";
    case Ipopt::Invalid_Problem_Definition: return "invalid problem definition";
    case Ipopt::Invalid_Option: return "invalid option";
    case Ipopt::Invalid_Number_Detected: return "invalid number (NaN or Inf) in an evaluation";
    case Ipopt::Unrecoverable_Exception: return "unrecoverable exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "exception thrown outside Ipopt";
    case Ipopt::Insufficient_Memory: return "insufficient memory";
    case Ipopt::Internal_Error: return "internal error";
  }
  return "unknown Ipopt status " + std::to_string(static_cast<int>(status));
}

/// The NLP: variables x[t n + i] = (x_t)_i (the n x T trajectory, column-major). Evaluations at
/// one x are shared between f, grad f and the Hessian (Ipopt's new_x flag), and between g and
/// its Jacobian. Callbacks never throw: an exception becomes `false` and its message is kept.
class ChainNlp final : public Ipopt::TNLP {
 public:
  ChainNlp(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& initial, Formulation formulation,
           HessianMode hessian, int threads)
      : problem_(problem), evaluation_(problem, threads), hard_(formulation == Formulation::Hard), exact_hessian_(hessian == HessianMode::Exact || hessian == HessianMode::Convexified),
        convexify_(hessian == HessianMode::Convexified), n_(problem.stateDimension()),
        nq_(problem.stateDimension() - problem.carriedDimension()), T_(problem.steps()), initial_(initial), states_(initial), solution_(initial), block_(n_, n_) {}

  const Eigen::MatrixXd& solution() const { return solution_; }
  /// The feasible point (constraints within kFeasibilityTolerance) of lowest J among those at
  /// which Ipopt evaluated both; empty if none.
  const Eigen::MatrixXd& bestFeasible() const { return best_feasible_; }
  double bestFeasibleObjective() const { return best_objective_; }
  const std::string& callbackError() const { return callback_error_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = n_ * T_;
    m = hard_ ? evaluation_.constraintCount() : 0;
    nnz_jac_g = m * n_;  // each constraint depends on its own state block only
    // H_{t+1,t} = -W_t A_t: the carried rows of A_t are the identity's (problem.carriedDimension()).
    nnz_h_lag = T_ * n_ * (n_ + 1) / 2 + (T_ - 1) * (nq_ * n_ + (n_ - nq_));
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    return guarded([&] {
      // Soft: the problem's domain; hard: its bounds within the domain.
      Eigen::Map<Eigen::MatrixXd> lower(x_l, n_, T_), upper(x_u, n_, T_);
      Eigen::VectorXd bound_lower(n_), bound_upper(n_);
      for (int t = 0; t < T_; ++t) {
        problem_.stateDomain(t, lower.col(t), upper.col(t));
        if (!hard_) continue;
        problem_.stateBounds(t, bound_lower, bound_upper);
        lower.col(t) = lower.col(t).cwiseMax(bound_lower);
        upper.col(t) = upper.col(t).cwiseMin(bound_upper);
      }
      lower = lower.cwiseMax(-kNoBound);
      upper = upper.cwiseMin(kNoBound);
      for (int t = 0; t < T_; ++t)
        for (int i = 0; i < n_; ++i)
          if (!(lower(i, t) <= upper(i, t)))
            throw InputError("state bounds: lower " + std::to_string(lower(i, t)) + " > upper " + std::to_string(upper(i, t)) +
                             " for x_" + std::to_string(t) + "[" + std::to_string(i) + "]");
      std::fill(g_l, g_l + m, 0.0);  // c_t(x_t) >= 0
      std::fill(g_u, g_u + m, kNoBound);
    });
  }

  bool get_starting_point(Index, bool init_x, Number* x, bool init_z, Number*, Number*, Index, bool init_lambda,
                          Number*) override {
    if (init_z || init_lambda) return false;  // only x is provided (warm_start_init_point is off)
    if (init_x) Eigen::Map<Eigen::MatrixXd>(x, n_, T_) = initial_;
    return true;
  }

  bool eval_f(Index, const Number* x, bool new_x, Number& obj_value) override {
    return guarded([&] {
      ensureValues(x, new_x);
      obj_value = evaluation_.objective();
    });
  }

  bool eval_grad_f(Index, const Number* x, bool new_x, Number* grad_f) override {
    return guarded([&] {
      ensureDerivatives(x, new_x);
      evaluation_.gradient(Eigen::Map<Eigen::MatrixXd>(grad_f, n_, T_));
    });
  }

  bool eval_g(Index, const Number* x, bool new_x, Index m, Number* g) override {
    return guarded([&] {
      if (m == 0) return;
      ensureConstraints(x, new_x);
      Eigen::Map<Eigen::VectorXd>(g, m) = evaluation_.constraints();
    });
  }

  bool eval_jac_g(Index, const Number* x, bool new_x, Index m, Index, Index* iRow, Index* jCol, Number* values) override {
    return guarded([&] {
      if (m == 0) return;  // the soft form
      if (!values) {  // structure: the dense block of c_t over x_t, row by row
        Index k = 0;
        for (int t = 0; t < T_; ++t)
          for (int row = evaluation_.constraintOffset(t); row < evaluation_.constraintOffset(t + 1); ++row)
            for (int j = 0; j < n_; ++j, ++k) iRow[k] = row, jCol[k] = t * n_ + j;
        return;
      }
      ensureConstraints(x, new_x);
      Index k = 0;
      for (int t = 0; t < T_; ++t) {
        const Eigen::MatrixXd& jacobian = evaluation_.constraintJacobian(t);
        for (Eigen::Index row = 0; row < jacobian.rows(); ++row)
          for (int j = 0; j < n_; ++j) values[k++] = jacobian(row, j);
      }
    });
  }

  /// obj_factor times the Gauss-Newton Hessian, lower triangle: per t the diagonal block's lower
  /// triangle, then the block H_{t+1,t} (its carried rows only on the diagonal: the sparsity of the
  /// problem's structure). The constraints' curvature is left out.
  bool eval_h(Index, const Number* x, bool new_x, Number obj_factor, Index, const Number*, bool, Index, Index* iRow,
              Index* jCol, Number* values) override {
    return guarded([&] {
      Index k = 0;
      if (!values) {
        for (int t = 0; t < T_; ++t) {
          for (int j = 0; j < n_; ++j)
            for (int i = j; i < n_; ++i, ++k) iRow[k] = t * n_ + i, jCol[k] = t * n_ + j;
          if (t + 1 < T_)
            for (int j = 0; j < n_; ++j)
              for (int i = 0; i < n_; ++i)
                if (i < nq_ || i == j) iRow[k] = (t + 1) * n_ + i, jCol[k] = t * n_ + j, ++k;
        }
        return;
      }
      ensureDerivatives(x, new_x);
      if (exact_hessian_ && !curvature_current_) evaluation_.evaluateCurvature(states_, convexify_), curvature_current_ = true;
      for (int t = 0; t < T_; ++t) {
        evaluation_.hessianDiagonalBlock(t, block_);
        for (int j = 0; j < n_; ++j)
          for (int i = j; i < n_; ++i) values[k++] = obj_factor * block_(i, j);
        if (t + 1 == T_) continue;
        evaluation_.hessianSubdiagonalBlock(t, block_);
        for (int j = 0; j < n_; ++j)
          for (int i = 0; i < n_; ++i)
            if (i < nq_ || i == j) values[k++] = obj_factor * block_(i, j);
      }
    });
  }

  void finalize_solution(Ipopt::SolverReturn, Index, const Number* x, const Number*, const Number*, Index, const Number*,
                         const Number*, Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    if (x) solution_ = Eigen::Map<const Eigen::MatrixXd>(x, n_, T_);
  }

 private:
  template <class Body>
  bool guarded(Body&& body) {
    try {
      body();
      return true;
    } catch (const std::exception& error) {
      callback_error_ = error.what();
    } catch (...) {
      callback_error_ = "unknown exception";
    }
    return false;
  }

  void takeX(const Number* x, bool new_x) {
    if (!new_x) return;
    states_ = Eigen::Map<const Eigen::MatrixXd>(x, n_, T_);
    objective_current_ = derivatives_current_ = constraints_current_ = curvature_current_ = false;
  }
  /// Values only (eval_f, the line search's trial points).
  void ensureValues(const Number* x, bool new_x) {
    takeX(x, new_x);
    if (objective_current_) return;
    evaluation_.evaluateValues(states_);
    objective_current_ = true;
    recordIfBest();
  }
  void ensureDerivatives(const Number* x, bool new_x) {
    takeX(x, new_x);
    if (derivatives_current_) return;
    evaluation_.evaluate(states_);
    objective_current_ = derivatives_current_ = true;
    recordIfBest();
  }
  void ensureConstraints(const Number* x, bool new_x) {
    takeX(x, new_x);
    if (constraints_current_) return;
    evaluation_.evaluateConstraints(states_);
    constraints_current_ = true;
    recordIfBest();
  }
  /// Ipopt's iterates stay within the bounds; the inequalities are checked here.
  void recordIfBest() {
    if (!objective_current_ || (hard_ && !constraints_current_)) return;
    if (hard_ && evaluation_.constraintCount() > 0 && evaluation_.constraints().minCoeff() < -kFeasibilityTolerance) return;
    const double objective = evaluation_.objective();
    if (!(objective < best_objective_)) return;
    best_objective_ = objective;
    best_feasible_ = states_;
  }

  const problem::ChainProblem& problem_;
  ChainEvaluation evaluation_;
  bool hard_, exact_hessian_, convexify_;
  int n_, nq_, T_;  ///< nq_: the states that are not carried
  Eigen::MatrixXd initial_, states_, solution_, block_;
  bool objective_current_ = false, derivatives_current_ = false, constraints_current_ = false, curvature_current_ = false;
  Eigen::MatrixXd best_feasible_;
  double best_objective_ = std::numeric_limits<double>::infinity();
  std::string callback_error_;
};

}  // namespace

void IpoptSettings::validate() const {
  if (!(tolerance > 0.0) || !(acceptable_tolerance > 0.0) || !(max_cpu_seconds > 0.0))
    throw InputError("ipopt settings: tolerance, acceptable_tolerance and max_cpu_seconds must be positive (got " +
                     std::to_string(tolerance) + ", " + std::to_string(acceptable_tolerance) + ", " +
                     std::to_string(max_cpu_seconds) + ")");
  if (threads < 0) throw InputError("ipopt settings: threads must not be negative (got " + std::to_string(threads) + ")");
  if (max_iterations < 0) throw InputError("ipopt settings: max_iterations must not be negative (got " + std::to_string(max_iterations) + ")");
  if (print_level < 0 || print_level > 12)
    throw InputError("ipopt settings: print_level must be in 0 .. 12 (got " + std::to_string(print_level) + ")");
}

IpoptSolver::IpoptSolver(const IpoptSettings& settings) : settings_(settings) { settings_.validate(); }

IpoptResult IpoptSolver::solve(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& initial) const {
  const int n = problem.stateDimension(), T = problem.steps();
  if (initial.rows() != n || initial.cols() != T)
    throw InputError("ipopt: the initial trajectory is " + std::to_string(initial.rows()) + " x " + std::to_string(initial.cols()) +
                     ", the problem needs " + std::to_string(n) + " x " + std::to_string(T));
  if (!initial.allFinite()) throw InputError("ipopt: the initial trajectory has NaN or Inf entries");

  IpoptResult result;
  const std::unique_ptr<problem::ChainData> data = problem.createData();
  result.initial_objective = problem.calcObjective(*data, initial);
  Ipopt::SmartPtr<ChainNlp> nlp = new ChainNlp(problem, initial, settings_.formulation, settings_.hessian, settings_.threads);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::OptionsList& options = *app->Options();
  const bool options_ok = options.SetStringValue("sb", "yes") && options.SetIntegerValue("print_level", settings_.print_level) &&
                          options.SetNumericValue("tol", settings_.tolerance) &&
                          options.SetNumericValue("acceptable_tol", settings_.acceptable_tolerance) &&
                          options.SetIntegerValue("max_iter", settings_.max_iterations) &&
                          options.SetNumericValue("max_cpu_time", settings_.max_cpu_seconds) &&
                          options.SetStringValue("hessian_approximation",
                                                 settings_.hessian == HessianMode::LimitedMemory ? "limited-memory" : "exact") &&
                          options.SetStringValue("fixed_variable_treatment", "make_parameter") &&  // x_0 = prior is a fixed block
                          // No relaxed bounds: the domain's faces are kinks of J (clipped
                          // activations), iterates must not cross them.
                          options.SetNumericValue("bound_relax_factor", 0.0) && options.SetStringValue("mu_strategy", "adaptive");
  Ipopt::ApplicationReturnStatus status = options_ok ? app->Initialize() : Ipopt::Invalid_Option;
  const auto started = std::chrono::steady_clock::now();
  if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(Ipopt::GetRawPtr(nlp));
  result.solve_seconds = secondsSince(started);

  result.success = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  result.status = statusText(status);
  if (!result.success && !nlp->callbackError().empty()) result.status += " (an evaluation failed: " + nlp->callbackError() + ")";
  result.kkt_error = std::numeric_limits<double>::quiet_NaN();
  if (Ipopt::IsValid(app->Statistics())) {
    result.iterations = app->Statistics()->IterationCount();
    Number dual, constraint, complementarity, kkt;
    app->Statistics()->ScaledInfeasibilities(dual, constraint, complementarity, kkt);
    result.kkt_error = kkt;
  }
  result.states = nlp->solution();
  result.objective = problem.calcObjective(*data, result.states);
  // A failed solve (nonsmooth J or c, e.g. nearest features switching) returns the best
  // feasible point it evaluated, if that is better than where it stopped.
  if (!result.success && nlp->bestFeasible().size() > 0 && nlp->bestFeasibleObjective() < result.objective) {
    result.states = nlp->bestFeasible();
    result.objective = problem.calcObjective(*data, result.states);
    result.returned_best_feasible = true;
    result.status += "; returned the best feasible iterate";
  }
  if (settings_.formulation == Formulation::Hard) result.max_constraint_violation = ChainEvaluation(problem, settings_.threads).maxViolation(result.states);
  return result;
}

std::string toString(Formulation formulation) { return formulation == Formulation::Soft ? "soft" : "hard"; }
std::string toString(HessianMode mode) {
  switch (mode) {
    case HessianMode::GaussNewton: return "gauss-newton";
    case HessianMode::Exact: return "exact";
    case HessianMode::Convexified: return "convexified";
    case HessianMode::LimitedMemory: return "limited-memory";
  }
  return "unknown";
}

}  // namespace rhomp::ipopt
