/// @file
/// `rhomp validate soak SCENARIO [--duration S] [--seed N] [--out DIR]`.

#include <iostream>

#include "app/commands.hpp"
#include "soak/soak.hpp"

namespace rhomp::app {

int runValidateSoak(const ValidateSoakOptions& options) {
  const validation::SoakResult result = validation::runSoak({options.scenario, options.duration, options.seed, options.out}, std::cerr);
  std::cout << validation::soakJson(result) << "\n";
  std::cerr << "rhomp: results are in " << result.out << "/ (minutes.csv, reaches.csv, summary.json, summary.md)\n";
  return 0;
}

}  // namespace rhomp::app
