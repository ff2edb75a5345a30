#pragma once
/// @file
/// The options of `rhomp validate claims` (claims/claims.hpp).

#include <string>

namespace rhomp::validation {

struct ClaimsOptions {
  std::string scenario;
  std::string out;        ///< default results/<scenario name>/claims
  double duration = 0.0;  ///< [s] 0: the scenario's
  /// Throws InputError for a negative or non-finite duration.
  void validate() const;
};

}  // namespace rhomp::validation
