/// The candy scenarios and the reaching scenario, run with the MP layer alone and optimized.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "run/closed_loop_run.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

run::RunSummary runScenario(const std::string& file, const std::string& out, run::RunMode mode = run::RunMode::Reactive,
                            plant::PlantKind plant = plant::PlantKind::Dynamic) {
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath(file));
  return run::runClosedLoop(s, {mode, plant, false}, out);
}

}  // namespace

// RunOptions::observe sees every control step's start: the state at t = k dt and the risk.
TEST(ReactiveRun, ObserverSeesEveryStepsStartState) {
  const test::TempFile dir("keep", "");
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  run::RunOptions options;
  options.plant = plant::PlantKind::Kinematic;
  int calls = 0;
  double max_risk = 0.0;
  options.observe = [&](int k, const predict::SimulationState& state, double risk) {
    EXPECT_EQ(k, calls);
    EXPECT_NEAR(state.t, k * s.dt, 1e-9);
    max_risk = std::max(max_risk, risk);
    ++calls;
  };
  const run::RunSummary summary = run::runClosedLoop(s, options, dir.dir());
  EXPECT_EQ(calls, summary.steps);
  EXPECT_GT(max_risk, 0.5) << "the hand reaches for the cup three times";
}

TEST(ReactiveRun, UndisturbedCandyPlacesTheCupWithoutPenetration) {
  const test::TempFile dir("keep", "");
  const run::RunSummary summary = runScenario("models/scenarios/candy-undisturbed.yaml", dir.dir());
  EXPECT_LT(summary.place_error_m, 0.02);
  EXPECT_EQ(summary.penetration_steps, 0);
  EXPECT_GT(summary.min_distance_m, 0.0);
  EXPECT_GT(summary.grasp_time_s, 0.0);
  EXPECT_GT(summary.release_time_s, summary.grasp_time_s);
  EXPECT_TRUE(summary.reactions.empty());
  // The outputs: a header naming every column and one row per step; the summary.
  std::ifstream csv(dir.dir() + "/run.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* column : {"t,", "q_r_elbow", "a_r_grasp", "u_main_pick_and_place", "risk", "active_reaction", "cup_x",
                             "cup_qw", "human_hand_x", "hand_tracked_x", "min_distance", "closest_pair"})
    EXPECT_NE(header.find(column), std::string::npos) << column;
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, summary.steps);
  std::ifstream json(dir.dir() + "/summary.json");
  const std::string text((std::istreambuf_iterator<char>(json)), {});
  for (const char* key : {"\"scenario\"", "\"mode\"", "\"duration_s\"", "\"steps\"", "\"place_error_m\"", "\"reactions\"",
                          "\"min_distance_m\"", "\"min_joint_limit_margin_rad\"", "\"penetration_steps\"", "\"step_time_us\"",
                          "\"median\"", "\"p99\""})
    EXPECT_NE(text.find(key), std::string::npos) << key;
}

TEST(ReactiveRun, DisturbedCandyReactsThreeTimesInTheRightPhases) {
  const test::TempFile dir("keep", "");
  const run::RunSummary summary = runScenario("models/scenarios/candy.yaml", dir.dir());
  ASSERT_EQ(summary.reactions.size(), 3u);
  // 1: before the grasp, the cup on the right: cover it with the right hand.
  EXPECT_EQ(summary.reactions[0].name, "cover_right");
  EXPECT_LT(summary.reactions[0].t_start, summary.grasp_time_s);
  // 2: while carrying it: retract.
  EXPECT_EQ(summary.reactions[1].name, "retract");
  EXPECT_GT(summary.reactions[1].t_start, summary.grasp_time_s);
  EXPECT_LT(summary.reactions[1].t_start, summary.release_time_s);
  // 3: after placing it in the middle: cover it with the left hand.
  EXPECT_EQ(summary.reactions[2].name, "cover_left");
  EXPECT_GT(summary.reactions[2].t_start, summary.release_time_s);
  for (const run::Reaction& r : summary.reactions)
    EXPECT_LT(r.t_start - r.t_risk, 1.0) << r.name << " should start within a second of the risk";
  EXPECT_LT(summary.place_error_m, 0.02);
  EXPECT_EQ(summary.penetration_steps, 0);
}

