#include "eks_vs_ipopt/eks_vs_ipopt.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <sstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "common/progress.hpp"
#include "common/input_error.hpp"
#include "common/json_number.hpp"
#include "common/percentile.hpp"
#include "common/report_format.hpp"
#include "common/stopwatch.hpp"
#include "distributed/study_folder.hpp"
#include "distributed/work_units.hpp"
#include "eks/extended_kalman_smoother.hpp"
#include "ipopt/chain_evaluation.hpp"
#include "ipopt/ipopt_solver.hpp"
#include "optimize/horizon_problem.hpp"
#include "run/closed_loop_run.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::validation {
namespace {

constexpr double kFeasibilityTolerance = 1e-6;  ///< [m] and [rad]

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

/// HorizonProblem::countNonsmoothPairs summed over t >= 1 (x_0 is fixed).
int nonsmoothPairSteps(const optimize::HorizonProblem& problem, const Eigen::MatrixXd& states) {
  const std::unique_ptr<problem::ChainData> data = problem.createData();
  int count = 0;
  for (int t = 1; t < problem.steps(); ++t) count += problem.countNonsmoothPairs(*data, t, states.col(t));
  return count;
}

/// max over t and joints of how far q is beyond its limits (0 within them).
double limitViolation(const robot::RobotModel& robot, const Eigen::MatrixXd& states) {
  const auto q = states.topRows(robot.dof());
  const double below = (q.colwise() - robot.lowerLimits()).minCoeff();  // -inf for continuous joints: no violation
  const double above = (q.colwise() - robot.upperLimits()).maxCoeff();
  return std::max({0.0, -below, above});
}

std::string csvField(const std::string& text) {
  std::string quoted = "\"";
  for (const char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

/// Ipopt's gradient scaling of the prior times |x - P(x - g)|_inf (EksIpoptCase::optimality_eks).
class Optimality {
 public:
  Optimality(const problem::ChainProblem& problem, const Eigen::MatrixXd& prior, int threads)
      : problem_(problem), evaluation_(problem, threads), lower_(problem.stateDimension()), upper_(problem.stateDimension()) {
    scale_ = 1.0;
    const double prior_norm = projectedGradientNorm(prior);
    if (prior_norm > 100.0) scale_ = 100.0 / prior_norm;
  }
  double operator()(const Eigen::MatrixXd& states) { return scale_ * projectedGradientNorm(states); }

 private:
  double projectedGradientNorm(const Eigen::MatrixXd& states) {
    evaluation_.evaluate(states);
    Eigen::MatrixXd gradient(states.rows(), states.cols());
    evaluation_.gradient(gradient);
    double worst = 0.0;
    for (int t = 0; t < states.cols(); ++t) {
      problem_.stateDomain(t, lower_, upper_);
      const Eigen::VectorXd moved = (states.col(t) - gradient.col(t)).cwiseMax(lower_).cwiseMin(upper_);
      worst = std::max(worst, (states.col(t) - moved).cwiseAbs().maxCoeff());
    }
    return worst;
  }
  const problem::ChainProblem& problem_;
  ipopt::ChainEvaluation evaluation_;
  Eigen::VectorXd lower_, upper_;
  double scale_;
};

constexpr double kTinyObjective = 1e-6;  ///< of |J_ref|: below it the gap is absolute
constexpr double kLocalOptimumTolerance = 1e-4;  ///< of the polish gap
const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The reference of a case from its Ipopt solves (EksIpoptCase::objective_ipopt).
void setReference(EksIpoptCase& c) {
  c.reference_converged = false;
  c.reference_start = "none";
  c.objective_ipopt = c.gap = c.polish_gap = kNaN;
  for (const auto& [start, solve] : {std::pair<const char*, const IpoptSolve*>{"prior", &c.from_prior}, {"eks", &c.from_eks}})
    if (solve->ran && solve->converged && !(solve->objective >= c.objective_ipopt)) {
      c.objective_ipopt = solve->objective;
      c.reference_start = start;
      c.reference_converged = true;
    }
  if (c.reference_converged) c.gap = relativeGap(c.objective_eks, c.objective_ipopt, &c.gap_absolute);
  if (c.from_eks.ran && c.from_eks.converged) c.polish_gap = relativeGap(c.objective_eks, c.from_eks.objective);
}

const char* const kCsvHeader =
    "case,source,start_step,start_time_s,offset_x_m,offset_y_m,offset_z_m,objective_prior,objective_eks,objective_ipopt,"
    "reference_converged,reference_start,gap,gap_absolute,polish_gap,optimality_eks,optimality_ipopt,"
    "min_distance_prior_m,min_distance_eks_m,min_distance_ipopt_m,limit_violation_eks_rad,limit_violation_ipopt_rad,"
    "eks_sweeps,eks_converged,ipopt_iterations,ipopt_success,ipopt_status,time_eks_ms,time_ipopt_ms,ipopt_kkt_error,"
    "objective_polish,polish_iterations,polish_success,polish_status,time_polish_ms,"
    "objective_hard,objective_hard_soft,min_distance_hard_m,limit_violation_hard_rad,hard_iterations,hard_success,"
    "hard_status,time_hard_ms,scenario,risk,nonsmooth_pair_steps_eks,nonsmooth_pair_steps_ipopt,objective_ipopt_from_prior,rank";
/// The header before its last two columns (studies written before MPI): read with Ipopt's J from
/// the prior unknown (NaN) and rank 0.
const std::size_t kColumnsBeforeMpi = 47;

void writeCsvRow(std::ostream& out, const EksIpoptCase& c) {
  out << std::setprecision(17);  // every double read back exactly (a resumed or merged study is the same study)
  out << c.index << ',' << c.source << ',' << c.start_step << ',' << c.start_time << ',' << c.offset[0] << ',' << c.offset[1]
      << ',' << c.offset[2] << ',' << c.objective_prior << ',' << c.objective_eks << ',' << c.objective_ipopt << ','
      << c.reference_converged << ',' << c.reference_start << ',' << c.gap << ',' << c.gap_absolute << ',' << c.polish_gap
      << ',' << c.optimality_eks << ',' << c.optimality_ipopt << ',' << c.min_distance_prior << ',' << c.min_distance_eks
      << ',' << c.min_distance_ipopt << ',' << c.limit_violation_eks << ',' << c.limit_violation_ipopt << ',' << c.eks_sweeps
      << ',' << c.eks_converged << ',' << c.ipopt_iterations << ',' << c.ipopt_success << ',' << csvField(c.ipopt_status)
      << ',' << c.time_eks_ms << ',' << c.time_ipopt_ms << ',' << c.from_prior.kkt_error << ',';
  if (c.from_eks.ran)
    out << c.from_eks.objective << ',' << c.from_eks.iterations << ',' << c.from_eks.converged << ','
        << csvField(c.from_eks.status) << ',' << c.from_eks.time_ms << ',';
  else
    out << ",,,,,";
  if (c.hard_solved)
    out << c.objective_hard << ',' << c.objective_hard_soft << ',' << c.min_distance_hard << ',' << c.limit_violation_hard
        << ',' << c.hard_iterations << ',' << c.hard_success << ',' << csvField(c.hard_status) << ',' << c.time_hard_ms;
  else
    out << ",,,,,,,";
  out << ',' << csvField(c.scenario) << ',' << c.risk << ',' << c.nonsmooth_pair_steps_eks << ',' << c.nonsmooth_pair_steps_ipopt
      << ',' << c.from_prior.objective << ',' << c.rank << '\n';
}

/// Written beside and renamed over `path`: a study that dies while writing keeps the old file.
void writeCsv(const std::string& path, const std::vector<EksIpoptCase>& cases) {
  std::ostringstream text;
  text << kCsvHeader << '\n';
  for (const EksIpoptCase& c : cases) writeCsvRow(text, c);
  writeFileAtomically(path, text.str());
}

/// The fields of one CSV line (double quotes around a field, "" inside it).
std::vector<std::string> csvFields(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') fields.back() += '"', ++i;
    else if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) fields.emplace_back();
    else fields.back() += c;
  }
  return fields;
}

/// What makes two shards parts of one study: the options that choose and solve the cases (not
/// the shard, the output folder, the threads or a resume).
nlohmann::ordered_json studyIdentity(const EksIpoptOptions& options) {
  nlohmann::ordered_json files = nlohmann::ordered_json::array();
  std::vector<std::string> paths = {options.scenario};
  paths.insert(paths.end(), options.more_scenarios.begin(), options.more_scenarios.end());
  for (const std::string& path : paths)
    files.push_back({{"file", std::filesystem::path(path).filename().string()}, {"fnv1a64", fileHash(path)}});
  nlohmann::ordered_json j;
  j["study"] = "eks-ipopt";
  j["scenarios"] = files;
  j["sources"] = options.sources;
  j["cases"] = options.cases;
  j["seed"] = options.seed;
  j["object"] = options.object;
  j["perturbation_m"] = options.perturbation;
  j["horizon_steps"] = options.horizon_steps;
  j["ipopt_max_iterations"] = options.ipopt_max_iterations;
  j["hard_max_iterations"] = options.hard_max_iterations;
  j["ipopt_hessian"] = ipopt::toString(options.hessian);
  j["polish"] = options.polish;
  j["eks_max_sweeps"] = options.eks_max_sweeps;
  j["only_cases"] = options.only_cases;
  return j;
}

nlohmann::ordered_json readJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("'" + path + "': not found (is its folder the output of rhomp validate eks-ipopt?)");
  try {
    return nlohmann::ordered_json::parse(in);
  } catch (const nlohmann::json::exception& error) {
    throw InputError("'" + path + "': not JSON (" + std::string(error.what()) + ")");
  }
}

