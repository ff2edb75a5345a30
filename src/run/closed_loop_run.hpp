#pragma once
/// @file
/// `rhomp run`: the closed loop of a Controller (run/controller.hpp) with the scenario's plant
/// and its scripted human hand, tracked by the Kalman filter, the risk of eq. 12 fed into the
/// CTRNNs (eq. 10). Modes:
///  - reactive: the MP layer alone (its RMRC step from the measured state gives the command);
///  - optimized: every T_s steps the horizon of T_h steps is predicted and optimized
///    (horizon/block_planner.hpp) with the clock stopped, and its first T_s joint positions are
///    executed while the MP layer's ODE runs on (sequential: the optimizer alone);
///  - rho: the full system of the paper, the interruptible receding horizon of sec. IV
///    (horizon/receding_horizon.hpp), the next block optimized in parallel with the current one.
/// Every command goes to a plant (plant/plant.hpp): the kinematic one executes it exactly, the
/// dynamic one (Simbody, computed torque) tracks it; the MP layer sees the plant's joint positions.
/// With `realtime` the loop is paced at dt on the wall clock (rho: real latencies); otherwise the
/// clock is simulated and a run repeats bit for bit.
/// Writes DIR/run.csv (one row per control step) and DIR/summary.json (the replay page, view.html, is
/// the application's: view/replay_page.hpp).
///
/// The risk of eq. 12 predicts the hand with its Kalman filter and the protected object with its
/// last step over T_rho (risk/hand_risk.hpp); predictions move the hand as its filter
/// predicts (run/controller.hpp). A row of run.csv is the
/// state at its time t, with the activations, goal distances and risk of the step that ended there;
/// in the optimized and rho modes the columns prior_q_<joint> hold the MP prediction's joint
/// positions for that step (the block's prior: the paper's Fig. 6 red wireframe); on the wall
/// clock lateness_ms says how late the step's work ended against its deadline (< 0: early).

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "plant/plant.hpp"
#include "run/controller.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::run {

/// One disturbance (risk/disturbance.hpp, the scenario's parameters.disturbance).
struct Reaction {
  std::string name;     ///< the reaction skill that answered, "none" if none did
  double t_risk = 0.0;  ///< when the disturbance was detected
  double t_start = -1;  ///< first time that skill's activation exceeded 0.5 (-1: never)
  /// Detection to the first executed step computed with the risk [ms], the same quantity in every
  /// mode: on the simulated clock the ticks between them (reactive 0: the detecting tick's own
  /// command carries the risk; optimized, the wait for the next block; rho, k dt), on the wall
  /// clock measured (reactive: that tick's computation). -1: no reacting step within the run.
  double latency_ms = -1.0;
  double compute_ms = 0.0;  ///< reactive, rho: the computation of the reaction's first command [ms]
};

struct RunOptions {
  RunMode mode = RunMode::Reactive;
  plant::PlantKind plant = plant::PlantKind::Dynamic;
  bool realtime = false;  ///< pace the loop at dt on the wall clock
  /// Called at the start of every control step k with the MP layer's state and the risk the step
  /// senses (e.g. to take start states for a study); optional.
  std::function<void(int k, const predict::SimulationState& state, double risk)> observe = nullptr;
  /// Becomes true to stop the run between steps (e.g. SIGINT): run.csv and summary.json keep the
  /// steps so far, summary `stopped` says why; optional.
  const std::atomic<bool>* stop = nullptr;
};

/// One executed block (optimized and rho modes).
struct BlockRecord {
  double t = 0.0;                 ///< start time [s]
  /// "optimized", "predicted" (the kinematic prediction), "reaction" (predicted from a
  /// disturbance's onset), "resumed" (predicted from its release, T_r steps) or "late" (wall
  /// clock: the worker's block was not ready at its start, the prediction streamed instead)
  std::string source;
  int sweeps = 0, accepted = 0;
  bool converged = false, warm_started = false, deadline_interrupted = false;
  double prediction_ms = 0.0, optimization_ms = 0.0;
  double prior_objective = 0.0;   ///< J of the MP prediction
  double initial_objective = 0.0; ///< J where the EKS started (prior or warm start)
  double objective = 0.0;         ///< J after the EKS
  double join_gap = 0.0;          ///< rho: max_i |q_i| jump where the block took over [rad]
  double intervention_rad = 0.0;  ///< max |q* - q_prior| over the block's horizon (optimized blocks)
  bool prior_touches_cost = false;  ///< the prior had a pair inside the collision margin or a joint inside its limit margin
  std::string optimizer_error;      ///< the optimizer threw this; the block executed its MP prediction
};

