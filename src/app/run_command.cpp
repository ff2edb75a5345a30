/// @file
/// `rhomp run SCENARIO [--mode reactive|optimized|rho] [--plant kinematic|dynamic] [--realtime] [--out DIR] [--json]`.

#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "app/commands.hpp"
#include "common/competing_load.hpp"
#include "common/input_error.hpp"
#include "common/progress.hpp"
#include "common/stopwatch.hpp"
#include "run/closed_loop_run.hpp"
#include "scenario/scenario.hpp"
#include "view/replay_page.hpp"

namespace rhomp::app {

namespace {
/// Set by SIGINT (Ctrl-C) during a run: the loop stops between steps and writes what it has.
std::atomic<bool> interrupted{false};
extern "C" void onInterrupt(int) { interrupted = true; }
}  // namespace

int runScenario(const RunOptions& options) {
  run::RunOptions run_options;
  run_options.mode = run::parseRunMode(options.mode);
  run_options.plant = plant::parsePlantKind(options.plant);
  run_options.realtime = options.realtime;
  const scenario::Scenario scenario = scenario::loadScenario(options.scenario, {options.package_paths});
  printMessages(scenario.robot->description());
  for (const std::string& warning : scenario.warnings) std::cerr << "rhomp: warning: " << warning << "\n";
  const std::string out = options.out.empty() ? "results/" + scenario.name : options.out;
  Progress progress(std::cerr, scenario.name + " " + options.mode, scenario.duration);
  run_options.observe = [&](int k, const predict::SimulationState&, double) {
    if (k % 20 != 0) return;  // every half second of simulated time (at dt = 25 ms)
    std::ostringstream what;
    what << "t = " << std::fixed << std::setprecision(1) << k * scenario.dt << " / " << scenario.duration << " s simulated";
    progress.update(k * scenario.dt, what.str());
  };
  if (options.load != "none" && !options.realtime) throw InputError("--load " + options.load + ": needs --realtime (a simulated clock does not feel a load)");
  const CompetingLoad load(options.load, "--load");
  const auto started = std::chrono::steady_clock::now();
  interrupted = false;
  run_options.stop = &interrupted;
  void (*previous_handler)(int) = std::signal(SIGINT, onInterrupt);
  const run::RunSummary summary = run::runClosedLoop(scenario, run_options, out);
  std::signal(SIGINT, previous_handler);
  progress.finish();
  const bool page = view::writeReplayPageOrWarn(out, scenario);  // also for a stopped run; a failure is a warning
  const double wall_s = secondsSince(started);
  std::cout << (options.json ? run::summaryJson(summary) + "\n" : run::summaryText(summary, wall_s));
  for (const std::string& warning : summary.warnings) std::cerr << "rhomp: warning: " << warning << "\n";
  if (summary.plant_diverged) {
    std::cerr << "rhomp: error: " << summary.plant_divergence << "; the run stopped, its results so far are in " << out
              << "/ (summary.json: plant_diverged)\n";
    return kExitPlantDiverged;
  }
  if (!summary.stopped.empty()) {
    std::cerr << "rhomp: " << (summary.integration_failed ? "integration failed: " : "") << summary.stopped
              << "; the run stopped, its results so far are in " << out << "/ (summary.json: stopped)\n";
    return summary.integration_failed ? kExitIntegrationFailed : kExitInterrupted;
  }
  std::cerr << "rhomp: results are in " << out << "/ (run.csv, summary.json" << (page ? ", view.html" : "") << ")\n";
  return 0;
}

}  // namespace rhomp::app