void writeMarkdown(const std::string& path, const EksIpoptSummary& s, const EksIpoptOptions& options) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write '" + path + "'");
  const int n = static_cast<int>(s.cases.size());
  out << "# EKS vs Ipopt: " << s.scenario << "\n\n"
      << n << " horizon problems of T_h = " << s.horizon_steps << " steps (seed " << options.seed << ", '" << options.object
      << "' moved by N(0, " << options.perturbation << " m) per axis), each solved by the EKS from the prior and by Ipopt "
      << "(tolerance 1e-8, " << s.hessian << " Hessian, at most " << options.ipopt_max_iterations << " iterations) on the same "
      << "problem from the prior" << (options.polish ? " and from the EKS's solution (the polish)" : "") << ". The reference "
      << "of a case is the lowest J of its converged Ipopt solves; gap = (J_EKS - J_ref) / |J_ref|. A negative gap means the "
      << "EKS found a lower J than every converged Ipopt start: another local optimum, not an error of the reference. A "
      << "polish gap above " << kLocalOptimumTolerance << " means Ipopt still descended from the EKS's solution: the EKS did "
      << "not stop at a local optimum. Statistics are over the " << s.reference_converged << " cases with a converged "
      << "reference; failures are listed below, never averaged in. Both solvers ran on " << s.threads << " thread(s); times "
      << "are of their solve calls alone. \"hard\" is Ipopt with distances >= 0 and joint limits as constraints instead of "
      << "costs.\n\n"
      << "| quantity | value |\n|---|---|\n"
      << "| cases | " << n << " |\n"
      << "| reference converged | " << s.reference_converged << " of " << n << " |\n"
      << "| Ipopt from the prior not converged | " << s.ipopt_failures << " |\n"
      << "| median gap | " << number(s.median_gap) << " |\n"
      << "| 90th percentile gap | " << number(s.p90_gap) << " |\n"
      << "| max gap | " << number(s.max_gap) << " |\n"
      << "| min gap | " << number(s.min_gap) << " |\n"
      << "| median polish gap | " << number(s.median_polish_gap) << " |\n"
      << "| 90th percentile polish gap | " << number(s.p90_polish_gap) << " |\n"
      << "| EKS not at a local optimum (polish gap > " << kLocalOptimumTolerance << ") | " << s.eks_not_local_optimum << " |\n"
      << "| median first-order optimality EKS / Ipopt | " << number(s.median_optimality_eks) << " / "
      << number(s.median_optimality_ipopt) << " |\n"
      << "| median EKS time [ms] | " << number(s.median_time_eks_ms, 4) << " |\n"
      << "| median Ipopt time [ms] (converged solves) | " << number(s.median_time_ipopt_ms, 4) << " |\n"
      << "| median Ipopt iterations | " << number(s.median_ipopt_iterations, 4) << " |\n"
      << "| median speed-up (Ipopt / EKS solve time) | " << number(s.median_speedup) << " |\n"
      << "| threads (both solvers) | " << s.threads << " |\n"
      << "| hard form converged | "
      << (options.hard_max_iterations > 0 ? std::to_string(s.hard_converged) + " of " + std::to_string(n) : "not solved")
      << " |\n"
      << "| EKS infeasible where hard Ipopt is feasible | " << s.eks_infeasible_where_ipopt_feasible << " |\n"
      << "| study wall time [s] | " << number(s.wall_seconds, 4) << " |\n\n";
  if (s.tiny_references > 0)
    out << s.tiny_references << " case(s) have |J_ref| < " << kTinyObjective << ": their gap is absolute (gap_absolute in cases.csv).\n\n";
  out << "## Failures\n\n";
  if (s.failures.empty()) out << "None.\n";
  for (const EksIpoptFailure& f : s.failures) {
    out << "- case " << f.index << ", " << f.solve << ": " << f.status << " after " << f.iterations << " iterations";
    for (const EksIpoptCase& c : s.cases)
      if (c.index == f.index && f.solve == "ipopt from prior")
        out << " (" << c.nonsmooth_pair_steps_ipopt << " non-smooth pair-steps at its iterate, " << c.nonsmooth_pair_steps_eks
            << " at the EKS's solution)";
    out << "\n";
  }
  out << "\n## Cases\n\n"
      << "| case | source | t [s] | J prior | J EKS | J ref (start) | gap | polish gap | J hard (soft J) | d_min EKS / ref / hard [m] | "
         "EKS [ms] | Ipopt [ms] (iterations) | Ipopt status |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const EksIpoptCase& c : s.cases)
    out << "| " << c.index << " | " << c.scenario << " " << c.source << (c.risk > 0.0 ? " (risk " + number(c.risk) + ")" : std::string()) << " | " << number(c.start_time) << " | " << number(c.objective_prior, 6) << " | "
        << number(c.objective_eks, 6) << " | " << number(c.objective_ipopt, 6) << " (" << c.reference_start << ") | "
        << number(c.gap) << (c.gap_absolute ? " (abs.)" : "") << " | " << number(c.polish_gap) << " | "
        << (c.hard_solved ? number(c.objective_hard, 4) + " (" + number(c.objective_hard_soft, 6) + ")" : std::string("-"))
        << " | " << number(c.min_distance_eks) << " / " << number(c.min_distance_ipopt) << " / "
        << (c.hard_solved ? number(c.min_distance_hard) : std::string("-")) << " | " << number(c.time_eks_ms, 4) << " | "
        << number(c.time_ipopt_ms, 4) << " (" << c.ipopt_iterations << ") | " << c.ipopt_status << " |\n";
}

}  // namespace

