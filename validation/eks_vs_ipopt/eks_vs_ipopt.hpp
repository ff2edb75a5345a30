#pragma once
/// @file
/// EKS against Ipopt on sampled horizon problems of a scenario (`rhomp validate eks-ipopt`).
/// Case i starts at step floor((i + 1/2) K / N) of the scenario's kinematic run (K steps over its
/// duration, risk 0), with one environment object moved by a seeded Gaussian offset (sigma per
/// axis); the prior is the kinematic prediction of T_h steps from there. Each case is solved from
/// the prior by
///  - the EKS with the scenario's optimizer settings,
///  - Ipopt on the same (soft) problem, tolerance 1e-8: the ground truth, gap = (J_EKS - J_Ipopt) / |J_Ipopt|,
///  - Ipopt on the hard-constraint form (distances >= 0, joint limits, x_0 fixed; no cost terms),
///    reported beside.
/// Outputs in `out`: cases.csv (one row per case), summary.json, summary.md.

#include <ostream>
#include <string>
#include <vector>

namespace rhomp::validation {

struct EksIpoptOptions {
  std::string scenario;
  int cases = 20;
  unsigned seed = 1;
  std::string out;               ///< default results/<scenario name>/eks-ipopt
  std::string object = "obstacle";  ///< the environment object that is moved
  double perturbation = 0.02;    ///< [m] standard deviation per axis of its offset
  int horizon_steps = 0;         ///< 0: the scenario's T_h
  int ipopt_max_iterations = 500;  ///< of the soft (ground-truth) solve
  int hard_max_iterations = 200; ///< 0: no hard-constraint solve
  /// Throws InputError for cases <= 0, a negative perturbation, horizon_steps == 1 or < 0, or
  /// iteration limits below 1 (soft) or 0 (hard).
  void validate() const;
};

struct EksIpoptCase {
  int index = 0;
  int start_step = 0;
  double start_time = 0.0;       ///< [s]
  double offset[3] = {0, 0, 0};  ///< [m] of the moved object
  double objective_prior = 0, objective_eks = 0, objective_ipopt = 0, gap = 0;
  double min_distance_prior = 0, min_distance_eks = 0, min_distance_ipopt = 0;  ///< [m], t >= 1
  double limit_violation_eks = 0, limit_violation_ipopt = 0;  ///< [rad] max joint-limit excess
  int eks_sweeps = 0, ipopt_iterations = 0;
  bool eks_converged = false, ipopt_success = false;
  std::string ipopt_status;
  double time_eks_ms = 0, time_ipopt_ms = 0;
  bool hard_solved = false;      ///< false: skipped (hard_max_iterations = 0)
  double objective_hard = 0, min_distance_hard = 0, limit_violation_hard = 0, time_hard_ms = 0;
  int hard_iterations = 0;
  bool hard_success = false;
  std::string hard_status;
};

struct EksIpoptSummary {
  std::string scenario;
  int horizon_steps = 0;
  std::string out;  ///< the folder the outputs are in
  std::vector<EksIpoptCase> cases;
  double median_gap = 0, p90_gap = 0, max_gap = 0, min_gap = 0;
  double median_time_eks_ms = 0, median_time_ipopt_ms = 0, median_time_hard_ms = 0;
  double median_speedup = 0;     ///< median over cases of time_ipopt / time_eks
  /// EKS trajectory penetrating (d < -1e-6 m) or beyond a joint limit (> 1e-6 rad) where the
  /// hard Ipopt trajectory is neither.
  int eks_infeasible_where_ipopt_feasible = 0;
  int ipopt_failures = 0, hard_failures = 0;
};

/// Runs the cases (a progress line per case on `progress`) and writes the outputs.
EksIpoptSummary runEksIpoptValidation(const EksIpoptOptions& options, std::ostream& progress);

/// The summary as JSON text (keys: cases, median_gap, p90_gap, max_gap, median_time_eks_ms,
/// median_time_ipopt_ms, median_speedup, eks_infeasible_where_ipopt_feasible, and more).
std::string summaryJson(const EksIpoptSummary& summary, const EksIpoptOptions& options);

}  // namespace rhomp::validation
