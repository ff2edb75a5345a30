#include "run/closed_loop_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "horizon/block_planner.hpp"
#include "risk/hand_tracker.hpp"
#include "risk/risk.hpp"

namespace rhomp::run {

namespace {

/// Smallest distance between limited joints and their limits.
double jointLimitMargin(const robot::RobotModel& robot, const Eigen::VectorXd& q) {
  double margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < robot.dof(); ++i)
    if (std::isfinite(robot.lowerLimits()[i]) && std::isfinite(robot.upperLimits()[i]))
      margin = std::min({margin, q[i] - robot.lowerLimits()[i], robot.upperLimits()[i] - q[i]});
  return margin;
}

double percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t index = std::min(values.size() - 1, static_cast<std::size_t>(fraction * static_cast<double>(values.size())));
  return values[index];
}

}  // namespace

RunMode parseRunMode(const std::string& name) {
  if (name == "reactive") return RunMode::Reactive;
  if (name == "optimized") return RunMode::Optimized;
  throw InputError("--mode: '" + name + "' is not available (modes: reactive, optimized)");
}

RunSummary runClosedLoop(const scenario::Scenario& sc, RunMode mode, const std::string& out_dir) {
  if (mode == RunMode::Optimized && sc.horizon_steps <= sc.block_steps)
    throw InputError(sc.file + ": parameters.horizon_steps (" + std::to_string(sc.horizon_steps) +
                     ") must exceed parameters.block_steps (" + std::to_string(sc.block_steps) + ") for --mode optimized");
  const predict::KinematicSimulator& simulator = *sc.simulator;
  const robot::RobotModel& robot = *sc.robot;
  const motion::MotionModel& motion = *sc.motion;
  const robot::CollisionModel& collision = *sc.collision;
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  std::ofstream csv(out_dir + "/run.csv");
  if (!csv) throw InputError(out_dir + ": cannot write run.csv there");

  predict::SimulatorWorkspace workspace = simulator.createWorkspace();
  predict::SimulationState state = simulator.initialState(sc.initial_q, workspace);
  robot::CollisionData distances = collision.createData();
  risk::HandTracker tracker(sc.tracker);
  std::mt19937 rng(sc.hand.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Eigen::Vector3d> hand_future, object_future(sc.risk_horizon_steps);

  // Header: named columns (DESIGN: every output names its columns).
  csv << "t";
  for (const std::string& joint : robot.jointNames()) csv << ",q_" << joint;
  for (const auto& mp : motion.mps()) csv << ",a_" << mp.name;
  for (const auto& skill : motion.skills()) csv << ",a_skill_" << skill.name;
  for (const auto& mp : motion.mps()) csv << ",g_" << mp.name;
  for (const auto& neuron : motion.neurons())
    csv << ",u_" << motion.skills()[neuron.parent].name << "_"
        << (neuron.child.kind == motion::NodeRef::Kind::Mp ? motion.mps()[neuron.child.index].name
                                                            : motion.skills()[neuron.child.index].name);
  csv << ",risk,active_reaction";
  for (const auto& object : collision.environment())
    for (const char* field : {"_x", "_y", "_z", "_qw", "_qx", "_qy", "_qz"}) csv << "," << object.name << field;
  csv << ",hand_tracked_x,hand_tracked_y,hand_tracked_z,min_distance,closest_pair,optimized\n";
  csv << std::setprecision(6);

  RunSummary summary;
  summary.scenario = sc.name;
  summary.mode = mode == RunMode::Reactive ? "reactive" : "optimized";
  std::unique_ptr<horizon::BlockPlanner> planner;
  if (mode == RunMode::Optimized) planner = std::make_unique<horizon::BlockPlanner>(sc);
  const horizon::BlockPlan* plan = nullptr;
  int block_start = 0;
  summary.min_distance_m = std::numeric_limits<double>::infinity();
  summary.min_joint_limit_margin_rad = std::numeric_limits<double>::infinity();
  const int steps = static_cast<int>(std::lround(sc.duration / sc.dt));
  bool risky = false;
  double last_risky = -1.0;
  // Grasp and release times are those of the target's object (else the first graspable's).
  const int tracked_object = sc.target ? sc.target->object
                                       : (simulator.graspables().empty() ? -1 : simulator.graspables().front().object);
  std::vector<double> step_times;
  step_times.reserve(static_cast<std::size_t>(std::lround(sc.duration / sc.dt)));
  for (int k = 0; k < steps; ++k) {
    const double t = k * sc.dt;
    // The human hand: truth for the world, a noisy (or missing) sample for the tracker.
    double rho = 0.0;
    if (sc.hand.present) {
      Eigen::Vector3d sample;
      if (sc.hand.samples_are_tracked) {
        sample = sc.hand.sampleAt(t);
      } else {
        const Eigen::Vector3d truth = sc.hand.positionAt(t);
        state.world.object_pose[sc.hand_object].translation() = truth;
        sample = truth + sc.hand.noise * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
        if (sc.hand.inDropout(t)) sample.setConstant(std::numeric_limits<double>::quiet_NaN());
      }
      if (sc.hand.samples_are_tracked && sample.allFinite()) state.world.object_pose[sc.hand_object].translation() = sample;
      tracker.step(sc.dt, sample);
      if (tracker.initialized()) {
        tracker.predictTrajectory(sc.risk_horizon_steps, sc.dt, hand_future);
        for (const predict::Graspable& g : simulator.graspables()) {
          std::fill(object_future.begin(), object_future.end(), state.world.object_pose[g.object].translation());
          rho = std::max(rho, risk::calcRisk(object_future, hand_future, sc.risk));
        }
      }
    }

    if (planner && k % sc.block_steps == 0) {  // the next block: predicted and optimized from here
      plan = &planner->plan(state, rho);
      block_start = k;
      summary.blocks.push_back({state.t, plan->result.sweeps, plan->result.accepted, plan->result.converged, plan->warm_started,
                                plan->prediction_ms, plan->optimization_ms, plan->prior_objective, plan->result.initial_objective,
                                plan->result.objective});
    }
    const auto started = std::chrono::steady_clock::now();
    if (plan)
      simulator.stepTo(state, rho, plan->q(k - block_start + 1), workspace);
    else
      simulator.step(state, rho, workspace);
    step_times.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - started).count());
    const ode::AdvanceStats& advance = workspace.last_advance;
    summary.ode_steps += advance.steps;
    summary.ode_rhs_evaluations += advance.rhs_evaluations;
    summary.ode_jacobian_evaluations += advance.jacobian_evaluations;

    // Evaluation (not timed): exact distances below 0.2 m, limits, grasp events, reactions.
    for (std::size_t o = 0; o < state.world.object_pose.size(); ++o) distances.object_pose[o] = state.world.object_pose[o];
    collision.calcDistances(workspace.kinematics, distances, 0.2);
    double min_distance = std::numeric_limits<double>::infinity();
    int closest_pair = -1;
    for (std::size_t p = 0; p < distances.pair.size(); ++p)
      if (distances.pair[p].distance < min_distance) min_distance = distances.pair[p].distance, closest_pair = static_cast<int>(p);
    summary.min_distance_m = std::min(summary.min_distance_m, min_distance);
    summary.penetration_steps += min_distance < 0.0;
    summary.min_joint_limit_margin_rad = std::min(summary.min_joint_limit_margin_rad, jointLimitMargin(robot, state.q));
    if (tracked_object >= 0) {
      if (state.world.grasped[tracked_object] && summary.grasp_time_s < 0) summary.grasp_time_s = state.t;
      if (!state.world.grasped[tracked_object] && summary.grasp_time_s >= 0 && summary.release_time_s < 0)
        summary.release_time_s = state.t;
    }
    std::string active = "none";
    double strongest = 0.5;
    for (const int skill : sc.reaction_skills)
      if (workspace.motion.skill_activation[skill] > strongest)
        strongest = workspace.motion.skill_activation[skill], active = motion.skills()[skill].name;
    // A disturbance starts when the risk exceeds 0.5 and ends when it has stayed below 0.25 for
    // 0.5 s (tracking noise makes the predicted risk flicker).
    if (rho > 0.5 && !risky) summary.reactions.push_back({"none", state.t, -1.0});
    if (rho > 0.5) risky = true, last_risky = state.t;
    if (rho > 0.25) last_risky = state.t;
    if (risky && state.t - last_risky >= 0.5) risky = false;
    if (!summary.reactions.empty() && summary.reactions.back().t_start < 0 && active != "none") {
      summary.reactions.back().name = active;
      summary.reactions.back().t_start = state.t;
    }

    csv << state.t;
    for (int i = 0; i < robot.dof(); ++i) csv << "," << state.q[i];
    for (const double a : workspace.motion.mp_activation) csv << "," << a;
    for (const double a : workspace.motion.skill_activation) csv << "," << a;
    for (const double g : workspace.motion.mp_g) csv << "," << g;
    for (int e = 0; e < motion.numNeurons(); ++e) csv << "," << state.motion[e];
    csv << "," << rho << "," << active;
    for (const auto& pose : state.world.object_pose) {
      const Eigen::Quaterniond rotation(pose.linear());
      csv << "," << pose.translation().x() << "," << pose.translation().y() << "," << pose.translation().z() << ","
          << rotation.w() << "," << rotation.x() << "," << rotation.y() << "," << rotation.z();
    }
    const Eigen::Vector3d tracked = tracker.initialized() ? tracker.position() : Eigen::Vector3d::Constant(NAN);
    csv << "," << tracked.x() << "," << tracked.y() << "," << tracked.z() << "," << min_distance << ","
        << (closest_pair >= 0 ? collision.pairName(closest_pair) : std::string("none")) << "," << (plan ? 1 : 0) << "\n";
  }
  summary.steps = steps;
  summary.duration_s = steps * sc.dt;
  if (sc.target) summary.place_error_m = (state.world.object_pose[sc.target->object].translation() - sc.target->position).norm();
  summary.step_time_median_us = percentile(step_times, 0.5);
  summary.step_time_p99_us = percentile(step_times, 0.99);
  std::ofstream(out_dir + "/summary.json") << summaryJson(summary) << "\n";
  return summary;
}