struct RunSummary {
  std::string scenario, scenario_file, mode, plant;  ///< scenario_file: absolute path
  bool realtime = false;
  double duration_s = 0.0;
  int steps = 0;
  double place_error_m = -1.0;  ///< -1 without a target
  std::vector<Reaction> reactions;
  double min_distance_m = 0.0;
  double min_joint_limit_margin_rad = 0.0;
  int penetration_steps = 0;
  /// Pair-steps inside the collision margin, and of them those where the pair distance is not
  /// twice differentiable (its Hessian approximate: a penetrating box or cylinder pair, nearest
  /// features switching, a degenerate contact, a mesh): where the transition f of eq. 11 is not C1.
  int margin_pair_steps = 0, nondifferentiable_pair_steps = 0;
  /// Collision pairs checked, and self pairs left out because they never come within the margin.
  int collision_pairs = 0, pruned_self_pairs = 0;
  double step_time_median_us = 0.0, step_time_p99_us = 0.0;
  double grasp_time_s = -1.0, release_time_s = -1.0;  ///< of the target's object; -1: never
  long ode_steps = 0, ode_rhs_evaluations = 0, ode_jacobian_evaluations = 0;
  std::vector<BlockRecord> blocks;  ///< optimized and rho modes
  int interruptions = 0;            ///< rho: optimizations dropped for a reaction
  double optimized_fraction = 0.0;  ///< executed steps that came from optimized blocks
  double optimized_fraction_outside_disturbances = 0.0;
  /// max_i |v_i after - v_i before| of the commanded joint velocities at block joins [rad/s]
  /// (-1 without joins), and over all steps.
  double max_joint_velocity_jump = -1.0, max_joint_velocity_change = 0.0;
  struct Where {
    std::string joint;
    double t = 0.0;  ///< the control step's start [s]
  } max_velocity_jump_at, max_velocity_change_at;
  double tracking_error_rad = 0.0, tracking_error_rms_rad = 0.0;  ///< commanded - measured q, max and RMS over steps
  double peak_effort_ratio = 0.0;   ///< max |tau_i| / effort_i (dynamic plant; > 1: saturated)
  double max_limit_violation_rad = 0.0;  ///< how far the plant's q left its limits
  /// The plant diverged (plant::DivergenceMonitor): the run stopped after `steps` control steps;
  /// `plant_divergence` says where and why.
  bool plant_diverged = false;
  std::string plant_divergence;
  /// Why the run stopped before its duration other than a divergence ("" it did not): the MP
  /// layer's integration failed (integration_failed), or RunOptions::stop. run.csv and
  /// summary.json hold the steps so far.
  std::string stopped;
  bool integration_failed = false;
  std::vector<std::string> warnings;  ///< e.g. a joint saturated at its effort limit for a while
  int saturation_stretches = 0;       ///< times a joint stayed saturated for saturation_warning_steps
  int realtime_overruns = 0;        ///< wall clock: control steps that ended after their deadline
  double realtime_max_lateness_ms = 0.0;  ///< wall clock: the latest a step ended after its deadline
  double realtime_lateness_p99_ms = 0.0;  ///< wall clock: 99th percentile of every step's lateness (run.csv lateness_ms)
};

/// Runs the scenario for its duration; writes run.csv and summary.json into `out_dir` (created).
/// Throws InputError if the mode cannot run the scenario (optimized: T_h > T_s; rho: T_h >= T_s + 2).
RunSummary runClosedLoop(const scenario::Scenario& scenario, const RunOptions& options, const std::string& out_dir);

/// summary.json's content.
std::string summaryJson(const RunSummary& summary);
/// The same for a person, in about ten lines: task, reactions, collisions, limits, optimizer,
/// control step (`wall_s`: the run's wall time).
std::string summaryText(const RunSummary& summary, double wall_s);

}  // namespace rhomp::run