TEST(ReactiveRun, ReachingOnAnotherArmConverges) {
  const test::TempFile dir("keep", "");
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/reach-iiwa.yaml"));
  const run::RunSummary summary = run::runClosedLoop(s, {}, dir.dir());
  EXPECT_EQ(summary.steps, 320);
  EXPECT_GT(summary.min_joint_limit_margin_rad, 0.0);
  // The flange ends at target_b (the same steps again: the run is deterministic).
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  for (int k = 0; k < static_cast<int>(s.duration / s.dt); ++k) s.simulator->step(state, 0.0, ws);
  const Eigen::Vector3d flange = ws.kinematics.link_pose[s.robot->linkIndex("iiwa_link_ee")].translation();
  EXPECT_LT((flange - state.world.object_pose[s.collision->objectIndex("target_b")].translation()).norm(), 0.005);
}

namespace {

/// A turntable (continuous joint, no <limit> element, as Atlas' hokuyo_joint) carrying an arm
/// (revolute), with capsules and a box nearby; the joint MP turns the table from -3.0 to 3.0 rad.
constexpr const char* kTurntableUrdf = R"(<robot name="turntable">
  <link name="base"><collision><geometry><box size="0.3 0.3 0.1"/></geometry></collision></link>
  <link name="table"><inertial><mass value="2"/><inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><capsule radius="0.04" length="0.1"/></geometry></collision></link>
  <link name="arm"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.2 0 0" rpy="0 1.5708 0"/><geometry><capsule radius="0.03" length="0.3"/></geometry></collision></link>
  <joint name="turn" type="continuous"><parent link="base"/><child link="table"/><origin xyz="0 0 0.05"/><axis xyz="0 0 1"/></joint>
  <joint name="lift" type="revolute"><parent link="table"/><child link="arm"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="50" velocity="3"/></joint>
</robot>)";

constexpr const char* kTurntableScenario = R"(name: turntable
robot:
  urdf: turntable.urdf
  initial: {turn: -3.0, lift: 0.3}
objects:
  - {name: post, shape: box, size: [0.1, 0.1, 0.6], position: [0.0, 0.6, 0.3]}
parameters:
  duration: 3.0
mps:
  - name: turn_to
    task: {type: joints, joints: [turn]}
    goal: [3.0]
    gain: 2.0
skills:
  - name: main
    children:
      - {node: turn_to, excitation: 2.5}
)";

/// The last row's value of `column` in run.csv.
double lastValue(const std::string& run_csv, const std::string& column) {
  std::ifstream stream(run_csv);
  std::string header, line, last;
  std::getline(stream, header);
  while (std::getline(stream, line))
    if (!line.empty()) last = line;
  std::stringstream names(header), values(last);
  for (std::string name, value; std::getline(names, name, ',') && std::getline(values, value, ',');)
    if (name == column) return std::stod(value);
  ADD_FAILURE() << column << " not in " << run_csv;
  return std::nan("");
}

}  // namespace

TEST(ContinuousJoint, TurnsTheShortWayThroughPiInEveryModeAndPlant) {
  const test::TempFile urdf("turntable.urdf", kTurntableUrdf);
  std::ofstream(std::filesystem::path(urdf.dir()) / "turntable.yaml") << kTurntableScenario;
  const scenario::Scenario s = scenario::loadScenario(urdf.dir() + "/turntable.yaml");
  ASSERT_TRUE(std::isinf(s.robot->upperLimits()[s.robot->jointIndex("turn")]));
  ASSERT_FALSE(s.collision->pairs().empty());
  for (const run::RunMode mode : {run::RunMode::Reactive, run::RunMode::Optimized, run::RunMode::Rho})
    for (const plant::PlantKind plant : {plant::PlantKind::Kinematic, plant::PlantKind::Dynamic}) {
      const std::string where = std::string(run::toString(mode)) + "/" + plant::toString(plant);
      const test::TempFile out("keep", "");
      const run::RunSummary summary = run::runClosedLoop(s, {mode, plant, false}, out.dir());
      EXPECT_EQ(summary.steps, 120) << where;
      // 3.0 - 2 pi = -3.283: 0.283 rad past -pi, not 6 rad the long way round.
      const double turn = lastValue(out.dir() + "/run.csv", "q_turn");
      EXPECT_NEAR(turn, 3.0 - 2.0 * M_PI, 0.02) << where;
      EXPECT_TRUE(std::isfinite(lastValue(out.dir() + "/run.csv", "q_lift"))) << where;
      EXPECT_EQ(summary.penetration_steps, 0) << where;
    }
}

