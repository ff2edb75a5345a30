#include "stiffness/stiffness.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include <Eigen/Eigenvalues>

#include "common/input_error.hpp"
#include "common/percentile.hpp"
#include "common/progress.hpp"
#include "common/stopwatch.hpp"
#include "distributed/unit_text.hpp"
#include "distributed/work_units.hpp"
#include "motion/neuron_stability.hpp"
#include "scenario/scenario.hpp"
#include "stiffness/replay.hpp"
#include "stiffness/stiffness_report.hpp"

namespace rhomp::validation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kReferenceRelative = 1e-10, kReferenceAbsolute = 1e-12;
constexpr double kNeuronPhase = 5.0;      ///< [s] each stimulus phase of the neuron
constexpr double kSettledReference = 1e-6, kStillMoving = 1e-3;  ///< relative to 1 + |y_ref|
constexpr double kBoundFactor = 10.0;     ///< B = 10 (1 + max |y_ref|)

struct IntegratorSpec {
  std::string label;
  ode::IntegratorSettings settings;
  bool isExplicit() const { return settings.method == ode::Method::ExplicitEuler || settings.method == ode::Method::Rk4; }
};


std::vector<IntegratorSpec> integratorsOf(const StiffnessOptions& options) {
  std::vector<IntegratorSpec> list;
  for (const ode::Method method : {ode::Method::ExplicitEuler, ode::Method::Rk4}) {
    IntegratorSpec spec{ode::toString(method), {}};
    spec.settings.method = method;
    spec.settings.fixed_step = 0.0;  // one step per control step
    list.push_back(spec);
  }
  for (const ode::Method method : {ode::Method::CvodeBdf, ode::Method::CvodeAdams})
    for (const double tolerance : options.tolerances) {
      char label[64];
      std::snprintf(label, sizeof label, "%s@%.0e", ode::toString(method), tolerance);
      IntegratorSpec spec{label, {}};
      spec.settings.method = method;
      spec.settings.relative_tolerance = tolerance;
      spec.settings.absolute_tolerance = tolerance * 1e-2;
      list.push_back(spec);
    }
  return list;
}

ode::IntegratorSettings referenceSettings(ode::Method method = ode::Method::CvodeBdf) {
  ode::IntegratorSettings settings;
  settings.method = method;
  settings.relative_tolerance = kReferenceRelative;
  settings.absolute_tolerance = kReferenceAbsolute;
  settings.max_steps = 1000000;
  return settings;
}

