#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "run/closed_loop_run.hpp"
#include "common/percentile.hpp"
#include "common/report_format.hpp"

namespace rhomp::run {

namespace {

std::string timeOrNever(double t) { return t >= 0 ? format("%.2f s", t) : "never"; }

/// "  label      content\n"
std::string line(const std::string& label, const std::string& content) {
  return "  " + label + std::string(label.size() < 11 ? 11 - label.size() : 1, ' ') + content + "\n";
}

}  // namespace

std::string summaryText(const RunSummary& s, double wall_s) {
  constexpr double kPlaceTolerance = 0.02;  // [m] the task succeeds with the cup within 2 cm of its target
  std::string text = s.scenario + ": " + s.mode + " mode, " + s.plant + " plant, " + format("%.1f s", s.steps > 0 ? s.duration_s : 0.0) +
                     (s.realtime ? " on the wall clock" : " simulated") + format(" in %.1f s\n", wall_s);
  if (s.place_error_m >= 0) {
    const bool success = s.grasp_time_s >= 0 && s.release_time_s >= 0 && s.place_error_m < kPlaceTolerance;
    text += line("task", std::string(success ? "succeeded" : "FAILED") + ": grasped " + timeOrNever(s.grasp_time_s) + ", released " +
                             timeOrNever(s.release_time_s) + format(", place error %.1f mm", 1000.0 * s.place_error_m));
  }
  if (!s.reactions.empty()) {
    std::string reactions;
    for (std::size_t r = 0; r < s.reactions.size(); ++r) {
      const Reaction& reaction = s.reactions[r];
      reactions += (r ? ", " : "") + reaction.name + format(" at %.2f s", reaction.t_risk) +
                   (reaction.latency_ms >= 0 ? format(" (%.0f ms)", reaction.latency_ms) : std::string(" (no reacting step)"));
    }
    text += line("reactions", reactions);
  }
  text += line("collision", std::isfinite(s.min_distance_m) ? format("min distance %.1f mm, %.0f penetration steps", 1000.0 * s.min_distance_m,
                                                                     s.penetration_steps)
                                                              : std::string("no collision pairs"));
  text += line("limits", format("min joint-limit margin %.3f rad", s.min_joint_limit_margin_rad) +
                             (s.min_joint_limit_margin_rad < 0 ? " (beyond a limit)" : ""));
  if (!s.blocks.empty()) {
    int optimized = 0;
    std::vector<double> times;
    for (const BlockRecord& block : s.blocks)
      if (block.source == "optimized") ++optimized, times.push_back(block.optimization_ms);
    text += line("optimizer", format("%.0f of %.0f blocks optimized", optimized, static_cast<double>(s.blocks.size())) +
                                  format(" (%.1f %% of the steps)", 100.0 * s.optimized_fraction) +
                                  (times.empty() ? std::string()
                                                 : format(", optimization median %.1f ms, max %.1f ms", percentile(times, 0.5), percentile(times, 1.0))));
  }
  text += line("control", format("step median %.1f us, p99 %.1f us", s.step_time_median_us, s.step_time_p99_us));
  if (s.plant_diverged) text += line("plant", "DIVERGED: " + s.plant_divergence);
  return text;
}

}  // namespace rhomp::run
