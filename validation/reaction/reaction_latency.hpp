#pragma once
/// @file
/// The reaction latency of the interruptible receding horizon on the wall clock, over many
/// disturbance onsets at random phases (`rhomp validate reaction`; paper sec. IV-A and V: the
/// kinematic prediction of T_s steps takes about 20 ms, so it starts k = 2 steps ahead and the
/// system reacts 50 ms after the risk is detected).
///
/// Trial i: every waypoint of the scenario's human-hand path after the first (and every tracker
/// dropout) is shifted later by a seeded uniform offset in [0, T_s dt), so that the hand's first
/// approach, and with it the first disturbance, falls at a random phase of the block grid and of
/// the control tick. A reactive run on the kinematic plant and the simulated clock (fast,
/// deterministic) says when that disturbance will be detected; the trial is then the rho run on
/// the dynamic plant, paced on the wall clock, until that time plus a margin (capped at the
/// scenario's duration). Recorded per trial: the detection time of the first disturbance, its
/// phase within the executing block, the lead k, the measured latency (detection to the first
/// reacting command), the computation of that command, the reaction skill and the steps that
/// overran their deadline.
///
/// On time. A latency is only a wall-clock latency if the loop was paced when the disturbance
/// came: while it is late (after a wait for the worker, or when the machine is busy) it runs steps
/// back to back and the "latency" is one step's computation. A trial counts as on time when all its overrun steps can lie before the
/// detection (overruns <= detected step; late steps come first, as a catch-up, in these runs);
/// the statistics are over the on-time trials, with those over all trials beside.
///
/// Outputs in `out`: trials.csv (one row per trial), summary.json, summary.md, and each trial's
/// run folder runs/NN (run.csv, summary.json).

#include <ostream>
#include <string>
#include <vector>

namespace rhomp::validation {

struct ReactionOptions {
  std::string scenario;
  int trials = 20;
  unsigned seed = 1;
  std::string out;      ///< default results/<scenario name>/reaction
  double margin = 1.0;  ///< [s] the run goes on this long after the expected detection
  /// A competing process during each measured run (common/competing_load.hpp): none, busy, alloc.
  std::string load = "none";
  /// Throws InputError for trials <= 0 or a margin that is not a positive time.
  void validate() const;
};

struct ReactionTrial {
  int index = 0;
  double offset_s = 0.0;      ///< the hand path's shift [s], in [0, T_s dt)
  double tick_phase = 0.0;    ///< offset_s modulo dt, as a fraction of dt
  double expected_detection_s = -1.0;  ///< from the reactive pre-run; -1: no disturbance there
  double duration_s = 0.0;    ///< of the rho run (0: not run)
  bool detected = false;      ///< the rho run detected a disturbance
  double t_risk_s = -1.0;     ///< when (the first one)
  int detected_step = -1;
  double block_start_s = -1.0;  ///< start of the block executing at the detection
  int phase_steps = -1;         ///< detected_step - the block's start step, in [0, T_s)
  int lead_steps = -1;          ///< k: the reacting block starts k steps after the detection
  double latency_ms = -1.0;     ///< measured, -1 if no reacting step within the run
  double compute_ms = -1.0;     ///< the reaction's first command
  std::string reaction = "none";  ///< the reaction skill that answered ("none": none within the run)
  int realtime_overruns = 0;    ///< steps of the run that ended after their deadline
  double realtime_max_lateness_ms = 0.0;
  bool on_time = false;         ///< a latency, and realtime_overruns <= detected_step (header)
  double wall_s = 0.0;          ///< wall time of the trial (both runs)
};

struct ReactionSummary {
  std::string scenario;
  double dt = 0.0;
  std::string out;  ///< the folder the outputs are in
  int block_steps = 0;
  std::vector<ReactionTrial> trials;
  int with_latency = 0;          ///< trials with a measured latency
  int on_time = 0;               ///< of those, on time at the detection (header)
  int without_disturbance = 0;   ///< trials whose rho run detected no disturbance
  int without_reacting_step = 0; ///< detected, but the reacting block did not start within the run
  /// Over the on-time trials (NaN if none).
  double median_latency_ms = 0, p90_latency_ms = 0, max_latency_ms = 0, min_latency_ms = 0;
  double median_compute_ms = 0, max_compute_ms = 0;
  /// Over all trials with a latency.
  double all_median_latency_ms = 0, all_p90_latency_ms = 0, all_max_latency_ms = 0, all_min_latency_ms = 0;
  double all_median_compute_ms = 0, all_max_compute_ms = 0;
  std::string load = "none";  ///< the competing process of the measured runs
  double load_average_start = -1, load_average_end = -1;  ///< 1-minute load (/proc/loadavg), -1 if unknown
  int min_lead_steps = 0, max_lead_steps = 0;
  int min_phase_steps = 0, max_phase_steps = 0;
  int trials_with_overruns = 0;
  double wall_s = 0.0;
};

/// Runs the trials (a progress line per trial on `progress`) and writes the outputs.
/// Throws InputError for bad options, a scenario that cannot be loaded, or one without a human
/// hand whose path has at least two waypoints.
ReactionSummary runReactionValidation(const ReactionOptions& options, std::ostream& progress);

/// summary.json's content (keys: trials, median_latency_ms, p90_latency_ms, max_latency_ms,
/// median_compute_ms, max_compute_ms, without_disturbance, and more).
std::string reactionSummaryJson(const ReactionSummary& summary, const ReactionOptions& options);

}  // namespace rhomp::validation