std::vector<double> geometric(double first, double ratio, int count) {
  std::vector<double> values;
  for (int i = 0; i < count; ++i) values.push_back(first * std::pow(ratio, i));
  return values;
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

/// The first index j with flags[j..end) all true; flags.size() if flags.back() is false.
int firstOfTail(const std::vector<bool>& flags) {
  int j = static_cast<int>(flags.size());
  while (j > 0 && flags[j - 1]) --j;
  return j;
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

// ---- one replay cell -------------------------------------------------------------------------

struct ReplayJob {
  std::string system;
  const motion::MotionModel* model = nullptr;
  double tau = 0, kappa = 0;
  bool own = false;  ///< the scenario's tau and kappa
};

struct ReplayOutcome {
  std::vector<StiffnessCell> cells;
  SpectrumStats spectrum;
  std::string spectrum_rows;  ///< spectrum.csv rows (own cell)
  std::optional<ReferenceCheck> check;
  bool reference_fallback = false;
  std::string line;           ///< for the progress line
};

double largestDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

/// The fields of a replay cell's outcome, for UnitTextWriter and UnitTextReader (MPI ranks).
template <class Io>
void transfer(Io& io, ReplayOutcome& o) {
  long cells = static_cast<long>(o.cells.size());
  io(cells);
  o.cells.resize(static_cast<std::size_t>(cells));
  for (StiffnessCell& c : o.cells)
    io(c.system)(c.tau)(c.kappa)(c.stimulus)(c.integrator)(c.status)(c.reason)(c.accurate)(c.error_max)(c.activation_error_max)(
        c.final_error)(c.completed_steps)(c.control_steps)(c.steps)(c.rhs_evaluations)(c.jacobian_evaluations)(c.time_ms)(
        c.step_limit)(c.eigen_step_limit)(c.rank);
  SpectrumStats& x = o.spectrum;
  io(x.system)(x.tau)(x.kappa)(x.dimension)(x.samples)(x.ratio_min)(x.ratio_median)(x.ratio_p90)(x.ratio_max)(x.rate_max)(
      x.slowest_rate)(x.max_positive_real)(x.euler_step_limit)(x.rk4_step_limit);
  bool checked = o.check.has_value();
  io(o.spectrum_rows)(checked);
  if (checked) {
    if (!o.check) o.check.emplace();
    io(o.check->system)(o.check->state_difference)(o.check->activation_difference);
  }
  io(o.reference_fallback)(o.line);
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
    cell.step_limit = spec.isExplicit() ? motion::hierarchyStepLimit(*variant, spec.settings.method).step : kInf;
    cell.eigen_step_limit = !spec.isExplicit() ? kInf
                            : spec.settings.method == ode::Method::ExplicitEuler ? stats.euler_step_limit
                                                                                  : stats.rk4_step_limit;
    line << " " << spec.label << " " << (cell.status == "bounded" ? shortNumber(cell.activation_error_max, 2) : cell.status);
    outcome.cells.push_back(cell);
  }
  outcome.line = line.str();
  return outcome;
}

/// Runs job(i) for i < count on `threads` threads; job returns its progress line. The first
/// exception stops the others and is rethrown.
void runJobs(std::size_t count, int threads, const std::function<std::string(std::size_t)>& job, std::ostream& progress) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  const Progress pace(progress, "stiffness", static_cast<double>(count));  // the ETA of each job's line
  std::size_t done = 0;
  std::mutex mutex;
  std::exception_ptr error;
  auto work = [&] {
    for (std::size_t i = next++; i < count && !stop; i = next++) {
      const auto started = std::chrono::steady_clock::now();
      try {
        const std::string line = job(i);
        const std::lock_guard<std::mutex> lock(mutex);
        progress << line << " (" << shortNumber(secondsSince(started), 2)
                 << " s" << pace.eta(static_cast<double>(++done)) << ")\n";
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        stop = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min<int>(threads, static_cast<int>(count)); ++t) pool.emplace_back(work);
  work();
  for (std::thread& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
}


bool wants(const StiffnessOptions& options, const char* system) {
  return std::find(options.systems.begin(), options.systems.end(), system) != options.systems.end();
}

/// The neuron of eq. 4 alone over tau x kappa x stimulus: its cells and stability boundaries.
void sweepNeuron(const scenario::Scenario& sc, const std::vector<IntegratorSpec>& integrators, const StiffnessOptions& options,
                 StiffnessSummary& summary, std::ostream& progress) {
  const motion::NeuronParams base = sc.motion->params();
  const int phase = static_cast<int>(std::lround(kNeuronPhase / sc.dt));
  const std::vector<int> hold_ends{phase, 2 * phase};
  const std::vector<double>& taus = summary.tau_grid_neuron;
  for (const double kappa : summary.kappa_grid) {
    const auto started = std::chrono::steady_clock::now();
    int bounded_explicit = 0, explicit_cells = 0;
    for (const double stimulus : summary.stimulus_grid) {
      // per explicit integrator: measured bounded flags and predicted stable flags over tau
      std::vector<std::vector<bool>> measured(integrators.size()), predicted(integrators.size()), accurate(integrators.size());
      double visited_rate_tau = 0.0;  // max |F'(u*)| over the visited fixed points (tau-free)
      for (const double tau : taus) {
        motion::NeuronParams params = base;
        params.tau = tau;
        params.kappa = kappa;
        const Replay reference = integrateNeuron(params, stimulus, phase, sc.dt, referenceSettings(), kInf);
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
          const Replay run = integrateNeuron(params, stimulus, phase, sc.dt, spec.settings, bound);
          StiffnessCell cell;
          cell.system = "neuron";
          cell.tau = tau, cell.kappa = kappa, cell.stimulus = stimulus;
          cell.integrator = spec.label;
          measure(cell, run, reference, hold_ends, bound, options.activation_tolerance);
          cell.step_limit = spec.isExplicit() && rate > 0 ? motion::realStabilityInterval(spec.settings.method) * tau / rate : kInf;
          cell.eigen_step_limit = kNaN;
          if (spec.isExplicit()) {
            measured[m].push_back(cell.status == "bounded");
            predicted[m].push_back(cell.step_limit >= sc.dt);
            accurate[m].push_back(cell.accurate);
            ++explicit_cells, bounded_explicit += cell.status == "bounded";
          }
          summary.cells.push_back(cell);
        }
      }
      for (std::size_t m = 0; m < integrators.size(); ++m) {
        if (!integrators[m].isExplicit()) continue;
        StabilityBoundary b;
        b.system = "neuron";
        b.integrator = integrators[m].label;
        b.kappa = kappa, b.stimulus = stimulus;
        b.predicted_tau = sc.dt * visited_rate_tau / motion::realStabilityInterval(integrators[m].settings.method);
        b.predicted_cell = firstOfTail(predicted[m]);
        b.measured_cell = firstOfTail(measured[m]);
        b.measured_tau = cellTau(taus, b.measured_cell);
        b.accurate_tau = cellTau(taus, firstOfTail(accurate[m]));
        b.agrees = std::abs(b.predicted_cell - b.measured_cell) <= 1;
        summary.boundaries.push_back(b);
      }
    }
    progress << "stiffness: neuron kappa " << shortNumber(kappa) << ": " << taus.size() * summary.stimulus_grid.size() << " cells x "
             << integrators.size() << " integrators, explicit bounded in " << bounded_explicit << "/" << explicit_cells << " ("
             << shortNumber(secondsSince(started), 2) << " s)\n";
  }
}

/// The network and hierarchy replays of the recorded run over tau x kappa: their cells, the
/// spectra (spectrum.csv, spectrum_grid.csv in `out`) and the stability boundaries. Under MPI
/// the cells are dealt to the ranks; those > 0 return after their last.
void sweepReplays(const scenario::Scenario& sc, const std::vector<IntegratorSpec>& integrators, const StiffnessOptions& options,
                  const std::vector<double>& replay_kappas, const std::string& out, const StudyWorld& world, StiffnessSummary& summary,
                  std::ostream& progress) {
  const motion::MotionModel& model = *sc.motion;
  const motion::NeuronParams base = model.params();
  const double duration = options.duration > 0.0 ? options.duration : sc.duration;
  const int steps = std::max(1, static_cast<int>(std::lround(duration / sc.dt)));
  const auto started = std::chrono::steady_clock::now();
  const KinematicRecord record = recordKinematicRun(sc, steps);
  summary.replay_steps = steps;
  progress << "stiffness: recorded " << steps << " control steps of the reactive kinematic run ("
           << shortNumber(secondsSince(started), 2) << " s)\n";
  std::vector<std::pair<std::string, std::unique_ptr<motion::MotionModel>>> systems;
  if (wants(options, "network")) {
    summary.network_skill = options.network_skill.empty() ? defaultNetworkSkill(model) : options.network_skill;
    if (summary.network_skill.empty()) throw InputError(sc.file + ": no skill drives only MPs; name one with --network-skill");
    systems.emplace_back("network", subNetwork(model, summary.network_skill));
  }
  if (wants(options, "hierarchy")) systems.emplace_back("hierarchy", withNeuronParams(model, base));
  const std::vector<double>& taus = summary.tau_grid_replay;
  std::vector<ReplayJob> jobs;
  for (const auto& [system, system_model] : systems)
    for (const double kappa : replay_kappas)
      for (const double tau : taus) {
        ReplayJob job{system, system_model.get(), tau, kappa};
        job.own = std::abs(tau - base.tau) < 1e-12 * base.tau && kappa == base.kappa;
        jobs.push_back(job);
      }
  std::vector<ReplayOutcome> outcomes(jobs.size());
  auto line = [&](std::size_t i) {
    return "stiffness: " + jobs[i].system + " tau " + shortNumber(jobs[i].tau) + " kappa " + shortNumber(jobs[i].kappa) + ":" + outcomes[i].line;
  };
  if (world.ranks == 1) {
    runJobs(jobs.size(), options.threads, [&](std::size_t i) {
      outcomes[i] = runReplayJob(jobs[i], record, *sc.robot, base, integrators, options.activation_tolerance);
      return line(i);
    }, progress);
  } else {  // a cell per request to whichever rank asks (one at a time each: the ranks are the threads)
    std::vector<int> units(jobs.size());
    for (std::size_t i = 0; i < jobs.size(); ++i) units[i] = static_cast<int>(i);
    const Progress pace(progress, "stiffness", static_cast<double>(jobs.size()));
    int done = 0;
    runWorkUnits(world, units, [&](int i) {
      ReplayOutcome outcome = runReplayJob(jobs[i], record, *sc.robot, base, integrators, options.activation_tolerance);
      for (StiffnessCell& cell : outcome.cells) cell.rank = world.rank;
      UnitTextWriter text;
      transfer(text, outcome);
      return text.text();
    }, [&](int i, int rank, const std::string& text) {
      UnitTextReader reader(text);
      transfer(reader, outcomes[static_cast<std::size_t>(i)]);
      progress << line(static_cast<std::size_t>(i)) << " (rank " << rank << pace.eta(++done) << ")\n";
    });
    if (!world.root()) return;
  }

  std::ofstream spectrum(out + "/spectrum.csv");
  if (!spectrum) throw InputError("cannot write '" + out + "/spectrum.csv'");
  spectrum << "system,t_s,max_abs_real,min_abs_real,stiffness_ratio,max_abs,max_positive_real,euler_step_limit_s,rk4_step_limit_s\n";
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    ReplayOutcome& outcome = outcomes[i];
    summary.cells.insert(summary.cells.end(), outcome.cells.begin(), outcome.cells.end());
    summary.reference_fallbacks += outcome.reference_fallback;
    if (outcome.check) summary.reference_checks.push_back(*outcome.check);
    summary.spectrum_grid.push_back(outcome.spectrum);
    if (jobs[i].own) {
      summary.spectra.push_back(outcome.spectrum);
      spectrum << outcome.spectrum_rows;
    }
  }
  // Boundaries over tau per system, kappa and explicit integrator.
  for (const auto& [system, system_model] : systems)
    for (const double kappa : replay_kappas)
      for (std::size_t m = 0; m < integrators.size(); ++m) {
        if (!integrators[m].isExplicit()) continue;
        std::vector<bool> measured, predicted, eigen, accurate;
        for (const StiffnessCell& c : summary.cells)
          if (c.system == system && c.kappa == kappa && c.integrator == integrators[m].label) {
            measured.push_back(c.status == "bounded");
            predicted.push_back(c.step_limit >= sc.dt);
            eigen.push_back(c.eigen_step_limit >= sc.dt);
            accurate.push_back(c.accurate);
          }
        StabilityBoundary b;
        b.system = system;
        b.integrator = integrators[m].label;
        b.kappa = kappa;
        b.predicted_cell = firstOfTail(predicted);
        b.predicted_tau = cellTau(taus, b.predicted_cell);
        b.eigen_cell = firstOfTail(eigen);
        b.measured_cell = firstOfTail(measured);
        b.measured_tau = cellTau(taus, b.measured_cell);
        b.accurate_tau = cellTau(taus, firstOfTail(accurate));
        b.agrees = std::abs(b.predicted_cell - b.measured_cell) <= 1;
        b.eigen_agrees = std::abs(b.eigen_cell - b.measured_cell) <= 1;
        summary.boundaries.push_back(b);
      }
  std::ofstream grid(out + "/spectrum_grid.csv");
  if (!grid) throw InputError("cannot write '" + out + "/spectrum_grid.csv'");
  grid << std::setprecision(8);
  grid << "system,tau_s,kappa,dimension,samples,stiffness_ratio_min,stiffness_ratio_median,stiffness_ratio_p90,stiffness_ratio_max,"
          "max_abs_eigenvalue,slowest_rate,max_positive_real,euler_step_limit_s,rk4_step_limit_s\n";
  for (const SpectrumStats& x : summary.spectrum_grid)
    grid << x.system << ',' << x.tau << ',' << x.kappa << ',' << x.dimension << ',' << x.samples << ',' << x.ratio_min << ','
         << x.ratio_median << ',' << x.ratio_p90 << ',' << x.ratio_max << ',' << x.rate_max << ',' << x.slowest_rate << ','
         << x.max_positive_real << ',' << x.euler_step_limit << ',' << x.rk4_step_limit << '\n';
}

/// The recommendation: at the scenario's tau and kappa, of the widest replayed system.
void recommend(const scenario::Scenario& sc, const StiffnessOptions& options, StiffnessSummary& summary) {
  const motion::NeuronParams base = sc.motion->params();
  const std::string basis = wants(options, "hierarchy") ? "hierarchy" : wants(options, "network") ? "network" : "";
  if (!basis.empty()) {
    const StiffnessCell* best = nullptr;
    double best_margin = 0.0;
    std::ostringstream rejected;
    for (const StiffnessCell& c : summary.cells) {
      if (c.system != basis || std::abs(c.tau - base.tau) > 1e-12 * base.tau || c.kappa != base.kappa) continue;
      const double limit = std::min(c.step_limit, c.eigen_step_limit);
      const double margin = limit / sc.dt;
      if (!c.accurate || margin < 2.0) {
        rejected << " " << c.integrator << " (" << (c.accurate ? "stability margin " + shortNumber(margin, 2) : c.status == "bounded" ? "activation error " + shortNumber(c.activation_error_max, 2) : c.status) << ")";
        continue;
      }
      if (!best || c.time_ms < best->time_ms) best = &c, best_margin = margin;
    }
    Recommendation& r = summary.recommendation;
    if (best) {
      r.integrator = best->integrator;
      r.method = best->integrator.substr(0, best->integrator.find('@'));
      if (best->integrator.find('@') != std::string::npos) {
        r.relative_tolerance = std::stod(best->integrator.substr(best->integrator.find('@') + 1));
        r.absolute_tolerance = r.relative_tolerance * 1e-2;
      }
      r.stability_margin = std::isfinite(best_margin) ? best_margin : kInf;
      std::ostringstream reason;
      reason << "the fastest integrator of the " << basis << " at tau " << shortNumber(base.tau) << " s, kappa " << shortNumber(base.kappa)
             << " that stays bounded with an activation error within " << shortNumber(options.activation_tolerance) << " ("
             << shortNumber(best->activation_error_max, 2) << ") and, if explicit, a linearized stability margin of at least 2 ("
             << (std::isfinite(best_margin) ? shortNumber(best_margin, 3) : std::string("unconditional")) << "): " << shortNumber(best->time_ms, 3)
             << " ms for " << best->control_steps << " control steps";
      for (const StiffnessCell& c : summary.cells)
        if (c.system == basis && c.tau == best->tau && c.kappa == best->kappa && &c != best && c.status == "bounded")
          reason << "; " << c.integrator << " " << shortNumber(c.time_ms, 3) << " ms";
      if (!rejected.str().empty()) reason << "; not eligible:" << rejected.str();
      r.reason = reason.str();
    } else {
      r.reason = "no integrator met the criteria at the scenario's tau and kappa:" + rejected.str();
    }
  }

}

}  // namespace

