/// @file
/// `rhomp validate claims SCENARIO [--out DIR] [--duration SECONDS]`.

#include <iostream>

#include "app/commands.hpp"
#include "claims/claims.hpp"

namespace rhomp::app {

int runValidateClaims(const ValidateClaimsOptions& options) {
  validation::ClaimsOptions settings;
  settings.scenario = options.scenario;
  settings.out = options.out;
  settings.duration = options.duration;
  const validation::ClaimsResult result = validation::runClaims(settings, std::cerr);
  std::cout << validation::claimsJson(result) << "\n";
  std::cerr << "rhomp: results are in " << result.out << "/ (claims.md, claims.json, reactive/, rho/)\n";
  return 0;
}

}  // namespace rhomp::app
