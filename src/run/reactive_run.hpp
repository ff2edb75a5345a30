#pragma once
/// @file
/// `rhomp run --mode reactive`: the MP layer alone, closed loop on the kinematic model, with the
/// human hand tracked by the Kalman filter and the risk of eq. 12 fed into the CTRNNs (eq. 10).
/// Writes DIR/run.csv (one row per control step) and DIR/summary.json.
///
/// In this mode the object's predicted trajectory for the risk is its current position held over
/// T_rho (the object moves only while grasped, slowly against a reaching hand); the optimized
/// modes use the predicted trajectory instead. A row of run.csv is the state at its time t, with
/// the activations, goal distances and risk of the step that ended there.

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
};

/// Runs the scenario for its duration; writes run.csv and summary.json into `out_dir` (created).
RunSummary runReactive(const scenario::Scenario& scenario, const std::string& out_dir);

/// summary.json's content.
std::string summaryJson(const RunSummary& summary);

}  // namespace rhomp::run