// Third-party arms with mesh collision (convex hulls) and a human approach: every mode withdraws
// when the hand comes near target_b and still ends at it (the UR10's flange, the Panda's point
// between its finger tips).
TEST(ThirdPartyArm, Ur10AndPandaReachPastTheHumanInEveryMode) {
  for (const auto& [file, tool, point] :
       {std::tuple<const char*, const char*, Eigen::Vector3d>{"models/scenarios/reach-avoid-ur10.yaml", "ee_link", Eigen::Vector3d::Zero()},
        {"models/scenarios/reach-avoid-panda.yaml", "panda_hand", Eigen::Vector3d(0, 0, 0.1034)}}) {
    scenario::Scenario s = scenario::loadScenario(test::sourcePath(file));
    ASSERT_FALSE(s.collision->pairs().empty());
    const int ee = s.robot->linkIndex(tool);
    const Eigen::Vector3d target = s.collision->environment()[s.collision->objectIndex("target_b")].pose.translation();
    for (const run::RunMode mode : {run::RunMode::Reactive, run::RunMode::Optimized, run::RunMode::Rho}) {
      const test::TempFile out("keep", "");
      const run::RunSummary summary = run::runClosedLoop(s, {mode, plant::PlantKind::Kinematic, false}, out.dir());
      const char* where = run::toString(mode);
      EXPECT_EQ(summary.penetration_steps, 0) << where;
      ASSERT_EQ(summary.reactions.size(), 1u) << where;
      EXPECT_EQ(summary.reactions[0].name, "withdraw") << where;
      EXPECT_GT(summary.reactions[0].t_start, summary.reactions[0].t_risk) << where;
      Eigen::VectorXd q(s.robot->dof());
      for (int i = 0; i < s.robot->dof(); ++i)
        q[i] = lastValue(out.dir() + "/run.csv", "q_" + s.robot->jointNames()[static_cast<std::size_t>(i)]);
      robot::KinematicsData kinematics = s.robot->createData();
      s.robot->calcKinematics(kinematics, q);
      EXPECT_LT((s.robot->linkPose(kinematics, ee) * point - target).norm(), 0.01) << where << " " << file;
    }
  }
}

// A hand without fingers grasps by attachment: the UR10's flange (a suction cup) takes the part
// when the carry MP comes on at it and lets go when the retreat MP does.
TEST(ThirdPartyArm, Ur10CarriesAPartByAttachment) {
  const std::string ur10 = test::sourcePath("models/robots/third_party/ur10_robot.urdf");
  const test::TempFile file("suction.yaml", "robot:\n  urdf: " + ur10 + R"(
  initial: {shoulder_lift_joint: -1.2, elbow_joint: 1.5, wrist_1_joint: -1.9, wrist_2_joint: -1.57}
objects:
  - {name: part, shape: box, size: [0.06, 0.06, 0.06], position: [0.7, 0.45, 0.35]}
  - {name: place, shape: sphere, radius: 0.01, position: [0.7, -0.45, 0.35]}
collision:
  exclude: [[wrist_3_link, part], [wrist_2_link, part], [ee_link, place], [wrist_3_link, place], [wrist_2_link, place], [part, place]]
graspables:
  - {object: part, hand: ee_link, object_point: [-0.03, 0, 0], attach_mp: carry, release_mp: retreat}
target: {object: part, position: [0.7, -0.45, 0.35]}
parameters:
  duration: 8.0
  integrator: {method: cvode_bdf}
  rmrc: {lambda: 0.001, alpha: 0.002}
mps:
  - {name: approach, task: {type: position, link: ee_link, reference: part}, goal: [-0.03, 0, 0], gain: 2.0, distance_scale: 0.1}
  - {name: carry, task: {type: position, link: ee_link, reference: place}, goal: [-0.03, 0, 0], gain: 1.5, distance_scale: 0.1}
  - {name: retreat, task: {type: position, link: ee_link, reference: place}, goal: [-0.2, 0, 0.1], gain: 2.0, distance_scale: 0.1}
skills:
  - name: main
    goal: retreat
    children:
      - {node: approach, excitation: 2.5, inhibition: {carry: 5.0, retreat: 5.0}}
      - {node: carry, excitation: 1.2, goal_distance: {approach: 1.2}, inhibition: {retreat: 5.0}}
      - {node: retreat, excitation: 1.2, goal_distance: {carry: 1.2}}
)");
  const scenario::Scenario s = scenario::loadScenario(file.path());
  ASSERT_EQ(s.simulator->graspables().size(), 1u);
  EXPECT_TRUE(s.simulator->graspables()[0].grasp_joints.empty());
  for (const run::RunMode mode : {run::RunMode::Reactive, run::RunMode::Rho}) {
    const test::TempFile out("keep", "");
    const run::RunSummary summary = run::runClosedLoop(s, {mode, plant::PlantKind::Kinematic, false}, out.dir());
    const char* where = run::toString(mode);
    EXPECT_GT(summary.grasp_time_s, 1.0) << where;  // not before the flange is at the part
    EXPECT_GT(summary.release_time_s, summary.grasp_time_s + 1.0) << where;
    EXPECT_LT(summary.place_error_m, 0.02) << where;
    EXPECT_EQ(summary.penetration_steps, 0) << where;
  }
}

