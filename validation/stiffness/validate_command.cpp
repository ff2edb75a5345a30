/// @file
/// `rhomp validate stiffness [SCENARIO] [--out DIR] [--grid full|small] ...`.

#include <iostream>

#include "app/commands.hpp"
#include "common/data_directory.hpp"
#include "stiffness/stiffness.hpp"

namespace rhomp::app {

int runValidateStiffness(const ValidateStiffnessOptions& options) {
  validation::StiffnessOptions settings;
  settings.scenario = options.scenario.empty() ? dataPath("models/scenarios/candy.yaml") : options.scenario;
  settings.out = options.out;
  settings.grid = options.grid;
  if (!options.systems.empty()) settings.systems = options.systems;
  settings.network_skill = options.network_skill;
  settings.duration = options.duration;
  if (!options.tolerances.empty()) settings.tolerances = options.tolerances;
  settings.activation_tolerance = options.activation_tolerance;
  settings.threads = options.threads;
  const validation::StiffnessSummary summary = validation::runStiffnessStudy(settings, std::cerr);
  std::cout << validation::summaryJson(summary) << "\n";
  std::cerr << "rhomp: results are in " << summary.out << "/ (cells.csv, boundaries.csv, spectrum.csv, spectrum_grid.csv, summary.json, summary.md)\n";
  return 0;
}

}  // namespace rhomp::app
