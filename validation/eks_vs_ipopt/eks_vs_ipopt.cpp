#include "eks_vs_ipopt/eks_vs_ipopt.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "eks/extended_kalman_smoother.hpp"
#include "ipopt/ipopt_solver.hpp"
#include "optimize/horizon_problem.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::validation {
namespace {

constexpr double kFeasibilityTolerance = 1e-6;  ///< [m] and [rad]

/// Percentile p in [0, 1] with linear interpolation between order statistics.
double percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double position = p * static_cast<double>(values.size() - 1);
  const std::size_t below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (position - static_cast<double>(below)) * (values[above] - values[below]);
}

/// min over t >= 1 and all pairs of the signed distance (pairs beyond the constraint cutoff
/// count with their lower bound).
double minDistance(const optimize::HorizonProblem& problem, const Eigen::MatrixXd& states) {
  double lowest = std::numeric_limits<double>::infinity();
  const int m = problem.constraintDimension(1);
  Eigen::VectorXd distance(m);
  Eigen::MatrixXd unused(m, problem.stateDimension());
  const std::unique_ptr<problem::ChainData> data = problem.createData();
  for (int t = 1; t < problem.steps() && m > 0; ++t) {
    problem.calcConstraints(*data, t, states.col(t), distance, unused);
    lowest = std::min(lowest, distance.minCoeff());
  }
  return lowest;
}

/// max over t and joints of how far q is beyond its limits (0 within them).
double limitViolation(const robot::RobotModel& robot, const Eigen::MatrixXd& states) {
  const auto q = states.topRows(robot.dof());
  const double below = (q.colwise() - robot.lowerLimits()).minCoeff();  // -inf for continuous joints: no violation
  const double above = (q.colwise() - robot.upperLimits()).maxCoeff();
  return std::max({0.0, -below, above});
}

double millisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

