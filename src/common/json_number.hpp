#pragma once
/// @file
/// Numbers in summary.json: null where a value is missing.

#include <cmath>

#include <nlohmann/json.hpp>

namespace rhomp {

/// The number, or null where it is not finite.
inline nlohmann::ordered_json jsonNumberOrNull(double value) {
  return std::isfinite(value) ? nlohmann::ordered_json(value) : nlohmann::ordered_json(nullptr);
}

/// The number, or null for a value marked missing (negative) or not finite.
inline nlohmann::ordered_json jsonNonNegativeOrNull(double value) {
  return value >= 0.0 ? jsonNumberOrNull(value) : nlohmann::ordered_json(nullptr);
}

}  // namespace rhomp
