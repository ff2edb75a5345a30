#pragma once
/// @file
/// The paper's claims in numbers (`rhomp validate claims`): the MP layer alone (`--mode
/// reactive`) against the interruptible receding horizon (`--mode rho`) on the same scenario,
/// both on the dynamic plant and the simulated clock (deterministic but for the reactive mode's
/// reaction latency, which is the measured computation of the detecting step).
///
/// The four properties of the paper's sec. VI, and the rows that show them:
///  1. continuous optimization without interruption: optimized fraction of the executed steps;
///  2. a future horizon adapts the movement better than the reactive MPs: penetration steps,
///     minimum distance (collision avoidance), minimum joint-limit margin (joint-limit avoidance);
///  3. the full movement of any sequential or parallel MP activation is optimized: task success
///     (cup grasped, released, place error < 2 cm) and smoothness (max joint velocity change over
///     all steps and at block joins);
///  4. interruptible for quick reactions: latency per disturbance and the reaction skill.
/// Each row says which mode is better (or "same"), whatever the numbers are.
///
/// Outputs of a comparison in its folder: claims.json, claims.md (the table), and the runs'
/// folders reactive/ and rho/ (run.csv, summary.json). A study of several scenarios or seeds
/// (`rhomp validate claims A.yaml B.yaml --seeds N`, also under `mpirun`: a comparison is a work
/// unit) has a folder per comparison, <scenario name> or <scenario name>-seed-<seed>, and their
/// overview in its own claims.json and claims.md: per comparison the rows each mode wins, per
/// quantity how many comparisons each mode wins, and the rank that ran each. Such a study is a
/// folder study (distributed/folder_units.hpp): study.json, --shard K/N, --resume, merge.

#include <ostream>
#include <string>
#include <vector>

#include "claims/claims_options.hpp"
#include "distributed/folder_units.hpp"
#include "run/closed_loop_run.hpp"

namespace rhomp::validation {

/// One run of the comparison.
struct ClaimsRun {
  run::RunSummary summary;
  std::string closest_pair = "none";  ///< the pair at the minimum distance (run.csv's closest_pair)
  double closest_t = -1.0;            ///< and when [s]
  double max_join_gap_rad = -1.0;     ///< rho: max |q| jump where a block took over; -1 without blocks
  bool task_success = false;          ///< grasped, released and placed within kPlaceTolerance
  double wall_s = 0.0;
};

struct ClaimsRow {
  std::string property;  ///< which of the four properties (or "context")
  std::string quantity;
  std::string reactive, rho;
  std::string paper;     ///< what the paper claims
  std::string better;    ///< "rho", "reactive", "same" or "n/a"
};

struct ClaimsResult {
  std::string scenario, file;
  unsigned seed = 0;  ///< of the hand tracker (human_hand.seed)
  std::string out;  ///< the folder the outputs are in
  double duration_s = 0.0;
  ClaimsRun reactive, rho;
  std::vector<ClaimsRow> rows;
};

constexpr double kPlaceTolerance = 0.02;  ///< [m] task success: the cup within 2 cm of the target

/// One comparison: both modes of `scenario_file` with its hand tracker seeded human_hand.seed +
/// `seed_offset` (a progress line per run on `progress`), its outputs written into `out`.
/// Under MPI the EKS gets this rank's share of the cores (threadsPerRank).
ClaimsResult runClaims(const std::string& scenario_file, int seed_offset, const ClaimsOptions& options, const std::string& out,
                       std::ostream& progress);

/// What `rhomp validate claims` did: units are its comparisons; one (without --shard, --resume):
/// `out` is that comparison's folder, `json` its claims.json.
using ClaimsStudy = FolderStudyReport;

/// Every comparison of `options` (scenarios x seeds), dealt to the study's processes; with
/// several, their overview. InputError for a scenario that cannot be loaded, two scenarios of
/// one name, or seeds > 1 for a scenario without a human hand.
ClaimsStudy runClaimsStudy(const ClaimsOptions& options, std::ostream& progress);

/// Joins the shard folders of one claims study (--shard K/N) into `out`: the comparisons'
/// folders and their overview (InputError as for any merge: another study, a comparison twice,
/// missing ones).
ClaimsStudy mergeClaimsShards(const std::vector<std::string>& folders, const std::string& out);
/// The table of the two runs of `result` (its rows are these). Disturbances are paired by their
/// detection time (within 1 s: the same reach), not by their order: a reach detected again
/// after its reaction ended has its own row.
std::vector<ClaimsRow> claimsRows(const ClaimsResult& result);

/// claims.json's content: the scenario, both runs' figures and the rows of the table.
std::string claimsJson(const ClaimsResult& result);

}  // namespace rhomp::validation