IpoptSolve solveFrom(const ipopt::IpoptSolver& solver, const problem::ChainProblem& problem, const Eigen::MatrixXd& states,
                     Eigen::MatrixXd* solution) {
  const ipopt::IpoptResult result = solver.solve(problem, states);
  IpoptSolve solve;
  solve.ran = true;
  solve.converged = result.success;
  solve.status = result.status;
  solve.objective = result.objective;
  solve.iterations = result.iterations;
  solve.kkt_error = result.kkt_error;
  solve.time_ms = 1e3 * result.solve_seconds;
  if (solution) *solution = result.states;
  return solve;
}

double relativeGap(double value, double reference, bool* absolute) {
  const bool tiny = std::abs(reference) < kTinyObjective;
  if (absolute) *absolute = tiny;
  return tiny ? value - reference : (value - reference) / std::abs(reference);
}

namespace {
/// One row of cases.csv from its fields; `where` names the file and line in errors.
EksIpoptCase caseFromFields(const std::vector<std::string>& f, const std::vector<std::string>& header, const std::string& where) {
  std::size_t k = 0;
  auto text = [&] { return f[k++]; };
  auto real = [&] {
    const std::string& v = f[k++];
    char* end = nullptr;
    const double value = std::strtod(v.c_str(), &end);  // nan, inf and subnormals as written
    if (v.empty() || end != v.c_str() + v.size())
      throw InputError(where + ", column " + header[k - 1] + ": '" + v + "' is not a number");
    return value;
  };
  auto integer = [&] { return static_cast<int>(real()); };
  auto flag = [&] { return real() != 0.0; };
  EksIpoptCase c;
  c.index = integer();
  c.source = text();
  c.start_step = integer();
  c.start_time = real();
  for (double& o : c.offset) o = real();
  c.objective_prior = real(), c.objective_eks = real(), c.objective_ipopt = real();
  c.reference_converged = flag(), c.reference_start = text(), c.gap = real(), c.gap_absolute = flag(), c.polish_gap = real();
  c.optimality_eks = real(), c.optimality_ipopt = real();
  c.min_distance_prior = real(), c.min_distance_eks = real(), c.min_distance_ipopt = real();
  c.limit_violation_eks = real(), c.limit_violation_ipopt = real();
  c.eks_sweeps = integer(), c.eks_converged = flag();
  c.ipopt_iterations = integer(), c.ipopt_success = flag(), c.ipopt_status = text();
  c.time_eks_ms = real(), c.time_ipopt_ms = real();
  c.from_prior = {true, c.ipopt_success, c.ipopt_status, kNaN, c.ipopt_iterations, real(), c.time_ipopt_ms};
  c.from_eks.ran = !f[k].empty();
  if (c.from_eks.ran) {
    c.from_eks.objective = real(), c.from_eks.iterations = integer(), c.from_eks.converged = flag();
    c.from_eks.status = text(), c.from_eks.time_ms = real();
  } else {
    k += 5;
  }
  c.hard_solved = !f[k].empty();
  if (c.hard_solved) {
    c.objective_hard = real(), c.objective_hard_soft = real(), c.min_distance_hard = real(), c.limit_violation_hard = real();
    c.hard_iterations = integer(), c.hard_success = flag(), c.hard_status = text(), c.time_hard_ms = real();
  } else {
    k += 8;
  }
  c.scenario = text(), c.risk = real(), c.nonsmooth_pair_steps_eks = integer(), c.nonsmooth_pair_steps_ipopt = integer();
  if (k < f.size()) c.from_prior.objective = real(), c.rank = integer();
  return c;
}
}  // namespace