std::string csvField(const std::string& text) {
  std::string quoted = "\"";
  for (const char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

void writeCsv(const std::string& path, const std::vector<EksIpoptCase>& cases) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write '" + path + "'");
  out << std::setprecision(10);
  out << "case,start_step,start_time_s,offset_x_m,offset_y_m,offset_z_m,objective_prior,objective_eks,objective_ipopt,gap,"
         "min_distance_prior_m,min_distance_eks_m,min_distance_ipopt_m,limit_violation_eks_rad,limit_violation_ipopt_rad,"
         "eks_sweeps,eks_converged,ipopt_iterations,ipopt_success,ipopt_status,time_eks_ms,time_ipopt_ms,"
         "objective_hard,min_distance_hard_m,limit_violation_hard_rad,hard_iterations,hard_success,hard_status,time_hard_ms\n";
  for (const EksIpoptCase& c : cases) {
    out << c.index << ',' << c.start_step << ',' << c.start_time << ',' << c.offset[0] << ',' << c.offset[1] << ',' << c.offset[2]
        << ',' << c.objective_prior << ',' << c.objective_eks << ',' << c.objective_ipopt << ',' << c.gap << ','
        << c.min_distance_prior << ',' << c.min_distance_eks << ',' << c.min_distance_ipopt << ',' << c.limit_violation_eks << ','
        << c.limit_violation_ipopt << ',' << c.eks_sweeps << ',' << c.eks_converged << ',' << c.ipopt_iterations << ','
        << c.ipopt_success << ',' << csvField(c.ipopt_status) << ',' << c.time_eks_ms << ',' << c.time_ipopt_ms << ',';
    if (c.hard_solved)
      out << c.objective_hard << ',' << c.min_distance_hard << ',' << c.limit_violation_hard << ',' << c.hard_iterations << ','
          << c.hard_success << ',' << csvField(c.hard_status) << ',' << c.time_hard_ms << '\n';
    else
      out << ",,,,,,\n";
  }
}

std::string number(double value, int precision = 3) {
  std::ostringstream text;
  text << std::setprecision(precision) << value;
  return text.str();
}

void writeMarkdown(const std::string& path, const EksIpoptSummary& s, const EksIpoptOptions& options) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write '" + path + "'");
  out << "# EKS vs Ipopt: " << s.scenario << "\n\n"
      << s.cases.size() << " horizon problems (seed " << options.seed << ", '" << options.object << "' moved by N(0, "
      << options.perturbation << " m) per axis), each solved from the prior. gap = (J_EKS - J_Ipopt) / |J_Ipopt|, Ipopt "
      << "(tolerance 1e-8) on the same problem as ground truth; \"hard\" is Ipopt with distances >= 0 and joint limits as "
      << "constraints instead of costs.\n\n"
      << "| quantity | value |\n|---|---|\n"
      << "| cases | " << s.cases.size() << " |\n"
      << "| median gap | " << number(s.median_gap) << " |\n"
      << "| 90th percentile gap | " << number(s.p90_gap) << " |\n"
      << "| max gap | " << number(s.max_gap) << " |\n"
      << "| min gap | " << number(s.min_gap) << " |\n"
      << "| median EKS time [ms] | " << number(s.median_time_eks_ms, 4) << " |\n"
      << "| median Ipopt time [ms] | " << number(s.median_time_ipopt_ms, 4) << " |\n"
      << "| median speed-up (Ipopt / EKS time) | " << number(s.median_speedup) << " |\n"
      << "| Ipopt (soft) not converged | " << s.ipopt_failures << " |\n"
      << "| hard form not converged | " << s.hard_failures << " |\n"
      << "| EKS infeasible where hard Ipopt is feasible | " << s.eks_infeasible_where_ipopt_feasible << " |\n\n"
      << "| case | t [s] | J prior | J EKS | J Ipopt | gap | d_min EKS [m] | d_min Ipopt [m] | d_min hard [m] | EKS [ms] | Ipopt [ms] | Ipopt status |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const EksIpoptCase& c : s.cases)
    out << "| " << c.index << " | " << number(c.start_time) << " | " << number(c.objective_prior, 6) << " | " << number(c.objective_eks, 6)
        << " | " << number(c.objective_ipopt, 6) << " | " << number(c.gap) << " | " << number(c.min_distance_eks) << " | "
        << number(c.min_distance_ipopt) << " | " << (c.hard_solved ? number(c.min_distance_hard) : std::string("-")) << " | "
        << number(c.time_eks_ms, 4) << " | " << number(c.time_ipopt_ms, 4) << " | " << c.ipopt_status << " |\n";
}

}  // namespace

void EksIpoptOptions::validate() const {
  if (cases <= 0) throw InputError("--cases must be positive (got " + std::to_string(cases) + ")");
  if (!(perturbation >= 0.0 && std::isfinite(perturbation)))
    throw InputError("--perturbation must be a non-negative distance in m (got " + std::to_string(perturbation) + ")");
  if (horizon_steps < 0 || horizon_steps == 1)
    throw InputError("--horizon-steps must be at least 2, or 0 for the scenario's (got " + std::to_string(horizon_steps) + ")");
  if (ipopt_max_iterations < 1)
    throw InputError("--ipopt-max-iterations must be positive (got " + std::to_string(ipopt_max_iterations) + ")");
  if (hard_max_iterations < 0)
    throw InputError("--hard-max-iterations must not be negative (got " + std::to_string(hard_max_iterations) + ")");
}

