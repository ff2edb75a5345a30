#pragma once
/// @file
/// The logistic function 1 / (1 + exp(-x)), without overflow for large |x|.

#include <cmath>

namespace rhomp {

inline double logistic(double x) { return x >= 0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x)); }

}  // namespace rhomp
