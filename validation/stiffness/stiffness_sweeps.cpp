#include "stiffness/stiffness_sweeps.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "common/percentile.hpp"
#include "motion/neuron_stability.hpp"
#include "stiffness/stiffness_report.hpp"

namespace rhomp::validation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kReferenceRelative = 1e-10, kReferenceAbsolute = 1e-12;
constexpr double kNeuronPhase = 5.0;      ///< [s] each stimulus phase of the neuron
constexpr double kSettledReference = 1e-6, kStillMoving = 1e-3;  ///< relative to 1 + |y_ref|
constexpr double kBoundFactor = 10.0;     ///< B = 10 (1 + max |y_ref|)

ode::IntegratorSettings referenceSettings(ode::Method method = ode::Method::CvodeBdf) {
  ode::IntegratorSettings settings;
  settings.method = method;
  settings.relative_tolerance = kReferenceRelative;
  settings.absolute_tolerance = kReferenceAbsolute;
  settings.max_steps = 1000000;
  return settings;
}

// ---- the single neuron ----------------------------------------------------------------------------

/// Eq. 4 for one neuron with a stimulus set per phase; analytic Jacobian.
class NeuronSystem final : public ode::OdeSystem {
 public:
  explicit NeuronSystem(const motion::NeuronParams& params) : p_(params) {}
  void setStimulus(double s) { s_ = s; }
  int dimension() const override { return 1; }
  void calcRhs(double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> ydot) override {
    ydot[0] = motion::neuronDrive(p_, y[0], s_) / p_.tau;
  }
  bool providesJacobian() const override { return true; }
  void calcJacobian(double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::MatrixXd> jacobian) override {
    jacobian(0, 0) = motion::neuronDriveDerivative(p_, y[0]) / p_.tau;
  }

 private:
  motion::NeuronParams p_;
  double s_ = 0.0;
};

/// From rest: +S for `phase` steps, then -S for `phase` steps.
Replay integrateNeuron(const motion::NeuronParams& params, double stimulus, int phase, double dt, const ode::IntegratorSettings& settings,
                       double bound) {
  const int steps = 2 * phase;
  Replay result;
  result.state = Eigen::MatrixXd::Constant(1, steps + 1, kNaN);
  result.activation = Eigen::MatrixXd::Constant(1, steps + 1, kNaN);
  NeuronSystem system(params);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(1, motion::neuronRestState(params));
  result.state(0, 0) = u[0];
  result.activation(0, 0) = motion::sigmoid(u[0], params.slope);
  const std::unique_ptr<ode::Integrator> integrator = ode::makeIntegrator(settings, 1);
  for (int k = 0; k < steps; ++k) {
    system.setStimulus(k < phase ? stimulus : -stimulus);
    if (!result.advance(*integrator, system, k * dt, dt, u)) return result;
    result.state(0, k + 1) = u[0];
    result.activation(0, k + 1) = motion::sigmoid(u[0], params.slope);
    result.completed = k + 1;
    if (!(std::abs(u[0]) <= bound)) return result;
  }
  return result;
}

// ---- metrics and classification -------------------------------------------------------------

double divergenceBound(const Replay& reference) {
  return kBoundFactor * (1.0 + reference.state.leftCols(reference.completed + 1).cwiseAbs().maxCoeff());
}

/// Errors over the completed steps, status and reason (see the header).
void measure(StiffnessCell& cell, const Replay& run, const Replay& reference, const std::vector<int>& hold_ends, double bound,
             double activation_tolerance) {
  cell.completed_steps = run.completed;
  cell.control_steps = static_cast<int>(reference.state.cols()) - 1;
  cell.steps = run.stats.steps;
  cell.rhs_evaluations = run.stats.rhs_evaluations;
  cell.jacobian_evaluations = run.stats.jacobian_evaluations;
  cell.time_ms = run.time_ms;
  cell.error_max = cell.activation_error_max = cell.final_error = 0.0;
  for (int j = 0; j <= run.completed; ++j) {
    const double error = (run.state.col(j) - reference.state.col(j)).cwiseAbs().maxCoeff();
    const double activation = (run.activation.col(j) - reference.activation.col(j)).cwiseAbs().maxCoeff();
    cell.error_max = std::isfinite(error) ? std::max(cell.error_max, error) : kInf;
    cell.activation_error_max = std::isfinite(activation) ? std::max(cell.activation_error_max, activation) : kInf;
    cell.final_error = std::isfinite(error) ? error : kInf;
  }
  cell.status = "bounded";
  cell.reason.clear();
  if (run.failed && !run.non_finite) {
    cell.status = "failed";
    cell.reason = run.message;
  } else if (run.failed) {
    cell.status = "diverged";
    cell.reason = "non-finite state after " + std::to_string(run.completed) + " steps";
  } else if (run.completed < cell.control_steps) {
    cell.status = "diverged";
    cell.reason = "|y| beyond " + shortNumber(bound) + " after " + std::to_string(run.completed) + " steps";
  } else {
    for (const int j : hold_ends) {
      const double scale = 1.0 + reference.state.col(j).cwiseAbs().maxCoeff();
      const double settled = (reference.state.col(j) - reference.state.col(j - 1)).cwiseAbs().maxCoeff();
      const double moving = (run.state.col(j) - run.state.col(j - 1)).cwiseAbs().maxCoeff();
      if (settled <= kSettledReference * scale && moving > kStillMoving * scale) {
        cell.status = "diverged";
        cell.reason = "still moving by " + shortNumber(moving) + " per step at step " + std::to_string(j) + " where the reference has settled";
        break;
      }
    }
  }
  cell.accurate = cell.status == "bounded" && cell.activation_error_max <= activation_tolerance;
}


