#pragma once
/// @file
/// `rhomp run`: closed loop on the kinematic model, with the human hand tracked by the Kalman
/// filter and the risk of eq. 12 fed into the CTRNNs (eq. 10). Modes:
///  - reactive: the MP layer alone (its RMRC step moves the robot);
///  - optimized: every T_s steps the horizon of T_h steps is predicted and optimized
///    (horizon/block_planner.hpp), and its first T_s joint positions are executed while the
///    MP layer's ODE runs on (sequential; the interruptible scheduler is issue 5's).
/// Writes DIR/run.csv (one row per control step) and DIR/summary.json.
///
/// The object's predicted trajectory for the risk is its current position held over T_rho (the
/// object moves only while grasped, slowly against a reaching hand). A row of run.csv is the
/// state at its time t, with the activations, goal distances and risk of the step that ended there.

#include <string>
#include <vector>

#include "scenario/scenario.hpp"

namespace rhomp::run {

/// One disturbance: from the risk exceeding 0.5 until it has stayed below 0.25 for 0.5 s.
struct Reaction {
  std::string name;     ///< the reaction skill that answered, "none" if none did
  double t_risk = 0.0;  ///< first time the risk exceeded 0.5
  double t_start = -1;  ///< first time that skill's activation exceeded 0.5 (-1: never)
};

enum class RunMode { Reactive, Optimized };
/// "reactive" or "optimized"; throws InputError naming the value otherwise.
RunMode parseRunMode(const std::string& name);

/// One optimized block.
struct BlockRecord {
  double t = 0.0;                 ///< start time [s]
  int sweeps = 0, accepted = 0;
  bool converged = false, warm_started = false;
  double prediction_ms = 0.0, optimization_ms = 0.0;
  double prior_objective = 0.0;   ///< J of the MP prediction
  double initial_objective = 0.0; ///< J where the EKS started (prior or warm start)
  double objective = 0.0;         ///< J after the EKS
};

struct RunSummary {
  std::string scenario, mode;
  double duration_s = 0.0;
  int steps = 0;
  double place_error_m = -1.0;  ///< -1 without a target
  std::vector<Reaction> reactions;
  double min_distance_m = 0.0;
  double min_joint_limit_margin_rad = 0.0;
  int penetration_steps = 0;
  double step_time_median_us = 0.0, step_time_p99_us = 0.0;
  double grasp_time_s = -1.0, release_time_s = -1.0;  ///< of the target's object; -1: never
  long ode_steps = 0, ode_rhs_evaluations = 0, ode_jacobian_evaluations = 0;
  std::vector<BlockRecord> blocks;  ///< optimized mode
};

/// Runs the scenario for its duration; writes run.csv and summary.json into `out_dir` (created).
/// Throws InputError if the optimized mode cannot run the scenario (T_h must exceed T_s).
RunSummary runClosedLoop(const scenario::Scenario& scenario, RunMode mode, const std::string& out_dir);

/// summary.json's content.
std::string summaryJson(const RunSummary& summary);

}  // namespace rhomp::run
