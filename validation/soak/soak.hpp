#pragma once
/// @file
/// The soak run (`rhomp validate soak`): the full system (rho, dynamic plant, simulated clock)
/// for an hour or more of the scenario's task repeated, with a randomized human, looking for
/// what only a long run shows: NaNs, leaks, crashes, reaches that go unanswered, slow blocks.
///
/// Episodes of the scenario's duration follow each other; each starts the task again from the
/// scenario's initial state (the cup back on its start pose, the robot in its initial pose, a
/// fresh controller and plant), in one process, so that memory and threads are those of one
/// long run. The human of episode e (seeded by (seed, e), the same episodes for the same seed):
///  - reaches at random times (gaps of 1.5 .. 8 s) from random directions on the far side of the
///    protected object, at random speeds (0.25 .. 1.0 m/s), stopping 0 .. 0.35 m from it and
///    holding 0.3 .. 2.5 s before withdrawing;
///  - tracked with the scenario's noise, with dropouts (no sample, 0.05 .. 0.5 s, one every
///    ~8 s) and NaN bursts (NaN samples, 0.05 .. 0.3 s, one every ~15 s);
///  - and the scene's object named `obstacle`, where there is one, jumps by up to 5 cm every 8 ..
///    20 s.
/// A reach is in the risk zone when the true hand comes within 0.3 m of the protected object; it
/// is answered when a reaction skill is active while it lasts (or within the disturbance's
/// release time after it).
///
/// Outputs in `out`: minutes.csv (one row per simulated minute), reaches.csv (every reach),
/// summary.json and summary.md.

#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "distributed/folder_units.hpp"

namespace rhomp::validation {

struct SoakOptions {
  std::string scenario;
  double duration = 3600.0;  ///< [s] simulated
  unsigned seed = 1;
  /// One seed: its folder (default results/<scenario name>/soak). Several: the study's folder
  /// (default results/<scenario name>/soak-seeds), a folder seed-<seed> per seed and their overview.
  std::string out;
  /// Soaks of seeds seed, seed + 1, ..., seed + seeds - 1, each one long run in one process (a
  /// work unit, dealt to the ranks under `mpirun`); the soak of seed s is the same wherever it runs.
  int seeds = 1;
  int shard_index = 0, shard_count = 1;  ///< --shard K/N: the seeds i with i % N == K (no overview)
  std::string resume;                    ///< --resume DIR: a study's folder, its finished seeds kept
};

/// Block optimization times [ms] of a stretch: 50th, 99th percentile and max (0 without blocks).
struct BlockTimes {
  int blocks = 0;
  double p50 = 0.0, p99 = 0.0, max = 0.0;
};

struct SoakMinute {
  int minute = 0;
  int steps = 0;
  int episodes = 0;  ///< episodes that started in it
  int reaches_in_risk_zone = 0, reactions_answered = 0;  ///< of the reaches that started in it
  int disturbances = 0;                                  ///< detected (onsets)
  int penetration_steps = 0;
  double min_distance_m = 0.0;
  int nan_values = 0;
  BlockTimes block_time;
  double rss_mb = 0.0;  ///< resident memory at its end
};

struct SoakReach {
  int episode = 0;
  double t_start = 0.0;          ///< episode time [s]
  double closest_m = 0.0;        ///< closest the true hand came to the protected object
  bool in_risk_zone = false;     ///< closest_m < 0.3
  bool answered = false;         ///< a reaction skill was active while it lasted
};

struct SoakResult {
  std::string out;
  double duration_s = 0.0, wall_s = 0.0;
  int steps = 0, episodes = 0, plant_divergences = 0;
  /// Episodes that ran their whole duration, and of them those that placed the cup within 2 cm.
  int episodes_completed = 0, tasks_succeeded = 0;
  int nan_values = 0;  ///< non-finite values in the commands, the measured joints and the risk
  int reaches = 0, reaches_in_risk_zone = 0, reactions_answered = 0, disturbances = 0;
  int penetration_steps = 0;
  double min_distance_m = 0.0;
  std::map<std::string, int> penetration_pairs;  ///< the penetrating pair of each penetration step, counted
  double rss_after_first_minute_mb = 0.0, rss_end_mb = 0.0, rss_growth_mb = 0.0;
  BlockTimes block_time;
  std::vector<SoakMinute> minutes;
  std::vector<SoakReach> reach_list;
  std::vector<std::string> divergences;  ///< the plant's messages (the episode ended there)
};

/// Runs the soak of options.seed into options.out; progress lines on `progress`. Throws
/// InputError for a scenario without a human hand or a protected object, or a duration below one
/// step. Under MPI the EKS gets this rank's share of the cores (threadsPerRank).
SoakResult runSoak(const SoakOptions& options, std::ostream& progress);

/// What `rhomp validate soak` did: units are its seeds; one (without --shard, --resume): `out`
/// is that soak's folder, `json` its summary.json.
using SoakStudy = FolderStudyReport;

/// The soaks of every seed of `options`, dealt to the study's processes; with several seeds,
/// their overview (summary.json, summary.md: the totals, the worst figures and a row per seed
/// with the rank that ran it); a folder study (distributed/folder_units.hpp: study.json,
/// --shard K/N, --resume, merge). InputError as runSoak, or for seeds < 1 or a bad shard.
SoakStudy runSoakStudy(const SoakOptions& options, std::ostream& progress);

/// Joins the shard folders of one soak study (--shard K/N) into `out`: the seeds' folders and
/// their overview (InputError as for any merge).
SoakStudy mergeSoakShards(const std::vector<std::string>& folders, const std::string& out);

/// summary.json's content.
std::string soakJson(const SoakResult& result);

}  // namespace rhomp::validation
