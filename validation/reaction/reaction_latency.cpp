#include "reaction/reaction_latency.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/competing_load.hpp"
#include "common/input_error.hpp"
#include "common/json_number.hpp"
#include "common/percentile.hpp"
#include "common/progress.hpp"
#include "common/report_format.hpp"
#include "common/stopwatch.hpp"
#include "run/closed_loop_run.hpp"
#include "scenario/scenario.hpp"
#include "view/replay_page.hpp"

namespace rhomp::validation {
namespace {

std::string twoDigits(int i) {
  std::ostringstream text;
  text << std::setw(2) << std::setfill('0') << i;
  return text.str();
}

void writeCsv(const std::string& path, const std::vector<ReactionTrial>& trials) {
  std::ofstream out(path);
  if (!out) throw InputError("--out: cannot write '" + path + "'");
  out << std::setprecision(10);
  out << "trial,offset_s,tick_phase,expected_detection_s,duration_s,detected,t_risk_s,detected_step,block_start_s,phase_steps,"
         "lead_steps,latency_ms,compute_ms,reaction,realtime_overruns,realtime_max_lateness_ms,on_time,wall_s\n";
  const auto field = [&out](double value, bool present) -> std::ostream& { return present ? out << value : out; };
  for (const ReactionTrial& t : trials) {
    out << t.index << ',' << t.offset_s << ',' << t.tick_phase << ',';
    field(t.expected_detection_s, t.expected_detection_s >= 0) << ',' << t.duration_s << ',' << (t.detected ? 1 : 0) << ',';
    field(t.t_risk_s, t.detected) << ',';
    field(t.detected_step, t.detected) << ',';
    field(t.block_start_s, t.block_start_s >= 0) << ',';
    field(t.phase_steps, t.phase_steps >= 0) << ',';
    field(t.lead_steps, t.lead_steps >= 0) << ',';
    field(t.latency_ms, t.latency_ms >= 0) << ',';
    field(t.compute_ms, t.compute_ms >= 0) << ',' << t.reaction << ',' << t.realtime_overruns << ',' << t.realtime_max_lateness_ms
                                            << ',' << (t.on_time ? 1 : 0) << ',' << t.wall_s << '\n';
  }
}

void writeMarkdown(const std::string& path, const ReactionSummary& s, const ReactionOptions& options) {
  std::ofstream out(path);
  if (!out) throw InputError("--out: cannot write '" + path + "'");
  const double dt_ms = 1000.0 * s.dt;
  out << "# Reaction latency on the wall clock: " << s.scenario << "\n\n"
      << s.trials.size() << " trials (seed " << options.seed << "): the human hand's path after its first waypoint shifted by "
      << "U[0, T_s dt) = U[0, " << number(s.block_steps * s.dt) << " s), so that the first disturbance falls at a random phase "
      << "of the block grid (T_s = " << s.block_steps << " steps) and of the control tick (dt = " << number(dt_ms) << " ms). "
      << "Each trial is `rhomp run --mode rho --plant dynamic --realtime` until the expected detection + " << number(options.margin)
      << " s.\n\n"
      << "Latency: from the detection (inside the detecting step's computation) to the first command of the reacting block, "
      << "measured on the wall clock; on a paced loop it is a little below k dt, because the detection comes after the start "
      << "of its tick. Computation: the reaction's first command (state copy, k-step rollout, one MP step). "
      << "On time: all the trial's overrun steps can lie before the detection (overruns <= detected step); in a late loop steps "
      << "run back to back and the measured \"latency\" is only a step's computation, so the first column is over the on-time "
      << "trials. Wall-clock figures vary with the machine and its load (1-minute load average " << number(s.load_average_start)
      << " at the start, " << number(s.load_average_end) << " at the end; competing process beside each measured run: " << s.load
      << ").\n\n"
      << "| quantity | on-time trials | all trials | paper (sec. V) | goal |\n|---|---|---|---|---|\n"
      << "| trials | " << s.on_time << " | " << s.with_latency << " of " << s.trials.size() << " with a latency | | |\n"
      << "| reaction latency, median [ms] | " << number(s.median_latency_ms, 4) << " | " << number(s.all_median_latency_ms, 4)
      << " | 50 | <= 25 |\n"
      << "| reaction latency, 90th percentile [ms] | " << number(s.p90_latency_ms, 4) << " | " << number(s.all_p90_latency_ms, 4)
      << " | 50 | <= 25 |\n"
      << "| reaction latency, max [ms] | " << number(s.max_latency_ms, 4) << " | " << number(s.all_max_latency_ms, 4) << " | 50 | <= 25 |\n"
      << "| reaction latency, min [ms] | " << number(s.min_latency_ms, 4) << " | " << number(s.all_min_latency_ms, 4) << " | | |\n"
      << "| computation of the reaction's first command, median [ms] | " << number(s.median_compute_ms, 3) << " | "
      << number(s.all_median_compute_ms, 3) << " | ~20 (prediction of T_s steps at 500 us/step) | < 2 |\n"
      << "| computation of the reaction's first command, max [ms] | " << number(s.max_compute_ms, 3) << " | "
      << number(s.all_max_compute_ms, 3) << " | ~20 | < 2 |\n"
      << "| lead k [steps] | | " << s.min_lead_steps
      << (s.max_lead_steps != s.min_lead_steps ? ".." + std::to_string(s.max_lead_steps) : std::string()) << " | 2 | 1 |\n"
      << "| phases covered [steps into the block] | | " << s.min_phase_steps << ".." << s.max_phase_steps << " of 0.."
      << s.block_steps - 1 << " | | |\n"
      << "| trials without a detected disturbance | | " << s.without_disturbance << " | | |\n"
      << "| trials detected but without a reacting step in the run | | " << s.without_reacting_step << " | | |\n"
      << "| trials with realtime overruns | | " << s.trials_with_overruns << " | | 0 |\n\n"
      << "| trial | offset [s] | detected [s] | phase [steps] | k | latency [ms] | compute [ms] | reaction | overruns | max lateness [ms] | on time |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const ReactionTrial& t : s.trials) {
    out << "| " << t.index << " | " << number(t.offset_s) << " | " << (t.detected ? number(t.t_risk_s, 4) : std::string("-")) << " | "
        << (t.phase_steps >= 0 ? std::to_string(t.phase_steps) : std::string("-")) << " | "
        << (t.lead_steps >= 0 ? std::to_string(t.lead_steps) : std::string("-")) << " | "
        << (t.latency_ms >= 0 ? number(t.latency_ms, 4) : std::string("-")) << " | "
        << (t.compute_ms >= 0 ? number(t.compute_ms, 3) : std::string("-")) << " | " << t.reaction << " | " << t.realtime_overruns
        << " | " << number(t.realtime_max_lateness_ms, 4) << " | " << (t.on_time ? "yes" : "no") << " |\n";
  }
}

/// The 1-minute load average of the machine (Linux), -1 if unknown.
double loadAverage() {
  std::ifstream file("/proc/loadavg");
  double load = -1.0;
  if (!(file >> load)) return -1.0;
  return load;
}

/// The first disturbance of `summary` into `trial`.
void readFirstReaction(const run::RunSummary& summary, double dt, int block_steps, ReactionTrial& trial) {
  trial.realtime_overruns = summary.realtime_overruns;
  trial.realtime_max_lateness_ms = summary.realtime_max_lateness_ms;
  if (summary.reactions.empty()) return;
  const run::Reaction& r = summary.reactions.front();
  trial.detected = true;
  trial.t_risk_s = r.t_risk;
  trial.detected_step = static_cast<int>(std::lround(r.t_risk / dt));
  trial.reaction = r.name;
  if (r.latency_ms >= 0) {
    trial.latency_ms = r.latency_ms;
    trial.compute_ms = r.compute_ms;
  }
  constexpr double kEpsilon = 1e-9;
  for (const run::BlockRecord& block : summary.blocks) {
    if (block.t <= r.t_risk + kEpsilon && block.source != "reaction") trial.block_start_s = block.t;
    if (block.source == "reaction" && block.t > r.t_risk - kEpsilon && trial.lead_steps < 0)
      trial.lead_steps = static_cast<int>(std::lround((block.t - r.t_risk) / dt));
  }
  trial.on_time = trial.latency_ms >= 0 && summary.realtime_overruns <= trial.detected_step;
  if (trial.block_start_s >= 0) {
    trial.phase_steps = static_cast<int>(std::lround((r.t_risk - trial.block_start_s) / dt));
    if (trial.phase_steps >= block_steps) trial.phase_steps %= block_steps;
  }
}

}  // namespace