std::vector<EksIpoptCase> readCasesCsv(const std::string& path, bool drop_cut_last_row) {
  std::ifstream in(path);
  if (!in) throw InputError("'" + path + "': not found");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = csvFields(line);
  std::vector<std::string> expected = csvFields(kCsvHeader);
  if (header.size() == kColumnsBeforeMpi) expected.resize(kColumnsBeforeMpi);  // written before MPI
  if (header != expected) throw InputError("'" + path + "': not a cases.csv of this rhomp (its header differs)");
  std::vector<EksIpoptCase> cases;
  for (int row = 2; std::getline(in, line); ++row) {
    if (line.empty()) continue;
    if (in.eof() && drop_cut_last_row) break;  // no newline after it: the study died while writing it
    const std::vector<std::string> f = csvFields(line);
    if (f.size() != header.size())
      throw InputError("'" + path + "', line " + std::to_string(row) + ": " + std::to_string(f.size()) + " fields, the header has " +
                       std::to_string(header.size()) + " (a row cut short: rerun its case)");
    cases.push_back(caseFromFields(f, header, "'" + path + "', line " + std::to_string(row)));
  }
  return cases;
}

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
  if (threads < 0) throw InputError("--threads must not be negative (got " + std::to_string(threads) + ")");
  if (eks_max_sweeps < 0) throw InputError("--eks-max-sweeps must not be negative (got " + std::to_string(eks_max_sweeps) + ")");
  for (int k : only_cases)
    if (k < 0 || k >= cases)
      throw InputError("--only-cases: case " + std::to_string(k) + " is not one of 0 .. " + std::to_string(cases - 1) + " (--cases " +
                       std::to_string(cases) + ")");
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    throw InputError("--shard K/N needs N >= 1 and 0 <= K < N (got " + std::to_string(shard_index) + "/" + std::to_string(shard_count) + ")");
  if (sources.empty()) throw InputError("--sources must name at least one of kinematic, reactive, rho");
  for (std::size_t i = 0; i < sources.size(); ++i) {
    if (sources[i] != "kinematic" && sources[i] != "reactive" && sources[i] != "rho")
      throw InputError("--sources: '" + sources[i] + "' is not one of kinematic, reactive, rho");
    if (std::find(sources.begin(), sources.begin() + static_cast<long>(i), sources[i]) != sources.begin() + static_cast<long>(i))
      throw InputError("--sources: '" + sources[i] + "' is named twice");
  }
}

namespace {
/// Where a case starts: the state and the risk at step `step` of a stream's run.
struct CaseStart {
  std::size_t scenario = 0;
  std::string source;
  int step = 0;
  predict::SimulationState state;
  double risk = 0.0;
};

/// The starts of `count` cases of the stream (scenario, source): steps floor((j + 1/2) K / count)
/// of its run, K steps over the scenario's duration. The closed-loop runs write into `run_dir`.
std::vector<CaseStart> sampleStream(const scenario::Scenario& s, std::size_t scenario_index, const std::string& source, int count,
                                    const std::string& run_dir) {
  const int run_steps = std::max(1, static_cast<int>(std::lround(s.duration / s.dt)));
  std::vector<int> steps(count);
  for (int j = 0; j < count; ++j) steps[j] = static_cast<int>(std::floor((j + 0.5) * run_steps / count));
  std::vector<CaseStart> starts;
  if (source == "kinematic") {  // the MP layer alone, risk 0
    predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
    predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
    int step = 0;
    for (const int target : steps) {
      for (; step < target; ++step) s.simulator->step(state, 0.0, ws);
      starts.push_back({scenario_index, source, target, state, 0.0});
    }
    return starts;
  }
  run::RunOptions run_options;
  run_options.mode = run::parseRunMode(source);
  run_options.plant = plant::PlantKind::Kinematic;
  run_options.observe = [&](int k, const predict::SimulationState& state, double risk) {
    while (starts.size() < steps.size() && steps[starts.size()] == k) starts.push_back({scenario_index, source, k, state, risk});
  };
  const run::RunSummary run = run::runClosedLoop(s, run_options, run_dir);
  if (starts.size() != steps.size())
    throw std::runtime_error("eks-ipopt: the " + source + " run of " + s.name + " stopped after " + std::to_string(run.steps) +
                             " of " + std::to_string(run_steps) + " steps" +
                             (run.plant_diverged ? " (" + run.plant_divergence + ")" : std::string()));
  return starts;
}
}  // namespace