EksIpoptSummary runEksIpoptValidation(const EksIpoptOptions& options, std::ostream& progress) {
  options.validate();
  const scenario::Scenario s = scenario::loadScenario(options.scenario);
  const int object = s.collision->objectIndex(options.object);
  const int T = options.horizon_steps > 0 ? options.horizon_steps : s.horizon_steps;
  const int run_steps = std::max(1, static_cast<int>(std::lround(s.duration / s.dt)));
  const std::string out = options.out.empty() ? "results/" + s.name + "/eks-ipopt" : options.out;
  std::filesystem::create_directories(out);

  eks::ExtendedKalmanSmoother smoother(s.optimizer.eks);
  ipopt::IpoptSettings truth_settings;  // soft form, tolerance 1e-8
  truth_settings.max_iterations = options.ipopt_max_iterations;
  const ipopt::IpoptSolver reference(truth_settings);
  ipopt::IpoptSettings hard_settings;
  hard_settings.formulation = ipopt::Formulation::Hard;
  hard_settings.max_iterations = std::max(options.hard_max_iterations, 1);
  const ipopt::IpoptSolver hard_solver(hard_settings);

  EksIpoptSummary summary;

  summary.out = out;
  summary.scenario = s.name;
  summary.horizon_steps = T;
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> offset_noise(0.0, 1.0);
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  int step = 0;
  for (int i = 0; i < options.cases; ++i) {
    EksIpoptCase c;
    c.index = i;
    c.start_step = static_cast<int>(std::floor((i + 0.5) * run_steps / options.cases));
    for (; step < c.start_step; ++step) s.simulator->step(state, 0.0, ws);
    c.start_time = state.t;
    predict::SimulationState start = state;
    Eigen::Vector3d offset;
    for (int k = 0; k < 3; ++k) c.offset[k] = offset[k] = options.perturbation * offset_noise(rng);
    start.world.object_pose[object].translation() += offset;
    const predict::Prediction prior = s.simulator->predict(start, T, 0.0, ws);
    const std::unique_ptr<optimize::HorizonProblem> soft_problem = scenario::makeHorizonProblem(s, prior);
    const optimize::HorizonProblem& soft = *soft_problem;
    const Eigen::MatrixXd initial = soft.priorStates();

    auto started = std::chrono::steady_clock::now();
    const eks::EksResult eks = smoother.solve(soft, initial);
    c.time_eks_ms = millisecondsSince(started);
    started = std::chrono::steady_clock::now();
    const ipopt::IpoptResult truth = reference.solve(soft, initial);
    c.time_ipopt_ms = millisecondsSince(started);

    // The hard form: its constraints also measure distances of every trajectory.
    const std::unique_ptr<optimize::HorizonProblem> hard_problem = scenario::makeHorizonProblem(s, prior, true);
    const optimize::HorizonProblem& hard = *hard_problem;
    c.objective_prior = eks.initial_objective;
    c.objective_eks = eks.objective;
    c.objective_ipopt = truth.objective;
    c.gap = (eks.objective - truth.objective) / std::abs(truth.objective);
    c.min_distance_prior = minDistance(hard, initial);
    c.min_distance_eks = minDistance(hard, eks.states);
    c.min_distance_ipopt = minDistance(hard, truth.states);
    c.limit_violation_eks = limitViolation(*s.robot, eks.states);
    c.limit_violation_ipopt = limitViolation(*s.robot, truth.states);
    c.eks_sweeps = eks.sweeps;
    c.eks_converged = eks.converged;
    c.ipopt_iterations = truth.iterations;
    c.ipopt_success = truth.success;
    c.ipopt_status = truth.status;
    summary.ipopt_failures += !truth.success;

    if (options.hard_max_iterations > 0) {
      started = std::chrono::steady_clock::now();
      const ipopt::IpoptResult constrained = hard_solver.solve(hard, hard.priorStates());
      c.time_hard_ms = millisecondsSince(started);
      c.hard_solved = true;
      c.objective_hard = constrained.objective;
      c.min_distance_hard = minDistance(hard, constrained.states);
      c.limit_violation_hard = limitViolation(*s.robot, constrained.states);
      c.hard_iterations = constrained.iterations;
      c.hard_success = constrained.success;
      c.hard_status = constrained.status;
      summary.hard_failures += !constrained.success;
      const bool eks_feasible = c.min_distance_eks >= -kFeasibilityTolerance && c.limit_violation_eks <= kFeasibilityTolerance;
      const bool hard_feasible = c.min_distance_hard >= -kFeasibilityTolerance && c.limit_violation_hard <= kFeasibilityTolerance;
      summary.eks_infeasible_where_ipopt_feasible += !eks_feasible && hard_feasible;
    }
    progress << "eks-ipopt: case " << i + 1 << "/" << options.cases << " (t = " << number(c.start_time) << " s): J prior "
             << number(c.objective_prior, 6) << ", EKS " << number(c.objective_eks, 6) << " (" << c.eks_sweeps << " sweeps, "
             << number(c.time_eks_ms, 4) << " ms), Ipopt " << number(c.objective_ipopt, 6) << " (" << c.ipopt_iterations
             << " iterations, " << number(c.time_ipopt_ms, 4) << " ms, " << c.ipopt_status << "), gap " << number(c.gap);
    if (c.hard_solved)
      progress << "; hard J " << number(c.objective_hard, 6) << ", d_min " << number(c.min_distance_hard) << " m ("
               << c.hard_iterations << " iterations, " << number(c.time_hard_ms, 4) << " ms, " << c.hard_status << ")";
    progress << std::endl;
    summary.cases.push_back(c);
  }

  std::vector<double> gaps, eks_ms, ipopt_ms, hard_ms, speedups;
  for (const EksIpoptCase& c : summary.cases) {
    gaps.push_back(c.gap);
    eks_ms.push_back(c.time_eks_ms);
    ipopt_ms.push_back(c.time_ipopt_ms);
    speedups.push_back(c.time_ipopt_ms / c.time_eks_ms);
    if (c.hard_solved) hard_ms.push_back(c.time_hard_ms);
  }
  summary.median_gap = percentile(gaps, 0.5);
  summary.p90_gap = percentile(gaps, 0.9);
  summary.max_gap = *std::max_element(gaps.begin(), gaps.end());
  summary.min_gap = *std::min_element(gaps.begin(), gaps.end());
  summary.median_time_eks_ms = percentile(eks_ms, 0.5);
  summary.median_time_ipopt_ms = percentile(ipopt_ms, 0.5);
  summary.median_time_hard_ms = hard_ms.empty() ? 0.0 : percentile(hard_ms, 0.5);
  summary.median_speedup = percentile(speedups, 0.5);

  writeCsv(out + "/cases.csv", summary.cases);
  std::ofstream(out + "/summary.json") << summaryJson(summary, options) << "\n";
  writeMarkdown(out + "/summary.md", summary, options);
  return summary;
}

std::string summaryJson(const EksIpoptSummary& s, const EksIpoptOptions& options) {
  nlohmann::ordered_json j;
  j["cases"] = s.cases.size();
  j["median_gap"] = s.median_gap;
  j["p90_gap"] = s.p90_gap;
  j["max_gap"] = s.max_gap;
  j["median_time_eks_ms"] = s.median_time_eks_ms;
  j["median_time_ipopt_ms"] = s.median_time_ipopt_ms;
  j["median_speedup"] = s.median_speedup;
  j["eks_infeasible_where_ipopt_feasible"] = s.eks_infeasible_where_ipopt_feasible;
  j["scenario"] = s.scenario;
  j["seed"] = options.seed;
  j["horizon_steps"] = s.horizon_steps;
  j["object"] = options.object;
  j["perturbation_m"] = options.perturbation;
  j["min_gap"] = s.min_gap;
  j["ipopt_failures"] = s.ipopt_failures;
  j["hard_failures"] = s.hard_failures;
  j["median_time_hard_ms"] = s.median_time_hard_ms;
  j["ipopt_max_iterations"] = options.ipopt_max_iterations;
  j["hard_max_iterations"] = options.hard_max_iterations;
  return j.dump(2);
}

}  // namespace rhomp::validation
