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
  int shard_index = 0, shard_count = 1;  ///< --shard K/N: the comparisons i with i % N == K (no overview)
  std::string resume;                    ///< --resume DIR: a study's folder, its finished comparisons kept
  /// Throws InputError for no scenario, a negative or non-finite duration, seeds < 1 or a bad shard.
  void validate() const;
};

}  // namespace rhomp::validation