TEST(KinematicPrediction, LeavesTheCallersStateAndCarriesTheObject) {
  // Predict 3 s from just before the grasp of the undisturbed run: the cup is picked up in the
  // prediction, moves with the hand, and the caller's state is untouched.
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  for (int k = 0; k < 160; ++k) s.simulator->step(state, 0.0, ws);  // 4 s
  const predict::SimulationState before = state;
  const int cup = s.collision->objectIndex("cup");
  ASSERT_FALSE(state.world.grasped[cup]);
  const predict::Prediction prediction = s.simulator->predict(state, 120, 0.0, ws);
  EXPECT_EQ(state.q, before.q);
  EXPECT_EQ(state.motion, before.motion);
  EXPECT_EQ(state.t, before.t);
  EXPECT_FALSE(state.world.grasped[cup]);
  EXPECT_TRUE(prediction.final_state.world.grasped[cup]);
  EXPECT_EQ(prediction.q.cols(), 120);
  EXPECT_EQ(prediction.activation.rows(), static_cast<Eigen::Index>(s.motion->mps().size()));
  const Eigen::Matrix3Xd& cup_path = prediction.object_position[cup];
  EXPECT_GT(cup_path.col(119).z() - cup_path.col(0).z(), 0.05) << "the grasped cup should be lifted";
  EXPECT_EQ(prediction.q.col(0), before.q);
  for (std::size_t o = 0; o < state.world.object_pose.size(); ++o)
    EXPECT_TRUE(state.world.object_pose[o].isApprox(before.world.object_pose[o], 0.0));
  EXPECT_EQ(state.world.carried_by, before.world.carried_by);
  // The same steps taken for real give the same trajectory (prediction = simulation).
  for (int k = 0; k < 119; ++k) s.simulator->step(state, 0.0, ws);
  EXPECT_LT((state.q - prediction.q.col(119)).norm(), 1e-12);
  s.simulator->step(state, 0.0, ws);
  EXPECT_LT((state.q - prediction.final_state.q).norm(), 1e-12);
}

TEST(OptimizedRun, DisturbedCandyPlacesTheCupWithoutPenetrationAndLowersEveryBlocksObjective) {
  const test::TempFile dir("keep", "");
  const run::RunSummary summary = runScenario("models/scenarios/candy.yaml", dir.dir(), run::RunMode::Optimized);
  EXPECT_EQ(summary.penetration_steps, 0);
  EXPECT_GT(summary.min_distance_m, 0.0);
  EXPECT_LT(summary.place_error_m, 0.02);
  EXPECT_GT(summary.release_time_s, summary.grasp_time_s);
  EXPECT_GT(summary.min_joint_limit_margin_rad, 0.0) << "the joint-limit cost keeps the optimized joints off their limits";
  // One block per T_s = 40 steps of the 36 s run, each starting at the prior or better.
  ASSERT_EQ(summary.blocks.size(), 36u);
  for (const run::BlockRecord& block : summary.blocks) {
    EXPECT_LE(block.initial_objective, block.prior_objective) << block.t;
    EXPECT_LT(block.objective, block.initial_objective) << block.t;
    EXPECT_GT(block.sweeps, 0);
    // A lower J moved the joints off the prior; the arms hang within the collision margin of the
    // torso (about 35 mm), so every candy prior touches the collision cost.
    EXPECT_GT(block.intervention_rad, 0.0) << block.t;
    EXPECT_TRUE(block.prior_touches_cost) << block.t;
  }
  std::ifstream json(dir.dir() + "/summary.json");
  const std::string text((std::istreambuf_iterator<char>(json)), {});
  for (const char* key : {"\"optimizer\"", "\"per_block\"", "\"optimization_ms\"", "\"objective_prior\"", "\"objective\"",
                          "\"intervention\"", "\"prior_touches_no_cost\"", "\"intervention_rad\""})
    EXPECT_NE(text.find(key), std::string::npos) << key;
}

