#pragma once
/// @file
/// Settings of the receding-horizon scheduler (horizon/receding_horizon.hpp), section
/// `receding_horizon` of a scenario.

namespace rhomp::horizon {

struct RecedingHorizonSettings {
  double modeled_reaction_ms = 1.0;  ///< simulated clock: T_c, the time to compute a reaction's first command [ms]
  int deadline_margin_steps = 2;     ///< wall clock: a job is interrupted this many steps before its block starts
  /// Steps of the predicted block that ends a reaction (0: block_steps / 4): the worker optimizes
  /// the block after it within this time, so the motion is optimal again soon after a release.
  int resume_steps = 0;
  /// Steps over which a block's first steps blend from the velocity of the block before into
  /// its own (KinematicSimulator::startJoinBlend; 0: off). Also --mode optimized.
  int join_blend_steps = 8;
};

}  // namespace rhomp::horizon