void ReactionOptions::validate() const {
  if (trials <= 0) throw InputError("--trials must be positive (got " + std::to_string(trials) + ")");
  if (!(margin > 0.0 && std::isfinite(margin))) throw InputError("--margin must be a positive time in s (got " + number(margin) + ")");
}

ReactionSummary runReactionValidation(const ReactionOptions& options, std::ostream& progress) {
  options.validate();
  const auto started = std::chrono::steady_clock::now();
  scenario::Scenario s = scenario::loadScenario(options.scenario);
  if (!s.hand.present || s.hand.times.size() < 2)
    throw InputError(options.scenario + ": the reaction latency needs a human_hand whose path has at least two waypoints (or CSV rows)");
  const std::string out = options.out.empty() ? "results/" + s.name + "/reaction" : options.out;
  std::error_code ec;
  std::filesystem::create_directories(out + "/runs", ec);
  if (ec) throw InputError("--out: cannot create '" + out + "/runs': " + ec.message());

  const std::vector<double> times = s.hand.times;
  const std::vector<std::pair<double, double>> dropouts = s.hand.dropouts;
  const double duration = s.duration;
  const double block_time = s.block_steps * s.dt;

  ReactionSummary summary;

  summary.out = out;
  summary.load_average_start = loadAverage();
  summary.load = options.load;
  summary.scenario = s.name;
  summary.dt = s.dt;
  summary.block_steps = s.block_steps;
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> shift(0.0, block_time);
  const std::string prepass = out + "/runs/prepass";
  const Progress pace(progress, "reaction", options.trials);  // the ETA of each trial's line
  for (int i = 0; i < options.trials; ++i) {
    const auto trial_started = std::chrono::steady_clock::now();
    ReactionTrial trial;
    trial.index = i;
    trial.offset_s = shift(rng);
    trial.tick_phase = std::fmod(trial.offset_s, s.dt) / s.dt;
    for (std::size_t w = 1; w < times.size(); ++w) s.hand.times[w] = times[w] + trial.offset_s;
    for (std::size_t d = 0; d < dropouts.size(); ++d)
      s.hand.dropouts[d] = {dropouts[d].first + trial.offset_s, dropouts[d].second + trial.offset_s};

    // When the disturbance comes: the MP layer alone, kinematic plant, simulated clock.
    s.duration = duration;
    const run::RunSummary expected = run::runClosedLoop(s, {run::RunMode::Reactive, plant::PlantKind::Kinematic, false}, prepass);
    if (!expected.reactions.empty()) {
      trial.expected_detection_s = expected.reactions.front().t_risk;
      const double until = std::ceil((trial.expected_detection_s + options.margin) / s.dt - 1e-9) * s.dt;
      s.duration = std::min(duration, until);
      trial.duration_s = s.duration;
      const CompetingLoad load(options.load, "--load");  // beside the measured run only
      const run::RunSummary measured =
          run::runClosedLoop(s, {run::RunMode::Rho, plant::PlantKind::Dynamic, true}, out + "/runs/" + twoDigits(i));
      view::writeReplayPageOrWarn(out + "/runs/" + twoDigits(i), s);
      readFirstReaction(measured, s.dt, s.block_steps, trial);
    }
    trial.wall_s = secondsSince(trial_started);

    progress << "reaction: trial " << i + 1 << "/" << options.trials << " (offset " << number(trial.offset_s) << " s): ";
    if (!trial.detected) {
      progress << "no disturbance detected";
    } else {
      progress << "detected at " << number(trial.t_risk_s, 4) << " s";
      if (trial.phase_steps >= 0) progress << " (step " << trial.phase_steps << " of its block)";
      if (trial.latency_ms >= 0)
        progress << ", k = " << trial.lead_steps << ", latency " << number(trial.latency_ms, 4) << " ms, compute "
                 << number(trial.compute_ms, 3) << " ms";
      else
        progress << ", no reacting step within the run";
      progress << ", " << trial.reaction;
    }
    progress << ", " << trial.realtime_overruns << " overruns" << (trial.detected && !trial.on_time ? " (late at the detection)" : "")
             << ", " << number(trial.wall_s) << " s wall" << pace.eta(i + 1) << std::endl;
    summary.trials.push_back(trial);
  }
  std::filesystem::remove_all(prepass, ec);

  std::vector<double> latency, compute, all_latency, all_compute;
  bool first_lead = true, first_phase = true;
  for (const ReactionTrial& t : summary.trials) {
    summary.without_disturbance += !t.detected;
    summary.trials_with_overruns += t.realtime_overruns > 0;
    if (t.detected && t.latency_ms < 0) ++summary.without_reacting_step;
    if (t.latency_ms >= 0) {
      all_latency.push_back(t.latency_ms);
      all_compute.push_back(t.compute_ms);
    }
    if (t.on_time) {
      latency.push_back(t.latency_ms);
      compute.push_back(t.compute_ms);
    }
    if (t.lead_steps >= 0) {
      summary.min_lead_steps = first_lead ? t.lead_steps : std::min(summary.min_lead_steps, t.lead_steps);
      summary.max_lead_steps = first_lead ? t.lead_steps : std::max(summary.max_lead_steps, t.lead_steps);
      first_lead = false;
    }
    if (t.phase_steps >= 0) {
      summary.min_phase_steps = first_phase ? t.phase_steps : std::min(summary.min_phase_steps, t.phase_steps);
      summary.max_phase_steps = first_phase ? t.phase_steps : std::max(summary.max_phase_steps, t.phase_steps);
      first_phase = false;
    }
  }
  summary.with_latency = static_cast<int>(all_latency.size());
  summary.on_time = static_cast<int>(latency.size());
  summary.median_latency_ms = percentile(latency, 0.5);
  summary.p90_latency_ms = percentile(latency, 0.9);
  summary.max_latency_ms = percentile(latency, 1.0);
  summary.min_latency_ms = percentile(latency, 0.0);
  summary.median_compute_ms = percentile(compute, 0.5);
  summary.max_compute_ms = percentile(compute, 1.0);
  summary.all_median_latency_ms = percentile(all_latency, 0.5);
  summary.all_p90_latency_ms = percentile(all_latency, 0.9);
  summary.all_max_latency_ms = percentile(all_latency, 1.0);
  summary.all_min_latency_ms = percentile(all_latency, 0.0);
  summary.all_median_compute_ms = percentile(all_compute, 0.5);
  summary.all_max_compute_ms = percentile(all_compute, 1.0);
  summary.load_average_end = loadAverage();
  summary.wall_s = secondsSince(started);

  writeCsv(out + "/trials.csv", summary.trials);
  std::ofstream(out + "/summary.json") << reactionSummaryJson(summary, options) << "\n";
  writeMarkdown(out + "/summary.md", summary, options);
  return summary;
}