TEST(RhoRun, SimulatedClockRepeatsBitForBitAndTakesTheInterruptionPath) {
  // The first 4 s of the candy run: the hand reaches for the cup from 1 s on.
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  s.duration = 4.0;
  const test::TempFile first("keep", ""), second("keep", "");
  const run::RunOptions options{run::RunMode::Rho, plant::PlantKind::Dynamic, false};
  const run::RunSummary summary = run::runClosedLoop(s, options, first.dir());
  run::runClosedLoop(s, options, second.dir());
  const std::string csv = test::readFile(first.dir() + "/run.csv");
  EXPECT_EQ(csv.size(), test::readFile(second.dir() + "/run.csv").size());
  EXPECT_TRUE(csv == test::readFile(second.dir() + "/run.csv")) << "two simulated-clock runs differ";

  // The disturbance dropped the running optimization; the kinematic prediction took over one
  // step later, and the block after it was optimized again.
  ASSERT_EQ(summary.reactions.size(), 1u);
  EXPECT_EQ(summary.reactions[0].name, "cover_right");
  EXPECT_DOUBLE_EQ(summary.reactions[0].latency_ms, 1000.0 * s.dt);
  EXPECT_GT(summary.reactions[0].compute_ms, 0.0);  // measured (its size is the benchmarks', not a test's)
  EXPECT_EQ(summary.interruptions, 1);
  std::size_t reaction = 0;
  while (reaction < summary.blocks.size() && summary.blocks[reaction].source != "reaction") ++reaction;
  ASSERT_LT(reaction + 1, summary.blocks.size());
  EXPECT_NEAR(summary.blocks[reaction].t, summary.reactions[0].t_risk + s.dt, 1e-9);
  EXPECT_EQ(summary.blocks[reaction + 1].source, "optimized");
  ASSERT_EQ(s.receding_horizon.resume_steps, 0);  // the default: a reaction predicts T_s / 4 steps
  EXPECT_NEAR(summary.blocks[reaction + 1].t, summary.blocks[reaction].t + (s.block_steps / 4) * s.dt, 1e-9);
  for (const run::BlockRecord& block : summary.blocks) EXPECT_LT(block.join_gap, 1e-4) << block.t;
}

