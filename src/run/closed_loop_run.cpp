#include "run/closed_loop_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/json_number.hpp"
#include "common/percentile.hpp"
#include "common/stopwatch.hpp"
#include "horizon/block_planner.hpp"
#include "horizon/receding_horizon.hpp"
#include "motion/world_state.hpp"
#include "plant/divergence.hpp"
#include "run/run_recorder.hpp"
#include "scenario/hand_sensor.hpp"

namespace rhomp::run {

namespace {

/// The wall clock of a paced run: step k's work is due (k + 1) dt after the start.
class Pacing {
 public:
  explicit Pacing(double dt) : dt_(dt), start_(std::chrono::steady_clock::now()) {}
  /// How late step k's work ends [ms] (< 0: early); wait() then sleeps until its deadline.
  double lateness(int k) {
    deadline_ = start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>((k + 1) * dt_));
    return millisecondsSince(deadline_);
  }
  void wait() const { std::this_thread::sleep_until(deadline_); }

 private:
  double dt_;
  std::chrono::steady_clock::time_point start_, deadline_;
};

/// Smallest distance between limited joints and their limits.
double jointLimitMargin(const robot::RobotModel& robot, const Eigen::VectorXd& q) {
  double margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < robot.dof(); ++i)
    if (std::isfinite(robot.lowerLimits()[i]) && std::isfinite(robot.upperLimits()[i]))
      margin = std::min({margin, q[i] - robot.lowerLimits()[i], robot.upperLimits()[i] - q[i]});
  return margin;
}

/// The run's task and safety figures, step by step (not timed): smoothness of the commands,
/// tracking, exact distances below 0.2 m, limits, grasp and release of the tracked object.
class RunMetrics {
 public:
  /// What one step's evaluation measured, for its row.
  struct Step {
    double min_distance = std::numeric_limits<double>::infinity();
    int closest_pair = -1;
    double tracking_error = 0.0;
  };

  RunMetrics(const scenario::Scenario& scenario, RunSummary& summary)
      : sc_(scenario), summary_(summary), distances_(scenario.collision->createData()),
        velocity_(Eigen::VectorXd::Zero(scenario.robot->dof())), new_velocity_(velocity_),
        // Grasp and release times are those of the target's object (else the first graspable's).
        tracked_object_(scenario.target ? scenario.target->object
                                        : (scenario.simulator->graspables().empty() ? -1 : scenario.simulator->graspables().front().object)) {
    summary.min_distance_m = std::numeric_limits<double>::infinity();
    summary.min_joint_limit_margin_rad = std::numeric_limits<double>::infinity();
  }

  /// Step k (at t) executed `command` after `previous_command` on `plant`; the state and
  /// kinematics are the controller's after it measured the plant.
  Step observe(int k, double t, const Eigen::VectorXd& command, const Eigen::VectorXd& previous_command, bool block_join,
               bool optimized, bool disturbed, const plant::Plant& plant, const predict::SimulationState& state,
               const robot::KinematicsData& kinematics) {
    RunSummary& summary = summary_;
    const robot::RobotModel& robot = *sc_.robot;
    new_velocity_ = (command - previous_command) / sc_.dt;
    Eigen::Index fastest_change = 0;
    const double velocity_change = k > 0 ? (new_velocity_ - velocity_).cwiseAbs().maxCoeff(&fastest_change) : 0.0;
    velocity_ = new_velocity_;
    if (velocity_change > summary.max_joint_velocity_change)
      summary.max_joint_velocity_change = velocity_change, summary.max_velocity_change_at = {robot.jointNames()[fastest_change], t};
    if (block_join && velocity_change > summary.max_joint_velocity_jump)
      summary.max_joint_velocity_jump = velocity_change, summary.max_velocity_jump_at = {robot.jointNames()[fastest_change], t};
    Step step;
    step.tracking_error = plant.trackingError();
    summary.tracking_error_rad = std::max(summary.tracking_error_rad, step.tracking_error);
    tracking_square_sum_ += step.tracking_error * step.tracking_error;
    summary.peak_effort_ratio = std::max(summary.peak_effort_ratio, plant.peakEffortRatio());
    summary.max_limit_violation_rad = std::max(summary.max_limit_violation_rad, plant.limitViolation());
    optimized_steps_ += optimized;
    if (!disturbed) ++quiet_steps_, quiet_optimized_steps_ += optimized;

    const robot::CollisionModel& collision = *sc_.collision;
    motion::placeObjects(state.world, distances_);
    collision.calcDistances(kinematics, distances_, 0.2);
    for (std::size_t p = 0; p < distances_.pair.size(); ++p) {
      const robot::PairDistance& pair = distances_.pair[p];
      if (pair.distance < step.min_distance) step.min_distance = pair.distance, step.closest_pair = static_cast<int>(p);
    }
    int margin_pairs = 0;
    summary.nondifferentiable_pair_steps +=
        collision.countApproximateHessians(kinematics, distances_, sc_.rmrc->collisionParams().margin, &margin_pairs);
    summary.margin_pair_steps += margin_pairs;
    summary.min_distance_m = std::min(summary.min_distance_m, step.min_distance);
    summary.penetration_steps += step.min_distance < 0.0;
    summary.min_joint_limit_margin_rad = std::min(summary.min_joint_limit_margin_rad, jointLimitMargin(robot, state.q));
    if (tracked_object_ >= 0) {
      if (state.world.grasped[tracked_object_] && summary.grasp_time_s < 0) summary.grasp_time_s = state.t;
      if (!state.world.grasped[tracked_object_] && summary.grasp_time_s >= 0 && summary.release_time_s < 0)
        summary.release_time_s = state.t;
    }
    return step;
  }

