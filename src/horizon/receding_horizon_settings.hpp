#pragma once
/// @file
/// Settings of the receding-horizon scheduler (horizon/receding_horizon.hpp), section
/// `receding_horizon` of a scenario.

namespace rhomp::horizon {

struct RecedingHorizonSettings {
  double modeled_reaction_ms = 1.0;  ///< simulated clock: T_c, the time to compute a reaction's first command [ms]
  int deadline_margin_steps = 2;     ///< wall clock: a job is interrupted this many steps before its block starts
};

}  // namespace rhomp::horizon
