#pragma once
/// @file
/// The options of `rhomp validate claims` (claims/claims.hpp).

#include <string>
#include <vector>

namespace rhomp::validation {

struct ClaimsOptions {
  std::vector<std::string> scenarios;  ///< a comparison per scenario and seed
  /// One comparison: its folder (default results/<scenario name>/claims). Several: the study's
  /// folder (default results/claims), a folder per comparison in it and their overview.
  std::string out;
  double duration = 0.0;  ///< [s] 0: the scenario's
  /// Seeds of each scenario's hand tracker (its noise and dropouts): human_hand.seed, +1, ...,
  /// +(seeds - 1); 1: the scenario's own.
  int seeds = 1;
  /// Throws InputError for no scenario, a negative or non-finite duration, or seeds < 1.
  void validate() const;
};

}  // namespace rhomp::validation
