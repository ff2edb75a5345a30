#pragma once
/// @file
/// The stiffness study's files (stiffness/stiffness.hpp): cells.csv and boundaries.csv here,
/// summary.json and summary.md through summaryJson and summaryMarkdown, and the number format
/// they share.

#include <string>
#include <vector>

#include "stiffness/stiffness.hpp"

namespace rhomp::validation {

/// `digits` significant digits, "-" for NaN.
std::string shortNumber(double value, int digits = 3);
/// The tau of a grid cell (NaN for none).
double cellTau(const std::vector<double>& grid, int cell);

void writeCells(const std::string& path, const std::vector<StiffnessCell>& cells);
void writeBoundaries(const std::string& path, const StiffnessSummary& summary);

}  // namespace rhomp::validation
