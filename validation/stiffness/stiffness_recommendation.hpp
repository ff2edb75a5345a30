#pragma once
/// @file
/// The recommendation of `rhomp validate stiffness` (internal to validation/stiffness).

#include "stiffness/stiffness.hpp"

namespace rhomp::validation {

/// Whether the options study `system` ("neuron", "network", "hierarchy").
bool wants(const StiffnessOptions& options, const char* system);

/// summary.recommendation from summary.cells: at the scenario's tau and kappa, of the widest
/// replayed system, the fastest integrator that stays bounded with an activation error within
/// the options' tolerance and, if explicit, a linearized stability margin of at least 2.
void recommend(const StiffnessOptions& options, StiffnessSummary& summary);

}  // namespace rhomp::validation