EksIpoptSummary runEksIpoptValidation(const EksIpoptOptions& options, std::ostream& progress) {
  options.validate();
  const auto study_started = std::chrono::steady_clock::now();
  const StudyWorld& world = studyWorld();  // every rank sets the study up alike; rank 0 alone writes
  std::vector<std::string> files = {options.scenario};
  files.insert(files.end(), options.more_scenarios.begin(), options.more_scenarios.end());
  std::vector<std::unique_ptr<scenario::Scenario>> scenarios;
  std::vector<int> objects;
  std::vector<std::unique_ptr<eks::ExtendedKalmanSmoother>> smoothers;  // each with its scenario's settings
  for (const std::string& file : files) {
    scenarios.push_back(std::make_unique<scenario::Scenario>(scenario::loadScenario(file)));
    const scenario::Scenario& s = *scenarios.back();
    objects.push_back(s.collision->objectIndex(options.object));
    eks::EksSettings eks_settings = s.optimizer.eks;
    eks_settings.threads = threadsPerRank(options.threads, world);
    if (options.eks_max_sweeps > 0) eks_settings.max_sweeps = options.eks_max_sweeps;
    smoothers.push_back(std::make_unique<eks::ExtendedKalmanSmoother>(eks_settings));
  }
  const scenario::Scenario& first = *scenarios.front();
  const std::string shard_name = std::to_string(options.shard_index) + "-of-" + std::to_string(options.shard_count);
  const std::string out = !options.resume.empty() ? options.resume
                          : !options.out.empty()  ? options.out
                          : options.shard_count > 1 ? "results/" + first.name + "/eks-ipopt-shard-" + shard_name
                                                    : "results/" + first.name + "/eks-ipopt";
  // The study's identity first, then each case's row as it is solved (a study that dies loses
  // only the cases it was solving; --resume takes the rows there and solves the rest).
  nlohmann::ordered_json study;
  study["identity"] = studyIdentity(options);
  study["shard"] = {{"index", options.shard_index}, {"count", options.shard_count}};
  study["scenario"] = first.name;
  study["horizon_steps"] = options.horizon_steps > 0 ? options.horizon_steps : first.horizon_steps;
  std::map<int, EksIpoptCase> done;
  std::ofstream rows;
  if (world.root()) {
    std::filesystem::create_directories(out);
    if (!options.resume.empty()) {
      const nlohmann::ordered_json stored = readJsonFile(out + "/study.json");
      if (stored != study)
        throw InputError("--resume " + out + ": its study.json is of another study or shard (" + stored.dump() +
                         "), not of these options (" + study.dump() + ")");
      for (const EksIpoptCase& c : readCasesCsv(out + "/cases.csv", true)) done[c.index] = c;
      progress << "eks-ipopt: resuming " << out << " with " << done.size() << " case(s) already solved\n";
    } else {
      std::ofstream(out + "/study.json") << study.dump(2) << "\n";
    }
    std::vector<EksIpoptCase> kept;  // the header, or the rows kept (without one cut short by the death being resumed)
    for (const auto& entry : done) kept.push_back(entry.second);
    writeCsv(out + "/cases.csv", kept);
    rows.open(out + "/cases.csv", std::ios::app);
    if (!rows) throw InputError("cannot write '" + out + "/cases.csv'");
  }
  const int threads = smoothers.front()->threads();
  ipopt::IpoptSettings truth_settings;  // soft form, tolerance 1e-8
  truth_settings.max_iterations = options.ipopt_max_iterations;
  truth_settings.hessian = options.hessian;
  truth_settings.threads = threads;
  const ipopt::IpoptSolver reference(truth_settings);
  ipopt::IpoptSettings hard_settings;
  hard_settings.formulation = ipopt::Formulation::Hard;
  hard_settings.max_iterations = std::max(options.hard_max_iterations, 1);
  hard_settings.threads = threads;
  const ipopt::IpoptSolver hard_solver(hard_settings);

  // The cases dealt in turn to the streams (scenario, source): case i is the (i / S)-th of stream
  // i % S. The closed-loop runs of ranks > 0 go to a folder of their own, removed after.
  const std::string runs = world.root() ? out + "/runs"
                                        : (std::filesystem::temp_directory_path() /
                                           ("rhomp-eks-ipopt-" + std::to_string(getpid()) + "-rank-" + std::to_string(world.rank)))
                                              .string();
  const int streams = static_cast<int>(files.size() * options.sources.size());
  std::vector<std::vector<CaseStart>> stream_starts(streams);
  for (int stream = 0; stream < streams && stream < options.cases; ++stream) {
    const std::size_t k = static_cast<std::size_t>(stream) / options.sources.size();
    const std::string& source = options.sources[static_cast<std::size_t>(stream) % options.sources.size()];
    const int count = (options.cases - stream + streams - 1) / streams;
    stream_starts[stream] = sampleStream(*scenarios[k], k, source, count, runs + "/" + scenarios[k]->name + "-" + source);
  }
  if (!world.root()) std::filesystem::remove_all(runs);
  // Case i's offset is the i-th draw of the seed's stream, whichever process solves it.
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> offset_noise(0.0, 1.0);
  std::vector<Eigen::Vector3d> offsets(static_cast<std::size_t>(options.cases));
  for (Eigen::Vector3d& offset : offsets)
    for (int k = 0; k < 3; ++k) offset[k] = options.perturbation * offset_noise(rng);

  EksIpoptSummary summary;
  summary.out = out;
  summary.scenario = first.name;
  summary.horizon_steps = options.horizon_steps > 0 ? options.horizon_steps : first.horizon_steps;
  summary.threads = threads;
  summary.ranks = world.ranks;
  summary.root = world.root();
  summary.hessian = ipopt::toString(options.hessian);
  std::vector<int> units;  // the cases of this shard still to solve
  for (int i = 0; i < options.cases; ++i)
    if (i % options.shard_count == options.shard_index && !done.count(i) &&
        (options.only_cases.empty() || std::find(options.only_cases.begin(), options.only_cases.end(), i) != options.only_cases.end()))
      units.push_back(i);

  auto solveCase = [&](int i) {
    const CaseStart& from = stream_starts[i % streams][i / streams];
    const scenario::Scenario& s = *scenarios[from.scenario];
    eks::ExtendedKalmanSmoother& smoother = *smoothers[from.scenario];
    const int T = options.horizon_steps > 0 ? options.horizon_steps : s.horizon_steps;
    EksIpoptCase c;
    c.index = i;
    c.rank = world.rank;
    c.scenario = s.name;
    c.source = from.source;
    c.start_step = from.step;
    c.start_time = from.state.t;
    c.risk = from.risk;
    for (int k = 0; k < 3; ++k) c.offset[k] = offsets[static_cast<std::size_t>(i)][k];
    predict::SimulationState start = from.state;
    predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
    start.world.object_pose[objects[from.scenario]].translation() += offsets[static_cast<std::size_t>(i)];
    const predict::Prediction prior = s.simulator->predict(start, T, from.risk, ws);
    const std::unique_ptr<optimize::HorizonProblem> soft_problem = scenario::makeHorizonProblem(s, prior);
    const optimize::HorizonProblem& soft = *soft_problem;
    const Eigen::MatrixXd initial = soft.priorStates();

    auto started = std::chrono::steady_clock::now();
    const eks::EksResult eks = smoother.solve(soft, initial);
    c.time_eks_ms = millisecondsSince(started);
    Eigen::MatrixXd from_prior, from_eks;
    c.from_prior = solveFrom(reference, soft, initial, &from_prior);
    if (options.polish) c.from_eks = solveFrom(reference, soft, eks.states, &from_eks);
    c.objective_prior = eks.initial_objective;
    c.objective_eks = eks.objective;
    setReference(c);
    const Eigen::MatrixXd& best = c.reference_start == "eks" ? from_eks : from_prior;

    // The hard form: its constraints also measure distances of every trajectory.
    const std::unique_ptr<optimize::HorizonProblem> hard_problem = scenario::makeHorizonProblem(s, prior, true);
    const optimize::HorizonProblem& hard = *hard_problem;
    c.min_distance_prior = minDistance(hard, initial);
    c.min_distance_eks = minDistance(hard, eks.states);
    c.min_distance_ipopt = minDistance(hard, best);
    c.limit_violation_eks = limitViolation(*s.robot, eks.states);
    c.limit_violation_ipopt = limitViolation(*s.robot, best);
    c.nonsmooth_pair_steps_eks = nonsmoothPairSteps(soft, eks.states);
    c.nonsmooth_pair_steps_ipopt = nonsmoothPairSteps(soft, best);
    Optimality optimality(soft, initial, summary.threads);
    c.optimality_eks = optimality(eks.states);
    c.optimality_ipopt = optimality(best);
    c.eks_sweeps = eks.sweeps;
    c.eks_converged = eks.converged;
    c.ipopt_iterations = c.from_prior.iterations;
    c.ipopt_success = c.from_prior.converged;
    c.ipopt_status = c.from_prior.status;
    c.time_ipopt_ms = c.from_prior.time_ms;

    if (options.hard_max_iterations > 0) {
      const ipopt::IpoptResult constrained = hard_solver.solve(hard, hard.priorStates());
      c.time_hard_ms = 1e3 * constrained.solve_seconds;
      c.hard_solved = true;
      c.objective_hard = constrained.objective;
      c.objective_hard_soft = soft.calcObjective(*soft.createData(), constrained.states);
      c.min_distance_hard = minDistance(hard, constrained.states);
      c.limit_violation_hard = limitViolation(*s.robot, constrained.states);
      c.hard_iterations = constrained.iterations;
      c.hard_success = constrained.success;
      c.hard_status = constrained.status;
    }
    std::ostringstream row;  // the row as cases.csv has it: what rank 0 receives from any rank
    writeCsvRow(row, c);
    return row.str();
  };

  const std::vector<std::string> header = csvFields(kCsvHeader);
  const Progress pace(progress, "eks-ipopt", static_cast<double>(units.size()));  // the ETA of each case's line
  int solved = 0;
  auto record = [&](int i, int rank, const std::string& row) {
    const std::string where = "the row of case " + std::to_string(i) + " from rank " + std::to_string(rank);
    const std::vector<std::string> fields = csvFields(row.substr(0, row.size() - 1));  // without its newline
    if (fields.size() != header.size()) throw std::runtime_error(where + ": " + std::to_string(fields.size()) + " fields");
    const EksIpoptCase c = caseFromFields(fields, header, where);
    progress << "eks-ipopt: case " << i + 1 << "/" << options.cases << (world.ranks > 1 ? " (rank " + std::to_string(rank) + ")" : "")
             << " (t = " << number(c.start_time) << " s): J prior " << number(c.objective_prior, 6) << ", EKS "
             << number(c.objective_eks, 6) << " (" << c.eks_sweeps << " sweeps, " << number(c.time_eks_ms, 4) << " ms), Ipopt from "
             << "the prior " << c.ipopt_iterations << " iterations, " << number(c.time_ipopt_ms, 4) << " ms, " << c.ipopt_status;
    if (c.from_eks.ran)
      progress << ", polish " << number(c.from_eks.objective, 6) << " (" << c.from_eks.iterations << " iterations, "
               << number(c.from_eks.time_ms, 4) << " ms, " << c.from_eks.status << ")";
    progress << ", reference " << number(c.objective_ipopt, 6) << " (from " << c.reference_start << "), gap " << number(c.gap);
    if (c.hard_solved)
      progress << "; hard J " << number(c.objective_hard, 6) << ", d_min " << number(c.min_distance_hard) << " m ("
               << c.hard_iterations << " iterations, " << number(c.time_hard_ms, 4) << " ms, " << c.hard_status << ")";
    progress << pace.eta(++solved) << std::endl;
    summary.cases.push_back(c);
    rows << row << std::flush;
  };
  const WorkDistribution distribution = runWorkUnits(world, units, solveCase, record);
  if (!world.root()) return summary;  // rank 0 has the results
  rows.close();
  for (const auto& entry : done) summary.cases.push_back(entry.second);
  std::sort(summary.cases.begin(), summary.cases.end(), [](const EksIpoptCase& a, const EksIpoptCase& b) { return a.index < b.index; });
  computeStatistics(summary);
  summary.rank_cases = distribution.units;
  summary.rank_busy_seconds = distribution.busy_seconds;
  summary.load_balance = distribution.loadBalance();
  summary.wall_seconds = millisecondsSince(study_started) / 1e3;

  writeCsv(out + "/cases.csv", summary.cases);
  std::ofstream(out + "/summary.json") << summaryJson(summary, options) << "\n";
  writeMarkdown(out + "/summary.md", summary, options);
  return summary;
}