  /// The figures over the `steps` executed.
  void finish(int steps) {
    RunSummary& summary = summary_;
    summary.optimized_fraction = steps > 0 ? static_cast<double>(optimized_steps_) / steps : 0.0;
    summary.optimized_fraction_outside_disturbances = quiet_steps_ > 0 ? static_cast<double>(quiet_optimized_steps_) / quiet_steps_ : 0.0;
    summary.tracking_error_rms_rad = steps > 0 ? std::sqrt(tracking_square_sum_ / steps) : 0.0;
  }

 private:
  const scenario::Scenario& sc_;
  RunSummary& summary_;
  robot::CollisionData distances_;
  Eigen::VectorXd velocity_, new_velocity_;
  const int tracked_object_;
  int optimized_steps_ = 0, quiet_steps_ = 0, quiet_optimized_steps_ = 0;
  double tracking_square_sum_ = 0.0;
};

}  // namespace

RunSummary runClosedLoop(const scenario::Scenario& sc, const RunOptions& options, const std::string& out_dir) {
  const RunMode mode = options.mode;
  const robot::RobotModel& robot = *sc.robot;
  const robot::CollisionModel& collision = *sc.collision;
  Controller controller(sc, {mode, options.realtime, options.observe});  // rho: plans the first block
  const horizon::RecedingHorizonScheduler* scheduler = controller.scheduler();
  const bool has_prior = mode != RunMode::Reactive;  // the MP prediction beside the executed motion (Fig. 6)
  RunRecorder csv(out_dir, sc, has_prior, options.realtime);

  const predict::SimulationState& state = controller.state();
  const std::unique_ptr<plant::Plant> plant = plant::makePlant(options.plant, robot, sc.plant);
  plant->reset(state.q);
  plant::DivergenceMonitor divergence(robot, sc.plant.divergence);
  scenario::HandSensor hand(sc);  // the scenario's human: the true hand and the tracker's samples

  RunSummary summary;
  summary.scenario = sc.name;
  std::error_code ec;
  summary.scenario_file = std::filesystem::absolute(sc.file, ec).string();
  summary.mode = toString(mode);
  summary.plant = plant::toString(options.plant);
  summary.realtime = options.realtime;
  RunMetrics metrics(sc, summary);
  const int planned_steps = static_cast<int>(std::lround(sc.duration / sc.dt));
  int steps = planned_steps;  // fewer if the plant diverges
  std::vector<double> step_times, lateness;
  step_times.reserve(static_cast<std::size_t>(planned_steps));
  if (options.realtime) lateness.reserve(static_cast<std::size_t>(planned_steps));
  std::vector<int> reaction_step;  // per reaction: the control step it was detected at
  Eigen::VectorXd command = state.q, previous_command = state.q;
  Pacing pacing(sc.dt);
  for (int k = 0; k < planned_steps; ++k) {
    const double t = k * sc.dt;
    if (options.stop && options.stop->load()) {
      summary.stopped = "interrupted at t = " + std::to_string(t) + " s";
      steps = k;
      break;
    }
    // The human hand: where it is, and what the tracker gets; the controller senses the risk.
    const scenario::HandSample sample = hand.observe(t);
    if (sample.world_position) controller.setObjectPosition(sc.hand_object, *sample.world_position);
    try {
      controller.step(t, plant->q(), sample.tracked);
    } catch (const ode::IntegrationError& error) {  // the MP layer cannot go on: stop, keep what is written
      summary.stopped = "the MP layer's integration failed at t = " + std::to_string(t) + " s: " + error.what();
      summary.integration_failed = true;
      steps = k;
      break;
    }
    const double rho = controller.risk();
    const bool onset = controller.lastEvent() == DisturbanceEvent::Onset;
    if (onset) {
      summary.reactions.push_back({"none", t, -1.0});
      reaction_step.push_back(k);
    }
    const horizon::BlockPlan* plan = controller.plan();
    if (controller.planStarted())
      summary.blocks.push_back({plan->prior.states.front().t, plan->optimized ? "optimized" : "predicted", plan->result.sweeps,
                                plan->result.accepted, plan->result.converged, plan->warm_started, false, plan->prediction_ms,
                                plan->optimization_ms, plan->prior_objective, plan->result.initial_objective, plan->result.objective,
                                0.0, plan->intervention_rad, plan->prior_touches_cost, plan->optimizer_error});
    const bool optimized = controller.optimized(), block_join = controller.blockJoin();
    const Eigen::VectorXd* prior_command = controller.priorCommand();
    step_times.push_back(controller.computeMicroseconds());
    if (onset && mode == RunMode::Reactive) {  // the detecting tick's own command carries the risk
      summary.reactions.back().compute_ms = step_times.back() / 1000.0;
      summary.reactions.back().latency_ms = options.realtime ? summary.reactions.back().compute_ms : 0.0;
    }
    if (onset && mode == RunMode::Optimized)
      summary.reactions.back().latency_ms = 1000.0 * sc.dt * ((sc.block_steps - k % sc.block_steps) % sc.block_steps);
    const ode::AdvanceStats& advance = controller.lastAdvance();
    summary.ode_steps += advance.steps;
    summary.ode_rhs_evaluations += advance.rhs_evaluations;
    summary.ode_jacobian_evaluations += advance.jacobian_evaluations;

    // The plant executes the command; the MP layer goes on from what it measures.
    previous_command.swap(command);
    command = state.q;
    try {
      plant->advance(command, sc.dt);
      summary.plant_diverged = !divergence.check(state.t, command, *plant);
      if (summary.plant_diverged) summary.plant_divergence = divergence.message();
    } catch (const std::runtime_error& error) {  // Simbody's integrator gave up
      summary.plant_diverged = true;
      summary.plant_divergence = "the plant's integration failed at t = " + std::to_string(state.t) + " s: " + error.what();
    }
    if (summary.plant_diverged && !plant->q().allFinite()) {  // nothing left to evaluate
      steps = k;
      break;
    }
    controller.measure(plant->q());

    // Evaluation (not timed), then the reaction that started.
    const RunMetrics::Step measured = metrics.observe(k, t, command, previous_command, block_join, optimized, controller.disturbed(),
                                                      *plant, state, controller.kinematics());  // at state.q
    const std::string& active = controller.activeReaction();
    if (!summary.reactions.empty() && summary.reactions.back().t_start < 0 && active != "none") {
      summary.reactions.back().name = active;
      summary.reactions.back().t_start = state.t;
    }

    const std::string closest = measured.closest_pair >= 0 ? collision.pairName(measured.closest_pair) : std::string("none");
    StepRecord record{rho,        active,     measured.min_distance,     closest, optimized, block_join, measured.tracking_error,
                      plant->peakEffortRatio(), prior_command, std::nullopt};
    if (options.realtime) {  // paced at dt: how late the step's work ended (< 0: early), then the wait
      record.lateness_ms = pacing.lateness(k);
      lateness.push_back(*record.lateness_ms);
      if (*record.lateness_ms > 0.0) {
        ++summary.realtime_overruns;
        summary.realtime_max_lateness_ms = std::max(summary.realtime_max_lateness_ms, *record.lateness_ms);
      }
    }
    csv.write(state, controller, record);
    if (options.realtime) pacing.wait();
    if (summary.plant_diverged) {  // the rows so far stay, the run stops
      steps = k + 1;
      break;
    }
  }
  summary.warnings = divergence.warnings();
  summary.saturation_stretches = divergence.saturationStretches();
  summary.steps = steps;
  summary.collision_pairs = static_cast<int>(sc.collision->pairs().size());
  summary.pruned_self_pairs = sc.collision->numPrunedPairs();
  summary.duration_s = steps * sc.dt;
  if (sc.target) summary.place_error_m = (state.world.object_pose[sc.target->object].translation() - sc.target->position).norm();
  summary.step_time_median_us = percentile(step_times, 0.5);
  summary.step_time_p99_us = percentile(step_times, 0.99);
  summary.realtime_lateness_p99_ms = percentile(lateness, 0.99);
  metrics.finish(steps);
  if (scheduler) {
    for (const horizon::ExecutedBlock& b : scheduler->blocks())
      summary.blocks.push_back({b.start_step * sc.dt, b.reaction  ? "reaction"
                                : b.resumed ? "resumed"
                                : b.late ? "late"
                                : b.source == horizon::BlockSource::Optimized ? "optimized" : "predicted",
                                b.sweeps, b.accepted, b.converged, b.warm_started, b.deadline_interrupted, b.prediction_ms,
                                b.optimization_ms, b.prior_objective, b.initial_objective, b.objective, b.join_gap,
                                b.intervention_rad, b.prior_touches_cost, b.optimizer_error});
    summary.interruptions = static_cast<int>(scheduler->interruptions().size());
    for (const horizon::Interruption& interruption : scheduler->interruptions())
      for (std::size_t r = 0; r < reaction_step.size(); ++r)
        if (reaction_step[r] == interruption.detected_step && interruption.detected_step + interruption.lead_steps < steps) {
          summary.reactions[r].latency_ms = interruption.latency_ms;
          summary.reactions[r].compute_ms = interruption.compute_ms;
        }
  }
  std::ofstream(out_dir + "/summary.json") << summaryJson(summary) << "\n";
  csv.close();
  return summary;
}