// ---- eigenvalues along a run -------------------------------------------------------------

/// The largest h with h lambda inside the method's region for all h' in (0, h] (first exit along the ray).
double rayLimit(ode::Method method, std::complex<double> lambda) {
  if (method == ode::Method::ExplicitEuler) return -2.0 * lambda.real() / std::norm(lambda);
  const double magnitude = std::abs(lambda);
  constexpr int kScan = 400;
  const double reach = 3.0 / magnitude;  // RK4's region lies within |z| < 3
  double previous = 0.0;
  for (int i = 1; i <= kScan; ++i) {
    const double h = reach * i / kScan;
    if (!motion::insideStabilityRegion(method, h * lambda)) {
      double lo = previous, hi = h;
      for (int k = 0; k < 50; ++k) {
        const double mid = 0.5 * (lo + hi);
        (motion::insideStabilityRegion(method, mid * lambda) ? lo : hi) = mid;
      }
      return lo;
    }
    previous = h;
  }
  return reach;
}

struct SpectrumSample {
  double max_abs_real = 0, min_abs_real = kInf, max_abs = 0, max_positive_real = 0;
  double euler_limit = kInf, rk4_limit = kInf;
  double ratio() const { return min_abs_real > 0 && std::isfinite(min_abs_real) ? max_abs_real / min_abs_real : kNaN; }
};

SpectrumSample analyse(const Eigen::MatrixXd& jacobian) {
  Eigen::EigenSolver<Eigen::MatrixXd> solver(jacobian, /*computeEigenvectors=*/false);
  SpectrumSample sample;
  for (Eigen::Index i = 0; i < solver.eigenvalues().size(); ++i) {
    const std::complex<double> lambda = solver.eigenvalues()[i];
    sample.max_abs = std::max(sample.max_abs, std::abs(lambda));
    if (lambda.real() >= 0.0) {  // growth (a neuron between its fixed points): no explicit limit
      sample.max_positive_real = std::max(sample.max_positive_real, lambda.real());
      continue;
    }
    sample.max_abs_real = std::max(sample.max_abs_real, -lambda.real());
    sample.min_abs_real = std::min(sample.min_abs_real, -lambda.real());
    sample.euler_limit = std::min(sample.euler_limit, rayLimit(ode::Method::ExplicitEuler, lambda));
    sample.rk4_limit = std::min(sample.rk4_limit, rayLimit(ode::Method::Rk4, lambda));
  }
  return sample;
}


double largestDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

}  // namespace

int firstOfTail(const std::vector<bool>& flags) {
  int j = static_cast<int>(flags.size());
  while (j > 0 && flags[j - 1]) --j;
  return j;
}

std::vector<IntegratorSpec> integratorsOf(const StiffnessOptions& options) {
  std::vector<IntegratorSpec> list;
  for (const std::string& name : options.methods) {
    const ode::Method method = ode::parseMethod(name);
    if (method == ode::Method::ExplicitEuler || method == ode::Method::Rk4) {
      IntegratorSpec spec{ode::toString(method), {}};
      spec.settings.method = method;
      spec.settings.fixed_step = 0.0;  // one step per control step
      list.push_back(spec);
      continue;
    }
    for (const double tolerance : options.tolerances) {
      char label[64];
      std::snprintf(label, sizeof label, "%s@%.0e", ode::toString(method), tolerance);
      IntegratorSpec spec{label, {}};
      spec.settings.method = method;
      spec.settings.relative_tolerance = tolerance;
      spec.settings.absolute_tolerance = tolerance * 1e-2;
      list.push_back(spec);
    }
  }
  return list;
}