EksIpoptSummary mergeEksIpoptShards(const std::vector<std::string>& folders, const std::string& out) {
  if (folders.empty()) throw InputError("validate merge: name the shard folders to merge");
  EksIpoptSummary summary;
  summary.ranks = 0;  // the shards' ranks added up
  summary.load_balance = std::numeric_limits<double>::quiet_NaN();  // of one world only
  nlohmann::ordered_json identity;
  std::map<int, std::string> found;  // case -> the folder it came from
  std::vector<std::pair<std::string, std::pair<int, int>>> shards;  // folder, (K, N)
  for (const std::string& folder : folders) {
    const nlohmann::ordered_json study = readJsonFile(folder + "/study.json");
    if (!study.is_object() || !study.contains("identity") || !study["identity"].is_object() ||
        study["identity"].value("study", "") != "eks-ipopt" || !study.contains("shard") || !study["shard"].is_object())
      throw InputError("validate merge: '" + folder + "/study.json' is not of an eks-ipopt study");
    shards.push_back({folder, {study["shard"].value("index", 0), std::max(1, study["shard"].value("count", 1))}});
    if (identity.is_null()) {
      identity = study["identity"];
      summary.scenario = study.value("scenario", "");
      summary.horizon_steps = study.value("horizon_steps", 0);
    } else if (study["identity"] != identity) {
      throw InputError("validate merge: '" + folder + "' is of another study than '" + folders.front() + "' (study.json: " +
                       study["identity"].dump() + " against " + identity.dump() + ")");
    }
    const std::string summary_file = folder + "/summary.json";
    if (std::filesystem::exists(summary_file)) {
      const nlohmann::ordered_json shard_summary = readJsonFile(summary_file);
      summary.threads = shard_summary.value("threads", summary.threads);
      summary.wall_seconds += shard_summary.value("wall_seconds", 0.0);
      summary.ranks += shard_summary.value("ranks", 1);
    } else {
      summary.ranks += 1;  // a shard that died before its summary
    }
    for (const EksIpoptCase& c : readCasesCsv(folder + "/cases.csv", true)) {
      if (found.count(c.index))
        throw InputError("validate merge: case " + std::to_string(c.index) + " is in both '" + found[c.index] + "' and '" + folder + "'");
      found[c.index] = folder;
      summary.cases.push_back(c);
    }
  }
  EksIpoptOptions options;  // the study's, for the reports
  try {
    options.cases = identity.at("cases").get<int>();
    options.seed = identity.at("seed").get<unsigned>();
    options.object = identity.at("object").get<std::string>();
    options.perturbation = identity.at("perturbation_m").get<double>();
    options.ipopt_max_iterations = identity.at("ipopt_max_iterations").get<int>();
    options.hard_max_iterations = identity.at("hard_max_iterations").get<int>();
    options.polish = identity.at("polish").get<bool>();
    options.only_cases = identity.at("only_cases").get<std::vector<int>>();
    summary.hessian = identity.at("ipopt_hessian").get<std::string>();
  } catch (const nlohmann::json::exception& error) {
    throw InputError("validate merge: '" + folders.front() + "/study.json': " + error.what());
  }
  std::vector<int> missing;
  for (int i = 0; i < options.cases; ++i)
    if ((options.only_cases.empty() || std::find(options.only_cases.begin(), options.only_cases.end(), i) != options.only_cases.end()) &&
        !found.count(i))
      missing.push_back(i);
  if (!missing.empty()) {  // each with the shard that should have solved it
    std::string list;
    for (const int i : missing) {
      std::string where = "no folder of its shard";
      for (const auto& [folder, shard] : shards)
        if (i % shard.second == shard.first) where = "shard " + std::to_string(shard.first) + "/" + std::to_string(shard.second) +
                                                     ": rerun it with --resume " + folder;
      list += (list.empty() ? "" : "; ") + std::to_string(i) + " (" + where + ")";
    }
    throw InputError("validate merge: " + std::to_string(missing.size()) + " case(s) missing: " + list);
  }
  std::sort(summary.cases.begin(), summary.cases.end(), [](const EksIpoptCase& a, const EksIpoptCase& b) { return a.index < b.index; });
  computeStatistics(summary);
  summary.out = out;
  std::filesystem::create_directories(out);
  writeCsv(out + "/cases.csv", summary.cases);
  std::ofstream(out + "/summary.json") << summaryJson(summary, options) << "\n";
  writeMarkdown(out + "/summary.md", summary, options);
  nlohmann::ordered_json study;
  study["identity"] = identity;
  study["shard"] = {{"index", 0}, {"count", 1}};
  study["scenario"] = summary.scenario;
  study["horizon_steps"] = summary.horizon_steps;
  study["merged_from"] = folders;
  std::ofstream(out + "/study.json") << study.dump(2) << "\n";
  return summary;
}

