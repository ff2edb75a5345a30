#pragma once
/// @file
/// EKS against Ipopt on sampled horizon problems of a scenario (`rhomp validate eks-ipopt`).
/// The cases are dealt in turn to the streams (scenario, source), the scenario and then
/// `more_scenarios`, each with every source: "kinematic", the MP layer's open-loop run with risk
/// 0; "reactive" and "rho", the closed-loop runs of `rhomp run` in that mode on the kinematic
/// plant, with the human hand and its risk (their outputs in out/runs/<scenario>-<mode>). The
/// j-th of a stream's n cases starts at step floor((j + 1/2) K / n) of its run (K steps over the
/// duration), with the state and the risk the run had there, and with one environment object
/// moved by a seeded Gaussian offset (sigma per axis); the prior is the kinematic prediction of
/// T_h steps from there with that risk. Runs repeat bit for bit, so a seed gives the same cases.
/// Each case is solved
///  - by the EKS from the prior, with the scenario's optimizer settings;
///  - by Ipopt on the same (soft) problem, tolerance 1e-8, from the prior and, to certify the
///    EKS, from the EKS's solution (the polish). A solve is converged if Ipopt reports
///    Solve_Succeeded or Solved_To_Acceptable_Level (kept apart with its KKT error). The
///    reference J of a case is the lowest converged J over the two starts (the case records
///    which won); gap = (J_EKS - J_ref) / |J_ref| (absolute, and marked, where |J_ref| < 1e-6).
///    polish gap = (J_EKS - J_polish) / |J_polish|: above 1e-4 the EKS did not stop at a local
///    optimum. A negative gap: the EKS found a lower J than any converged Ipopt start (another
///    local optimum);
///  - by Ipopt on the hard-constraint form (distances >= 0, joint limits, x_0 fixed; no cost
///    terms for them) from the prior, reported beside.
/// Statistics are over the cases with a converged reference only; the others are listed with
/// their status. Both solvers run on the same threads, timed by their solve calls alone.
/// Outputs in `out`: cases.csv (one row per case), summary.json, summary.md.
/// Under `mpirun -np N` the cases are dealt to the ranks as they ask (distributed/work_units.hpp);
/// the rows are those of one process but for the rank column and the times.

#include <ostream>
#include <string>
#include <vector>

#include "ipopt/ipopt_solver.hpp"

