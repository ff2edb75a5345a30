/// @file
/// `rhomp run SCENARIO --mode reactive [--out DIR]`.

#include <iostream>

#include "app/commands.hpp"
#include "common/input_error.hpp"
#include "run/reactive_run.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::app {

int runScenario(const RunOptions& options) {
  if (options.mode != "reactive")
    throw InputError("--mode: '" + options.mode + "' is not available (modes: reactive)");
  const scenario::Scenario scenario = scenario::loadScenario(options.scenario);
  for (const std::string& warning : scenario.robot->description().warnings) std::cerr << "rhomp: warning: " << warning << "\n";
  const std::string out = options.out.empty() ? "results/" + scenario.name : options.out;
  const run::RunSummary summary = run::runReactive(scenario, out);
  std::cout << run::summaryJson(summary) << "\n";
  std::cerr << "rhomp: results are in " << out << "/ (run.csv, summary.json)\n";
  return 0;
}

}  // namespace rhomp::app