void computeStatistics(EksIpoptSummary& summary) {
  std::vector<double> gaps, polish_gaps, eks_ms, ipopt_ms, hard_ms, speedups, iterations, optimality_eks, optimality_ipopt;
  summary.reference_converged = summary.tiny_references = summary.eks_not_local_optimum = 0;
  summary.ipopt_failures = summary.polish_failures = summary.hard_failures = summary.hard_converged = 0;
  summary.eks_infeasible_where_ipopt_feasible = 0;
  summary.failures.clear();
  for (const EksIpoptCase& c : summary.cases) {
    eks_ms.push_back(c.time_eks_ms);
    auto fail = [&](const char* solve, const std::string& status, int count) { summary.failures.push_back({c.index, solve, status, count}); };
    if (c.from_prior.ran && !c.from_prior.converged) ++summary.ipopt_failures, fail("ipopt from prior", c.from_prior.status, c.from_prior.iterations);
    if (c.from_eks.ran && !c.from_eks.converged) ++summary.polish_failures, fail("ipopt from eks", c.from_eks.status, c.from_eks.iterations);
    if (c.from_prior.converged) {
      ipopt_ms.push_back(c.from_prior.time_ms);
      iterations.push_back(c.from_prior.iterations);
      speedups.push_back(c.from_prior.time_ms / c.time_eks_ms);
    }
    if (c.reference_converged) {
      ++summary.reference_converged;
      summary.tiny_references += c.gap_absolute;
      gaps.push_back(c.gap);
      optimality_eks.push_back(c.optimality_eks);
      optimality_ipopt.push_back(c.optimality_ipopt);
    }
    if (c.from_eks.converged) {
      polish_gaps.push_back(c.polish_gap);
      summary.eks_not_local_optimum += c.polish_gap > kLocalOptimumTolerance;
    }
    if (!c.hard_solved) continue;
    if (!c.hard_success) {
      ++summary.hard_failures;
      fail("hard", c.hard_status, c.hard_iterations);
      continue;
    }
    ++summary.hard_converged;
    hard_ms.push_back(c.time_hard_ms);
    const bool eks_feasible = c.min_distance_eks >= -kFeasibilityTolerance && c.limit_violation_eks <= kFeasibilityTolerance;
    const bool hard_feasible = c.min_distance_hard >= -kFeasibilityTolerance && c.limit_violation_hard <= kFeasibilityTolerance;
    summary.eks_infeasible_where_ipopt_feasible += !eks_feasible && hard_feasible;
  }
  auto highest = [](const std::vector<double>& v) { return v.empty() ? kNaN : *std::max_element(v.begin(), v.end()); };
  auto lowest = [](const std::vector<double>& v) { return v.empty() ? kNaN : *std::min_element(v.begin(), v.end()); };
  summary.median_gap = percentile(gaps, 0.5);
  summary.p90_gap = percentile(gaps, 0.9);
  summary.max_gap = highest(gaps);
  summary.min_gap = lowest(gaps);
  summary.median_polish_gap = percentile(polish_gaps, 0.5);
  summary.p90_polish_gap = percentile(polish_gaps, 0.9);
  summary.max_polish_gap = highest(polish_gaps);
  summary.median_optimality_eks = percentile(optimality_eks, 0.5);
  summary.median_optimality_ipopt = percentile(optimality_ipopt, 0.5);
  summary.median_time_eks_ms = percentile(eks_ms, 0.5);
  summary.median_time_ipopt_ms = percentile(ipopt_ms, 0.5);
  summary.median_time_hard_ms = percentile(hard_ms, 0.5);
  summary.median_speedup = percentile(speedups, 0.5);
  summary.median_ipopt_iterations = percentile(iterations, 0.5);
}