namespace rhomp::validation {

struct EksIpoptOptions {
  std::string scenario;
  std::vector<std::string> more_scenarios;  ///< sampled as well (e.g. another scene of the task)
  /// Runs the start states are taken from: "kinematic", "reactive", "rho" (each once).
  std::vector<std::string> sources = {"kinematic"};
  int cases = 20;
  unsigned seed = 1;
  std::string out;               ///< default results/<scenario name>/eks-ipopt
  std::string object = "obstacle";  ///< the environment object that is moved
  double perturbation = 0.02;    ///< [m] standard deviation per axis of its offset
  int horizon_steps = 0;         ///< 0: the scenario's T_h
  int ipopt_max_iterations = 3000;  ///< of the soft solves (Ipopt's default)
  int hard_max_iterations = 3000;   ///< 0: no hard-constraint solve
  /// Of the soft solves. The exact Hessian by default: a reference must converge, and
  /// Gauss-Newton creeps where residuals stay large at the optimum (3 of 3 short candy horizons
  /// of the tests converged with it, 2 of 3 with Gauss-Newton in 3000 iterations); it costs n
  /// linearizations per step and Hessian (~7x a Gauss-Newton iteration at T_h = 80), and where
  /// both converge Gauss-Newton can need fewer iterations (case 0 of seed 1: 59 against 145).
  /// Convexified (the negative curvature dropped) converged on the 4 problems of bench_optimizer
  /// as the exact one did, in 375.5 iterations on average against 102.
  ipopt::HessianMode hessian = ipopt::HessianMode::Exact;
  bool polish = true;            ///< also start Ipopt from the EKS's solution
  int threads = 0;               ///< of both solvers, the caller's included (0: one per core)
  int eks_max_sweeps = 0;        ///< 0: the scenario's sweep budget
  /// Cases (0-based, below `cases`) to solve; empty: all. The others are sampled and skipped, so
  /// that case k is the same problem as in the study of all `cases` from the same seed.
  std::vector<int> only_cases;
  /// --shard K/N: solve the cases i with i % N == K (and in only_cases), into their own folder
  /// (default results/<scenario name>/eks-ipopt-shard-K-of-N); mergeEksIpoptShards joins them.
  int shard_index = 0, shard_count = 1;
  /// A folder of an unfinished study of the same options (its study.json): its cases.csv rows are
  /// kept (a row cut short is dropped) and the study solves the rest there.
  std::string resume;
  /// Throws InputError for cases <= 0, a negative perturbation, horizon_steps == 1 or < 0,
  /// iteration limits below 1 (soft) or 0 (hard), negative threads or sweeps, no source, a
  /// source that is not one of the three (or named twice), or an only_cases entry outside 0 .. cases - 1.
  void validate() const;
};

/// One Ipopt solve of a case.
struct IpoptSolve {
  bool ran = false;
  bool converged = false;        ///< solved, or solved to the acceptable level
  std::string status;
  double objective = 0.0;
  int iterations = 0;
  double kkt_error = 0.0;        ///< Ipopt's scaled KKT error at its last iterate
  double time_ms = 0.0;          ///< IpoptResult::solve_seconds
};

struct EksIpoptCase {
  int index = 0;
  int rank = 0;                      ///< the MPI rank that solved it (0 without MPI)
  std::string scenario;              ///< its name (the scenario file's `name`)
  std::string source = "kinematic";  ///< the run the start state was taken from
  int start_step = 0;
  double risk = 0.0;                 ///< the risk of eq. 12 at the start (the prior's)
  double start_time = 0.0;       ///< [s]
  double offset[3] = {0, 0, 0};  ///< [m] of the moved object
  double objective_prior = 0, objective_eks = 0;
  /// The reference J (NaN without a converged reference) and where it came from: "prior",
  /// "eks" (the polish) or "none".
  double objective_ipopt = 0;
  std::string reference_start = "none";
  bool reference_converged = false;
  double gap = 0;                ///< NaN without a converged reference
  bool gap_absolute = false;     ///< |J_ref| < 1e-6: gap is J_EKS - J_ref
  double polish_gap = 0;         ///< NaN unless the polish converged
  /// First-order optimality on one measure for both: Ipopt's gradient scaling of the prior
  /// (min(1, 100 / |g(prior)|_inf)) times |x - P(x - g(x))|_inf, P the projection on the
  /// state domain (the activations' bounds honoured; x_0 is fixed).
  double optimality_eks = 0, optimality_ipopt = 0;
  double min_distance_prior = 0, min_distance_eks = 0, min_distance_ipopt = 0;  ///< [m], t >= 1
  double limit_violation_eks = 0, limit_violation_ipopt = 0;  ///< [rad] max joint-limit excess
  /// (t, pair) within the collision margin whose distance is not twice differentiable
  /// (HorizonProblem::countNonsmoothPairs), summed over t, at the EKS's solution and at the
  /// reference's (or, where it failed, at the iterate Ipopt returned from the prior): the kinks
  /// of f where a solve sits on one.
  int nonsmooth_pair_steps_eks = 0, nonsmooth_pair_steps_ipopt = 0;
  int eks_sweeps = 0;
  bool eks_converged = false;
  double time_eks_ms = 0;
  IpoptSolve from_prior, from_eks;  ///< Ipopt on the soft problem from the two starts
  // The fields of earlier versions, from the prior start: kept with these meanings.
  int ipopt_iterations = 0;
  bool ipopt_success = false;
  std::string ipopt_status;
  double time_ipopt_ms = 0;
  bool hard_solved = false;      ///< false: skipped (hard_max_iterations = 0)
  /// objective_hard: J of the hard form (no collision and joint-limit costs); objective_hard_soft:
  /// the soft J of that trajectory.
  double objective_hard = 0, objective_hard_soft = 0, min_distance_hard = 0, limit_violation_hard = 0, time_hard_ms = 0;
  int hard_iterations = 0;
  bool hard_success = false;
  std::string hard_status;
};

/// A solve that did not converge, for the failure list.
struct EksIpoptFailure {
  int index = 0;
  std::string solve;   ///< "ipopt from prior", "ipopt from eks", "hard"
  std::string status;
  int iterations = 0;
};

struct EksIpoptSummary {
  std::string scenario;
  int horizon_steps = 0;
  int threads = 0;
  std::string hessian;  ///< of the soft solves
  std::string out;      ///< the folder the outputs are in
  int ranks = 1;        ///< MPI world size (summed over the shards of a merged study)
  bool root = true;     ///< false on MPI ranks > 0: their cases went to rank 0, which wrote the outputs
  /// Per rank of this process's world: the cases it solved now (not those of a resumed folder)
  /// and its busy (solving) wall time; load_balance = max / mean of the busy times.
  std::vector<int> rank_cases;
  std::vector<double> rank_busy_seconds;
  double load_balance = 0;
  std::vector<EksIpoptCase> cases;
  int reference_converged = 0;   ///< cases with a converged reference
  int tiny_references = 0;       ///< of them, |J_ref| < 1e-6 (absolute gap)
  /// Over the cases with a converged reference (NaN if none):
  double median_gap = 0, p90_gap = 0, max_gap = 0, min_gap = 0;
  /// Over the cases whose polish converged; eks_not_local_optimum counts polish gaps > 1e-4.
  double median_polish_gap = 0, p90_polish_gap = 0, max_polish_gap = 0;
  int eks_not_local_optimum = 0;
  double median_optimality_eks = 0, median_optimality_ipopt = 0;
  /// Solve times: the EKS over all cases, Ipopt from the prior over its converged solves; the
  /// speed-up is the median over those of time_ipopt / time_eks.
  double median_time_eks_ms = 0, median_time_ipopt_ms = 0, median_time_hard_ms = 0;
  double median_speedup = 0;
  double median_ipopt_iterations = 0;
  /// EKS trajectory penetrating (d < -1e-6 m) or beyond a joint limit (> 1e-6 rad) where the
  /// hard Ipopt trajectory is neither (over cases whose hard solve converged).
  int eks_infeasible_where_ipopt_feasible = 0;
  int ipopt_failures = 0;        ///< Ipopt from the prior not converged
  int polish_failures = 0, hard_failures = 0, hard_converged = 0;
  std::vector<EksIpoptFailure> failures;
  double wall_seconds = 0;       ///< of the study
};

/// Ipopt on `problem` from `states`; its last states into `solution` if given.
IpoptSolve solveFrom(const ipopt::IpoptSolver& solver, const problem::ChainProblem& problem, const Eigen::MatrixXd& states,
                     Eigen::MatrixXd* solution = nullptr);
/// (value - reference) / |reference|, or value - reference where |reference| < 1e-6 (then
/// `absolute` is set true).
double relativeGap(double value, double reference, bool* absolute = nullptr);

/// Runs the cases (a progress line per case on `progress`, from rank 0) and writes the outputs: study.json
/// (the options that make the study, and the shard) first, then each case's row of cases.csv as
/// it is solved, and at the end cases.csv in case order, summary.json, summary.md.
EksIpoptSummary runEksIpoptValidation(const EksIpoptOptions& options, std::ostream& progress);

/// The rows of a cases.csv (InputError naming the file, line and column of what cannot be read;
/// `drop_cut_last_row`: a last row with too few fields, from a study that died writing it, is left out).
std::vector<EksIpoptCase> readCasesCsv(const std::string& path, bool drop_cut_last_row = false);

/// `rhomp validate merge`: the shard folders of one study (the same study.json identity: the
/// named scenario files' contents (not the files they include, the scene or the URDF), options,
/// seed) joined into `out` as the single-process study writes it
/// (cases.csv in case order, summary.json, summary.md, study.json; wall_seconds the sum of the
/// shards'). InputError if the folders are of different studies, a case is in two of them, or a
/// case is missing (the message names each with the folder of its shard, to --resume).
EksIpoptSummary mergeEksIpoptShards(const std::vector<std::string>& folders, const std::string& out);

/// The statistics and the failure list of `summary` from its cases.
void computeStatistics(EksIpoptSummary& summary);

/// The summary as JSON text (keys: cases, reference_converged, ipopt_failures, median_gap,
/// p90_gap, max_gap, min_gap, median_polish_gap, p90_polish_gap, median_time_eks_ms,
/// median_time_ipopt_ms, median_speedup, eks_infeasible_where_ipopt_feasible, threads, failures,
/// and more).
std::string summaryJson(const EksIpoptSummary& summary, const EksIpoptOptions& options);

}  // namespace rhomp::validation