std::string summaryJson(const RunSummary& s) {
  nlohmann::ordered_json out;
  out["scenario"] = s.scenario;
  out["mode"] = s.mode;
  out["duration_s"] = s.duration_s;
  out["steps"] = s.steps;
  out["place_error_m"] = s.place_error_m >= 0 ? nlohmann::ordered_json(s.place_error_m) : nlohmann::ordered_json(nullptr);
  out["reactions"] = nlohmann::ordered_json::array();
  for (const Reaction& r : s.reactions)
    out["reactions"].push_back({{"name", r.name},
                                {"t_risk", r.t_risk},
                                {"t_start", r.t_start >= 0 ? nlohmann::ordered_json(r.t_start) : nlohmann::ordered_json(nullptr)}});
  out["min_distance_m"] = s.min_distance_m;
  out["min_joint_limit_margin_rad"] = s.min_joint_limit_margin_rad;
  out["penetration_steps"] = s.penetration_steps;
  out["step_time_us"] = {{"median", s.step_time_median_us}, {"p99", s.step_time_p99_us}};
  out["grasp_time_s"] = s.grasp_time_s >= 0 ? nlohmann::ordered_json(s.grasp_time_s) : nlohmann::ordered_json(nullptr);
  out["release_time_s"] = s.release_time_s >= 0 ? nlohmann::ordered_json(s.release_time_s) : nlohmann::ordered_json(nullptr);
  out["ode"] = {{"steps", s.ode_steps}, {"rhs_evaluations", s.ode_rhs_evaluations}, {"jacobian_evaluations", s.ode_jacobian_evaluations}};
  if (!s.blocks.empty()) {
    std::vector<double> times, sweeps, decrease;
    nlohmann::ordered_json blocks = nlohmann::ordered_json::array();
    for (const BlockRecord& b : s.blocks) {
      times.push_back(b.optimization_ms);
      sweeps.push_back(b.sweeps);
      decrease.push_back(b.prior_objective > 0 ? 1.0 - b.objective / b.prior_objective : 0.0);
      blocks.push_back({{"t", b.t}, {"sweeps", b.sweeps}, {"accepted", b.accepted}, {"converged", b.converged},
                        {"warm_started", b.warm_started}, {"prediction_ms", b.prediction_ms}, {"optimization_ms", b.optimization_ms},
                        {"objective_prior", b.prior_objective}, {"objective_initial", b.initial_objective}, {"objective", b.objective}});
    }
    out["optimizer"] = {{"blocks", s.blocks.size()},
                        {"sweeps_median", percentile(sweeps, 0.5)},
                        {"optimization_ms_median", percentile(times, 0.5)},
                        {"optimization_ms_max", percentile(times, 1.0)},
                        {"relative_decrease_median", percentile(decrease, 0.5)},
                        {"per_block", blocks}};
  }
  return out.dump(2);
}

}  // namespace rhomp::run