ReplayOutcome runReplayJob(const ReplayJob& job, const KinematicRecord& record, const robot::RobotModel& robot,
                           const motion::NeuronParams& base, const std::vector<IntegratorSpec>& integrators, double activation_tolerance) {
  ReplayOutcome outcome;
  motion::NeuronParams params = base;
  params.tau = job.tau;
  params.kappa = job.kappa;
  const std::unique_ptr<motion::MotionModel> variant = withNeuronParams(*job.model, params);
  const int steps = record.steps();
  const double dt = record.dt;

  // Eigenvalues of the Jacobian along the reference: every step at the scenario's cell, 50 samples elsewhere.
  const int stride = job.own ? 1 : std::max(1, steps / 50);
  SpectrumStats& stats = outcome.spectrum;
  stats.system = job.system;
  stats.tau = job.tau, stats.kappa = job.kappa;
  stats.dimension = variant->stateDimension();
  stats.slowest_rate = stats.euler_step_limit = stats.rk4_step_limit = kInf;
  std::vector<double> ratios;
  std::ostringstream rows;
  rows << std::setprecision(8);
  auto observe = [&](int k, const Eigen::MatrixXd& jacobian) {
    const SpectrumSample sample = analyse(jacobian);
    stats.euler_step_limit = std::min(stats.euler_step_limit, sample.euler_limit);
    stats.rk4_step_limit = std::min(stats.rk4_step_limit, sample.rk4_limit);
    stats.rate_max = std::max(stats.rate_max, sample.max_abs);
    stats.slowest_rate = std::min(stats.slowest_rate, sample.min_abs_real);
    stats.max_positive_real = std::max(stats.max_positive_real, sample.max_positive_real);
    ++stats.samples;
    if (std::isfinite(sample.ratio())) ratios.push_back(sample.ratio());
    if (job.own)
      rows << job.system << ',' << k * dt << ',' << sample.max_abs_real << ',' << sample.min_abs_real << ',' << sample.ratio() << ','
           << sample.max_abs << ',' << sample.max_positive_real << ',' << sample.euler_limit << ',' << sample.rk4_limit << '\n';
  };
  Replay reference = replay(record, robot, *variant, referenceSettings(ode::Method::CvodeAdams), kInf, observe, stride);
  if (reference.failed) {  // Adams' fixed-point iteration gave up: BDF
    outcome.reference_fallback = true;
    stats = SpectrumStats{job.system, job.tau, job.kappa, variant->stateDimension()};
    stats.slowest_rate = stats.euler_step_limit = stats.rk4_step_limit = kInf;
    ratios.clear();
    rows.str("");
    reference = replay(record, robot, *variant, referenceSettings(ode::Method::CvodeBdf), kInf, observe, stride);
    if (reference.failed)
      throw ode::IntegrationError("stiffness: the reference failed for the " + job.system + " at tau " + shortNumber(job.tau) + ", kappa " +
                                  shortNumber(job.kappa) + ": " + reference.message);
  }
  stats.ratio_min = ratios.empty() ? kNaN : *std::min_element(ratios.begin(), ratios.end());
  stats.ratio_median = percentile(ratios, 0.5);
  stats.ratio_p90 = percentile(ratios, 0.9);
  stats.ratio_max = ratios.empty() ? kNaN : *std::max_element(ratios.begin(), ratios.end());
  outcome.spectrum_rows = rows.str();
  if (job.own) {  // the reference against the other tight one
    const Replay other = replay(record, robot, *variant, referenceSettings(outcome.reference_fallback ? ode::Method::CvodeAdams : ode::Method::CvodeBdf));
    ReferenceCheck check{job.system, kInf, kInf};
    if (!other.failed) {
      check.state_difference = largestDifference(reference.state, other.state);
      check.activation_difference = largestDifference(reference.activation, other.activation);
    }
    outcome.check = check;
  }

  const double bound = divergenceBound(reference);
  std::ostringstream line;
  for (const IntegratorSpec& spec : integrators) {
    const Replay run = replay(record, robot, *variant, spec.settings, bound);
    StiffnessCell cell;
    cell.system = job.system;
    cell.tau = job.tau, cell.kappa = job.kappa, cell.stimulus = 0.0;
    cell.integrator = spec.label;
    measure(cell, run, reference, {steps}, bound, activation_tolerance);
    cell.step_limit = spec.isFixedStep() ? motion::hierarchyStepLimit(*variant, spec.settings.method).step : kInf;
    cell.eigen_step_limit = !spec.isFixedStep() ? kInf
                            : spec.settings.method == ode::Method::ExplicitEuler ? stats.euler_step_limit
                                                                                  : stats.rk4_step_limit;
    line << " " << spec.label << " " << (cell.status == "bounded" ? shortNumber(cell.activation_error_max, 2) : cell.status);
    outcome.cells.push_back(cell);
  }
  outcome.line = line.str();
  return outcome;
}