void StiffnessOptions::validate() const {
  if (scenario.empty()) throw InputError("a scenario file is required");
  if (grid != "full" && grid != "small") throw InputError("--grid must be 'full' or 'small', got '" + grid + "'");
  if (systems.empty()) throw InputError("--systems: name at least one of neuron, network, hierarchy");
  for (const std::string& s : systems)
    if (s != "neuron" && s != "network" && s != "hierarchy")
      throw InputError("--systems: unknown system '" + s + "' (neuron, network, hierarchy)");
  if (!(duration >= 0.0)) throw InputError("--duration must be non-negative, got " + std::to_string(duration));
  if (tolerances.empty()) throw InputError("--tolerances: give at least one CVODE relative tolerance");
  for (const double t : tolerances)
    if (!(t > 0.0 && t < 0.1)) throw InputError("--tolerances: each must lie in (0, 0.1), got " + shortNumber(t));
  if (!(activation_tolerance > 0.0))
    throw InputError("--activation-tolerance must be positive, got " + std::to_string(activation_tolerance));
  if (threads < 1) throw InputError("--threads must be at least 1, got " + std::to_string(threads));
}

StiffnessSummary runStiffnessStudy(const StiffnessOptions& options, std::ostream& progress) {
  options.validate();
  const auto study_start = std::chrono::steady_clock::now();
  const scenario::Scenario sc = scenario::loadScenario(options.scenario);
  const motion::NeuronParams base = sc.motion->params();
  const bool small = options.grid == "small";

  StiffnessSummary summary;
  summary.scenario = sc.name;
  summary.dt = sc.dt;
  summary.tau = base.tau;
  summary.kappa = base.kappa;
  const std::string out = options.out.empty() ? "results/" + sc.name + "/stiffness" : options.out;
  const StudyWorld& world = studyWorld();  // under MPI: rank 0 sweeps the neuron and writes, all ranks replay
  summary.out = out;
  summary.ranks = world.ranks;
  summary.root = world.root();
  if (world.root()) {
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) throw InputError("--out: cannot create '" + out + "': " + ec.message());
  }

  // Grids. The neuron's tau: log-spaced over the bounds of all kappa and S; the replays' tau:
  // the scenario's tau times powers of 2 (the scenario's cell is on the grid).
  summary.tau_grid_neuron = small ? geometric(0.004, std::sqrt(2.0), 11) : geometric(0.002, std::pow(250.0, 1.0 / 16.0), 17);
  summary.kappa_grid = small ? std::vector<double>{0.0, 1.0} : std::vector<double>{0.0, 0.1, 0.3, 1.0, 3.0, 10.0};
  summary.stimulus_grid = small ? std::vector<double>{2.5} : std::vector<double>{1.2, 2.5, 5.0};
  summary.tau_grid_replay = small ? geometric(base.tau / 16.0, 2.0, 5) : geometric(base.tau / 64.0, 2.0, 8);
  std::vector<double> replay_kappas = small ? std::vector<double>{0.0} : std::vector<double>{0.0, 0.3, 1.0, 3.0};
  if (std::find(replay_kappas.begin(), replay_kappas.end(), base.kappa) == replay_kappas.end()) replay_kappas.push_back(base.kappa);
  std::sort(replay_kappas.begin(), replay_kappas.end());
  const std::vector<IntegratorSpec> integrators = integratorsOf(options);

  if (wants(options, "neuron") && world.root()) sweepNeuron(sc, integrators, options, summary, progress);
  if (wants(options, "network") || wants(options, "hierarchy"))
    sweepReplays(sc, integrators, options, replay_kappas, out, world, summary, progress);
  if (!world.root()) return summary;
  recommend(sc, options, summary);

  summary.run_time_s = secondsSince(study_start);
  writeCells(out + "/cells.csv", summary.cells);
  writeBoundaries(out + "/boundaries.csv", summary);
  std::ofstream(out + "/summary.json") << summaryJson(summary) << "\n";
  std::ofstream(out + "/summary.md") << summaryMarkdown(summary);
  return summary;
}

}  // namespace rhomp::validation