std::string reactionSummaryJson(const ReactionSummary& s, const ReactionOptions& options) {
  nlohmann::ordered_json j;
  j["scenario"] = s.scenario;
  j["clock"] = "wall";
  j["mode"] = "rho";
  j["plant"] = "dynamic";
  j["trials"] = s.trials.size();
  j["trials_with_latency"] = s.with_latency;
  j["trials_on_time"] = s.on_time;
  j["without_disturbance"] = s.without_disturbance;
  j["without_reacting_step"] = s.without_reacting_step;
  j["median_latency_ms"] = jsonNonNegativeOrNull(s.median_latency_ms);
  j["p90_latency_ms"] = jsonNonNegativeOrNull(s.p90_latency_ms);
  j["max_latency_ms"] = jsonNonNegativeOrNull(s.max_latency_ms);
  j["min_latency_ms"] = jsonNonNegativeOrNull(s.min_latency_ms);
  j["median_compute_ms"] = jsonNonNegativeOrNull(s.median_compute_ms);
  j["max_compute_ms"] = jsonNonNegativeOrNull(s.max_compute_ms);
  j["all_trials"] = {{"median_latency_ms", jsonNonNegativeOrNull(s.all_median_latency_ms)}, {"p90_latency_ms", jsonNonNegativeOrNull(s.all_p90_latency_ms)},
                     {"max_latency_ms", jsonNonNegativeOrNull(s.all_max_latency_ms)}, {"min_latency_ms", jsonNonNegativeOrNull(s.all_min_latency_ms)},
                     {"median_compute_ms", jsonNonNegativeOrNull(s.all_median_compute_ms)}, {"max_compute_ms", jsonNonNegativeOrNull(s.all_max_compute_ms)}};
  j["lead_steps"] = {{"min", s.min_lead_steps}, {"max", s.max_lead_steps}};
  j["phase_steps"] = {{"min", s.min_phase_steps}, {"max", s.max_phase_steps}, {"block_steps", s.block_steps}};
  j["trials_with_overruns"] = s.trials_with_overruns;
  j["dt_s"] = s.dt;
  j["seed"] = options.seed;
  j["margin_s"] = options.margin;
  j["wall_s"] = s.wall_s;
  j["load_average"] = {{"start", jsonNonNegativeOrNull(s.load_average_start)}, {"end", jsonNonNegativeOrNull(s.load_average_end)}};
  j["competing_load"] = s.load;
  j["paper"] = {{"latency_ms", 50}, {"lead_steps", 2}, {"prediction_ms", 20}};
  j["goal"] = {{"latency_ms_max", 25}, {"compute_ms_max", 2}};
  return j.dump(2);
}

}  // namespace rhomp::validation