/// The neuron of eq. 4 alone over tau x stimulus at one kappa (the grids of `grids`).
NeuronOutcome sweepNeuron(const motion::NeuronParams& base, double dt, const std::vector<IntegratorSpec>& integrators,
                          const StiffnessOptions& options, const StiffnessSummary& grids, double kappa) {
  NeuronOutcome outcome;
  const int phase = static_cast<int>(std::lround(kNeuronPhase / dt));
  const std::vector<int> hold_ends{phase, 2 * phase};
  const std::vector<double>& taus = grids.tau_grid_neuron;
  int bounded_explicit = 0, explicit_cells = 0;
  for (const double stimulus : grids.stimulus_grid) {
    // per explicit integrator: measured bounded flags and predicted stable flags over tau
    std::vector<std::vector<bool>> measured(integrators.size()), predicted(integrators.size()), accurate(integrators.size());
    double visited_rate_tau = 0.0;  // max |F'(u*)| over the visited fixed points (tau-free)
    for (const double tau : taus) {
      motion::NeuronParams params = base;
      params.tau = tau;
      params.kappa = kappa;
      const Replay reference = integrateNeuron(params, stimulus, phase, dt, referenceSettings(), kInf);
      if (reference.failed)
        throw ode::IntegrationError("stiffness: the reference failed for the neuron at tau " + shortNumber(tau) + ", kappa " +
                                    shortNumber(kappa) + ": " + reference.message);
      // The fixed points the reference settles at (nearest stable one at the end of each phase).
      double rate = 0.0;
      for (const int j : hold_ends) {
        const double s = j == phase ? stimulus : -stimulus;
        double nearest = kInf;
        double slope = 0.0;
        for (const motion::NeuronFixedPoint& point : motion::neuronFixedPoints(params, s))
          if (point.stable() && std::abs(point.u - reference.state(0, j)) < nearest)
            nearest = std::abs(point.u - reference.state(0, j)), slope = -point.eigenvalue * tau;
        rate = std::max(rate, slope);
      }
      visited_rate_tau = std::max(visited_rate_tau, rate);
      const double bound = divergenceBound(reference);
      for (std::size_t m = 0; m < integrators.size(); ++m) {
        const IntegratorSpec& spec = integrators[m];
        const Replay run = integrateNeuron(params, stimulus, phase, dt, spec.settings, bound);
        StiffnessCell cell;
        cell.system = "neuron";
        cell.tau = tau, cell.kappa = kappa, cell.stimulus = stimulus;
        cell.integrator = spec.label;
        measure(cell, run, reference, hold_ends, bound, options.activation_tolerance);
        cell.step_limit = spec.isFixedStep() && rate > 0 ? motion::realStabilityInterval(spec.settings.method) * tau / rate : kInf;
        cell.eigen_step_limit = kNaN;
        if (spec.isFixedStep()) {
          measured[m].push_back(cell.status == "bounded");
          predicted[m].push_back(cell.step_limit >= dt);
          accurate[m].push_back(cell.accurate);
          ++explicit_cells, bounded_explicit += cell.status == "bounded";
        }
        outcome.cells.push_back(cell);
      }
    }
    for (std::size_t m = 0; m < integrators.size(); ++m) {
      if (!integrators[m].isFixedStep()) continue;
      StabilityBoundary b;
      b.system = "neuron";
      b.integrator = integrators[m].label;
      b.kappa = kappa, b.stimulus = stimulus;
      b.predicted_tau = dt * visited_rate_tau / motion::realStabilityInterval(integrators[m].settings.method);
      b.predicted_cell = firstOfTail(predicted[m]);
      b.measured_cell = firstOfTail(measured[m]);
      b.measured_tau = cellTau(taus, b.measured_cell);
      b.accurate_tau = cellTau(taus, firstOfTail(accurate[m]));
      b.agrees = std::abs(b.predicted_cell - b.measured_cell) <= 1;
      outcome.boundaries.push_back(b);
    }
  }
  outcome.line = "stiffness: neuron kappa " + shortNumber(kappa) + ": " + std::to_string(taus.size() * grids.stimulus_grid.size()) +
                 " cells x " + std::to_string(integrators.size()) + " integrators, explicit bounded in " +
                 std::to_string(bounded_explicit) + "/" + std::to_string(explicit_cells);
  return outcome;
}


}  // namespace rhomp::validation
