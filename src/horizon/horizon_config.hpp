#pragma once
/// @file
/// What the receding horizon takes of a scenario (scenario::horizonConfig builds it): the MP
/// layer, the horizon problem's and the EKS's settings (section `optimizer`), the scheduler's
/// (section `receding_horizon`) and the block lengths.

#include <memory>
#include <string>

#include "eks/extended_kalman_smoother.hpp"
#include "optimize/horizon_problem.hpp"
#include "predict/kinematic_simulator.hpp"

namespace rhomp::horizon {

/// The optimizer of the horizon problem (eq. 11, section `optimizer`).
struct OptimizerSettings {
  optimize::PrecisionSchedule precision;
  /// Default: the hands of the graspables at their grasp points, and their grasp joints.
  optimize::SimilarityTasks similarity;
  /// optimizer.transition_derivative: exact (default) or finite_differences (for checking).
  optimize::TransitionDerivative transition_derivative = optimize::TransitionDerivative::Exact;
  robot::JointLimitCostParams joint_limits;  ///< the problem's joint-limit cost: parameters.joint_limits
  eks::EksSettings eks;
};

/// Settings of the receding-horizon scheduler (horizon/receding_horizon.hpp), section
/// `receding_horizon` of a scenario.
struct RecedingHorizonSettings {
  double modeled_reaction_ms = 1.0;  ///< simulated clock: T_c, the time to compute a reaction's first command [ms]
  int deadline_margin_steps = 2;     ///< wall clock: a job is interrupted this many steps before its block starts
  /// Steps of the predicted block that starts or ends a reaction (0: block_steps / 4): the worker
  /// optimizes the block after it within this time, so the motion is optimal again soon after a
  /// disturbance's onset or release.
  int resume_steps = 0;
  /// Steps over which a block's first steps blend from the velocity of the block before into
  /// its own (KinematicSimulator::startJoinBlend; 0: off). Also --mode optimized.
  int join_blend_steps = 8;
};

struct HorizonConfig {
  const predict::KinematicSimulator* simulator = nullptr;  ///< the MP layer (it must outlive what the config builds)
  robot::CollisionCostParams collision;  ///< the horizon problem's collision cost (the MP layer's RMRC's)
  OptimizerSettings optimizer;
  RecedingHorizonSettings receding_horizon;
  int horizon_steps = 0;  ///< T_h
  int block_steps = 0;    ///< T_s
  double dt = 0.0;        ///< [s]
  std::string source;     ///< where it was read (the scenario file), for messages
};

/// The horizon problem of eq. 11 without a prior yet (HorizonProblem::setPrior before a solve:
/// one problem serves all the blocks of a receding horizon); `hard`: the hard-constraint form
/// (collision and joint-limit costs off, PrecisionSchedule::withoutCosts).
std::unique_ptr<optimize::HorizonProblem> makeHorizonProblem(const HorizonConfig& config, bool hard = false);

}  // namespace rhomp::horizon