std::string summaryJson(const RunSummary& s) {
  using Json = nlohmann::ordered_json;
  Json out;
  out["scenario"] = s.scenario;
  out["scenario_file"] = s.scenario_file;
  out["mode"] = s.mode;
  out["plant"] = s.plant;
  out["clock"] = s.realtime ? "wall" : "simulated";
  out["duration_s"] = s.duration_s;
  out["steps"] = s.steps;
  out["place_error_m"] = jsonNonNegativeOrNull(s.place_error_m);
  out["reactions"] = Json::array();
  Json latency = Json::array(), compute = Json::array();
  for (const Reaction& r : s.reactions) {
    out["reactions"].push_back({{"name", r.name},
                                {"t_risk", r.t_risk},
                                {"t_start", jsonNonNegativeOrNull(r.t_start)},
                                {"latency_ms", jsonNonNegativeOrNull(r.latency_ms)}});
    latency.push_back(jsonNonNegativeOrNull(r.latency_ms));
    compute.push_back(r.compute_ms);
  }
  out["reaction_latency_ms"] = latency;
  if (s.mode == "rho") out["reaction_compute_ms"] = compute;
  out["interruptions"] = s.interruptions;
  out["optimized_fraction"] = s.optimized_fraction;
  out["optimized_fraction_outside_disturbances"] = s.optimized_fraction_outside_disturbances;
  out["max_joint_velocity_jump"] = jsonNonNegativeOrNull(s.max_joint_velocity_jump);
  if (s.max_joint_velocity_jump >= 0)
    out["max_joint_velocity_jump_at"] = {{"joint", s.max_velocity_jump_at.joint}, {"t", s.max_velocity_jump_at.t}};
  out["max_joint_velocity_change"] = s.max_joint_velocity_change;
  out["max_joint_velocity_change_at"] = {{"joint", s.max_velocity_change_at.joint}, {"t", s.max_velocity_change_at.t}};
  out["tracking_error_rad"] = s.tracking_error_rad;
  out["tracking_error_rms_rad"] = s.tracking_error_rms_rad;
  out["peak_effort_ratio"] = s.peak_effort_ratio;
  out["max_limit_violation_rad"] = s.max_limit_violation_rad;
  out["plant_diverged"] = s.plant_diverged;
  out["stopped"] = s.stopped.empty() ? Json(nullptr) : Json(s.stopped);
  out["plant_divergence"] = s.plant_diverged ? Json(s.plant_divergence) : Json(nullptr);
  out["saturation_stretches"] = s.saturation_stretches;
  out["warnings"] = s.warnings;
  out["min_distance_m"] = s.min_distance_m;
  out["min_joint_limit_margin_rad"] = s.min_joint_limit_margin_rad;
  out["penetration_steps"] = s.penetration_steps;
  out["collision_pairs"] = s.collision_pairs;
  out["pruned_self_pairs"] = s.pruned_self_pairs;
  out["margin_pair_steps"] = s.margin_pair_steps;
  out["nondifferentiable_pair_steps"] = s.nondifferentiable_pair_steps;
  out["step_time_us"] = {{"median", s.step_time_median_us}, {"p99", s.step_time_p99_us}};
  if (s.realtime)
    out["realtime"] = {{"overruns", s.realtime_overruns}, {"max_lateness_ms", s.realtime_max_lateness_ms},
                       {"lateness_p99_ms", s.realtime_lateness_p99_ms}};
  out["grasp_time_s"] = jsonNonNegativeOrNull(s.grasp_time_s);
  out["release_time_s"] = jsonNonNegativeOrNull(s.release_time_s);
  out["ode"] = {{"steps", s.ode_steps}, {"rhs_evaluations", s.ode_rhs_evaluations}, {"jacobian_evaluations", s.ode_jacobian_evaluations}};
  // Per-block values: how many, their median and max (null without blocks), all of them.
  auto distribution = [](const std::vector<double>& values) {
    auto statistic = [&](double fraction) { return values.empty() ? Json(nullptr) : Json(percentile(values, fraction)); };
    return Json{{"blocks", values.size()}, {"median_rad", statistic(0.5)}, {"max_rad", statistic(1.0)}, {"values_rad", values}};
  };
  if (!s.blocks.empty()) {
    std::vector<double> times, sweeps, decrease, intervention_touching, intervention_free;
    Json blocks = Json::array();
    int optimized = 0, failures = 0, late = 0;
    for (const BlockRecord& b : s.blocks) {
      failures += !b.optimizer_error.empty();
      late += b.source == "late";
      if (b.source == "optimized") {
        ++optimized;
        times.push_back(b.optimization_ms);
        sweeps.push_back(b.sweeps);
        decrease.push_back(b.prior_objective > 0 ? 1.0 - b.objective / b.prior_objective : 0.0);
        (b.prior_touches_cost ? intervention_touching : intervention_free).push_back(b.intervention_rad);
      }
      Json block = {{"t", b.t}, {"source", b.source}};
      if (s.mode == "rho") block["join_gap_rad"] = b.join_gap;
      if (!b.optimizer_error.empty()) block["optimizer_error"] = b.optimizer_error;
      if (b.source != "reaction" && b.source != "resumed" && b.source != "late")  // streamed predictions: no worker job
        block.update({{"sweeps", b.sweeps}, {"accepted", b.accepted}, {"converged", b.converged},
                      {"warm_started", b.warm_started}, {"deadline_interrupted", b.deadline_interrupted},
                      {"prediction_ms", b.prediction_ms}, {"optimization_ms", b.optimization_ms},
                      {"objective_prior", b.prior_objective}, {"objective_initial", b.initial_objective}, {"objective", b.objective},
                      {"intervention_rad", b.intervention_rad}, {"prior_touches_cost", b.prior_touches_cost}});
      blocks.push_back(block);
    }
    out["optimizer"] = {{"blocks", s.blocks.size()},
                        {"optimized_blocks", optimized},
                        {"optimizer_failures", failures},  // blocks whose optimizer threw: they executed their prediction
                        {"late_blocks", late},
                        {"sweeps_median", percentile(sweeps, 0.5)},
                        {"optimization_ms_median", percentile(times, 0.5)},
                        {"optimization_ms_max", percentile(times, 1.0)},
                        {"relative_decrease_median", percentile(decrease, 0.5)},
                        {"intervention", {{"prior_touches_cost", distribution(intervention_touching)},
                                          {"prior_touches_no_cost", distribution(intervention_free)}}},
                        {"per_block", blocks}};
  }
  return out.dump(2);
}

}  // namespace rhomp::run