std::string summaryJson(const EksIpoptSummary& s, const EksIpoptOptions& options) {
  // NaN (a statistic over no case) is written as null.
  nlohmann::ordered_json j;
  j["cases"] = s.cases.size();
  j["reference_converged"] = s.reference_converged;
  j["ipopt_failures"] = s.ipopt_failures;
  j["median_gap"] = jsonNumberOrNull(s.median_gap);
  j["p90_gap"] = jsonNumberOrNull(s.p90_gap);
  j["max_gap"] = jsonNumberOrNull(s.max_gap);
  j["min_gap"] = jsonNumberOrNull(s.min_gap);
  j["median_polish_gap"] = jsonNumberOrNull(s.median_polish_gap);
  j["p90_polish_gap"] = jsonNumberOrNull(s.p90_polish_gap);
  j["max_polish_gap"] = jsonNumberOrNull(s.max_polish_gap);
  j["eks_not_local_optimum"] = s.eks_not_local_optimum;
  j["median_optimality_eks"] = jsonNumberOrNull(s.median_optimality_eks);
  j["median_optimality_ipopt"] = jsonNumberOrNull(s.median_optimality_ipopt);
  j["median_time_eks_ms"] = jsonNumberOrNull(s.median_time_eks_ms);
  j["median_time_ipopt_ms"] = jsonNumberOrNull(s.median_time_ipopt_ms);
  j["median_speedup"] = jsonNumberOrNull(s.median_speedup);
  j["median_ipopt_iterations"] = jsonNumberOrNull(s.median_ipopt_iterations);
  j["eks_infeasible_where_ipopt_feasible"] = s.eks_infeasible_where_ipopt_feasible;
  j["threads"] = s.threads;  // of each rank
  j["ranks"] = s.ranks;
  j["rank_cases"] = s.rank_cases;
  nlohmann::ordered_json busy = nlohmann::ordered_json::array();
  for (const double seconds : s.rank_busy_seconds) busy.push_back(jsonNumberOrNull(seconds));
  j["rank_busy_seconds"] = busy;
  j["load_balance"] = jsonNumberOrNull(s.load_balance);
  j["ipopt_hessian"] = s.hessian;
  j["tiny_references"] = s.tiny_references;
  j["polish_failures"] = s.polish_failures;
  j["hard_converged"] = s.hard_converged;
  j["hard_failures"] = s.hard_failures;
  j["median_time_hard_ms"] = jsonNumberOrNull(s.median_time_hard_ms);
  nlohmann::ordered_json failures = nlohmann::ordered_json::array();
  for (const EksIpoptFailure& f : s.failures)
    failures.push_back({{"case", f.index}, {"solve", f.solve}, {"status", f.status}, {"iterations", f.iterations}});
  j["failures"] = failures;
  j["scenario"] = s.scenario;
  j["seed"] = options.seed;
  j["horizon_steps"] = s.horizon_steps;
  j["object"] = options.object;
  j["perturbation_m"] = options.perturbation;
  j["ipopt_max_iterations"] = options.ipopt_max_iterations;
  j["hard_max_iterations"] = options.hard_max_iterations;
  if (!options.only_cases.empty()) j["only_cases"] = options.only_cases;  // of the sampled cases (`cases` counts the solved ones)
  j["wall_seconds"] = s.wall_seconds;
  return j.dump(2);
}

}  // namespace rhomp::validation