TEST(RhoRun, DisturbedCandyPlacesTheCupWithoutPenetrationReactingWithinOneStep) {
  const test::TempFile dir("keep", "");
  const run::RunSummary summary = runScenario("models/scenarios/candy.yaml", dir.dir(), run::RunMode::Rho);
  EXPECT_EQ(summary.penetration_steps, 0);
  EXPECT_GT(summary.min_distance_m, 0.0);
  EXPECT_LT(summary.place_error_m, 0.02);
  EXPECT_GT(summary.release_time_s, summary.grasp_time_s);
  // The three reaches get their three reactions. A reaction ends once the risk falls, so a hand
  // that waits near the path may be detected again (tracking noise lifts the risk): the same
  // reaction once more.
  std::vector<std::string> names;
  for (const run::Reaction& r : summary.reactions) {
    if (names.empty() || names.back() != r.name) names.push_back(r.name);
    EXPECT_DOUBLE_EQ(r.latency_ms, 25.0) << r.name;
    EXPECT_LT(r.t_start - r.t_risk, 1.0) << r.name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"cover_right", "retract", "cover_left"}));
  EXPECT_EQ(summary.interruptions, static_cast<int>(summary.reactions.size()));
  EXPECT_GE(summary.optimized_fraction_outside_disturbances, 0.9);
  // Joins: the commanded positions continue (the EKS's start clamp holds x_0 within 1e-4).
  for (const run::BlockRecord& block : summary.blocks) EXPECT_LT(block.join_gap, 1e-4) << block.t;
  // The dynamic plant follows the commands to within a hundredth of a radian or so.
  EXPECT_LT(summary.tracking_error_rad, 0.05);
  EXPECT_GT(summary.peak_effort_ratio, 0.0);
  const std::string json = test::readFile(dir.dir() + "/summary.json");
  for (const char* key : {"\"reaction_latency_ms\"", "\"optimized_fraction\"", "\"interruptions\"", "\"max_joint_velocity_jump\"",
                          "\"tracking_error_rad\"", "\"peak_effort_ratio\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
}

TEST(RhoRun, WallClockMeasuresTheReactionLatency) {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  s.duration = 2.0;  // the first disturbance is detected at about 1.4 s
  const test::TempFile dir("keep", "");
  const run::RunSummary summary = run::runClosedLoop(s, {run::RunMode::Rho, plant::PlantKind::Kinematic, true}, dir.dir());
  EXPECT_TRUE(summary.realtime);
  ASSERT_EQ(summary.reactions.size(), 1u);
  EXPECT_GT(summary.reactions[0].latency_ms, 0.0);  // measured: about one control step
  EXPECT_NE(test::readFile(dir.dir() + "/summary.json").find("\"clock\": \"wall\""), std::string::npos);
}

TEST(RhoRun, WallClockInterruptsALateOptimizationAtItsDeadline) {
  // Blocks of 4 steps (100 ms) leave an optimization 2 steps (50 ms) before its deadline: far
  // less than the 20 sweeps of about 20 ms each the EKS may take on 80 steps.
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  s.block_steps = 4;
  s.duration = 1.0;
  const test::TempFile dir("keep", "");
  const run::RunSummary summary = run::runClosedLoop(s, {run::RunMode::Rho, plant::PlantKind::Kinematic, true}, dir.dir());
  // Ten blocks of 4 steps; fewer where a worker missed even its deadline (a slow machine, a
  // sanitizer build): then the block before runs the lead steps longer and a "late" one follows.
  ASSERT_GE(summary.blocks.size(), 2u);
  ASSERT_LE(summary.blocks.size(), 10u);
  int late = 0;
  for (const run::BlockRecord& block : summary.blocks) {
    late += block.deadline_interrupted || block.source == "predicted" || block.source == "late";
    EXPECT_LT(block.join_gap, 1e-4) << block.t;
  }
  EXPECT_GT(late, 0);
}

TEST(OptimizedRun, NeedsAHorizonLongerThanABlock) {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/reach-iiwa.yaml"));
  s.horizon_steps = s.block_steps;
  const test::TempFile dir("keep", "");
  try {
    run::runClosedLoop(s, {run::RunMode::Optimized}, dir.dir());
    FAIL() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("horizon_steps"), std::string::npos) << error.what();
  }
}

TEST(OptimizedRun, UnknownModeIsNamed) {
  try {
    run::parseRunMode("mpc");
    FAIL() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("'mpc'"), std::string::npos) << error.what();
  }
}

// The candy behaviour on the Romeo humanoid (candy-romeo.yaml: its own robot section, a grasp by
// attachment). 11 s reach the first reaction (cover the cup at 1.8 s), the pregrasp and the grasp
// (about 9.2 s); the optimized and rho modes run the first 2.5 s.
TEST(ThirdPartyHumanoid, RomeoRunsTheCandyBehaviourInEveryMode) {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-romeo.yaml"));
  EXPECT_EQ(s.robot->dof(), 31);
  s.duration = 11.0;
  const test::TempFile reactive_out("keep", "");
  const run::RunSummary reactive = run::runClosedLoop(s, {run::RunMode::Reactive, plant::PlantKind::Kinematic, false},
                                                      reactive_out.dir());
  ASSERT_FALSE(reactive.reactions.empty());
  EXPECT_EQ(reactive.reactions[0].name, "cover_right");
  EXPECT_GT(reactive.grasp_time_s, 5.0);  // after the pregrasp, not at the start
  EXPECT_EQ(reactive.penetration_steps, 0);
  EXPECT_GT(reactive.min_distance_m, 0.0);
  s.duration = 2.5;
  for (const run::RunMode mode : {run::RunMode::Optimized, run::RunMode::Rho}) {
    const test::TempFile out("keep", "");
    const run::RunSummary summary = run::runClosedLoop(s, {mode, plant::PlantKind::Kinematic, false}, out.dir());
    const char* where = run::toString(mode);
    EXPECT_EQ(summary.penetration_steps, 0) << where;
    ASSERT_FALSE(summary.reactions.empty()) << where;
    EXPECT_EQ(summary.reactions[0].name, "cover_right") << where;
  }
}
