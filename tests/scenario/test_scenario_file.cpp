/// Malformed scenarios: each error names the file, the key path and the value.

#include <filesystem>
#include <fstream>
#include <limits>
#include <tuple>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "common/pose.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using rhomp::scenario::loadScenario;

namespace {

/// A small valid scenario for the iiwa; `replace` substitutes one line to break it.
/// `text` with the first `from` replaced by `to` (a failure if there is none).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string scenarioText(const std::string& from = "", const std::string& to = "") {
  std::string text = std::string("robot:\n  urdf: ") + RHOMP_SOURCE_DIR + "/models/robots/third_party/iiwa14_no_collision.urdf\n" +
                     "objects:\n  - {name: target, shape: sphere, radius: 0.02, position: [0.5, 0.2, 0.5]}\n"
                     "collision: {enabled: false}\n"
                     "parameters:\n  dt: 0.025\n  integrator: {method: rk4}\n"
                     "mps:\n  - name: reach\n    task: {type: position, link: iiwa_link_ee, reference: target}\n"
                     "    goal: [0, 0, 0]\n"
                     "skills:\n  - name: main\n    children:\n      - {node: reach, excitation: 2.5}\n";
  return from.empty() ? text : replaced(text, from, to);
}

std::string loadErrorOfFile(const std::string& path) {
  try {
    loadScenario(path);
  } catch (const rhomp::InputError& error) {
    return error.what();
  }
  return "";
}

std::string loadError(const std::string& text) {
  const rhomp::test::TempFile file("scenario.yaml", text);
  return loadErrorOfFile(file.path());
}

/// Loading `text` with `from` replaced by `to` fails with a message that names the file and holds `expected`.
void expectErrorIn(const std::string& text, const std::string& from, const std::string& to, const std::string& expected) {
  const std::string message = loadError(replaced(text, from, to));
  EXPECT_NE(message.find("scenario.yaml:"), std::string::npos) << message;
  EXPECT_NE(message.find(expected), std::string::npos) << "expected '" << expected << "' in: " << message;
}

void expectError(const std::string& from, const std::string& to, const std::string& expected) {
  expectErrorIn(scenarioText(), from, to, expected);
}

}  // namespace

TEST(ScenarioFile, TheValidOneLoads) {
  EXPECT_EQ(loadError(scenarioText()), "");
  EXPECT_EQ(loadError("name: studies/reach\n" + scenarioText()), "");  // results/studies/reach
}

TEST(ScenarioFile, ErrorsNameFileKeyAndValue) {
  expectError("dt: 0.025", "dt: -1", "parameters.dt: expected a positive number, got '-1'");
  expectError("method: rk4", "method: leapfrog", "parameters.integrator.method: unknown integrator 'leapfrog'");
  expectError("link: iiwa_link_ee", "link: iiwa_claw", "mps[0].task.link: unknown link 'iiwa_claw'");
  expectError("reference: target", "reference: moon", "mps[0].task.reference: 'moon' is neither world, an object nor a link");
  expectError("goal: [0, 0, 0]", "goal: [0, 0]", "mps[0].goal: expected a list of 3 numbers, got '[0, 0]'");
  expectError("type: position", "type: teleport", "mps[0].task.type: expected position, orientation, joints, gaze or attachment");
  expectError("{node: reach, excitation: 2.5}", "{node: rech, excitation: 2.5}", "skills[0].children[0].node: unknown MP or skill 'rech'");
  expectError("{node: reach, excitation: 2.5}", "{node: reach, excitation: high}", "skills[0].children[0].excitation: expected a finite number, got 'high'");
  expectError("  dt: 0.025\n", "  dt: 0.025\n  speed: 3\n", "parameters.speed: unknown key");
  expectError("robot:\n", "robots:\n", "robots: unknown key");
  expectError("  dt: 0.025\n", "  dt: 0.025\n  disturbance: {onset_risk: 1.5}\n", "parameters.disturbance.onset_risk: must be below 1");
  expectError("  dt: 0.025\n", "  dt: 0.025\n  disturbance: {onset_risk: 0.5, release_risk: 0.7}\n",
              "parameters.disturbance.release_risk: must not exceed onset_risk");
  expectError("  dt: 0.025\n", "  dt: 0.025\n  receding_horizon: {deadline_margin_steps: 400}\n",
              "parameters.receding_horizon.deadline_margin_steps: must be in [0, block_steps)");
  expectError("  dt: 0.025\n", "  dt: 0.025\n  plant: {natural_frequency_hz: 200}\n", "plant.natural_frequency_hz: must be below");
  expectError("  dt: 0.025\n", "  dt: 0.025\n  plant: {servo_rate: 200}\n", "parameters.plant.servo_rate: unknown key");
  expectError("  dt: 0.025\n", "  dt: 0.025\n  plant: {divergence: {tracking_error: -1}}\n",
              "parameters.plant.divergence.tracking_error: expected a positive number, got '-1'");
  expectError("  dt: 0.025\n", "  dt: 0.025\n  plant: {divergence: {saturation_warning_steps: 0}}\n",
              "parameters.plant.divergence.saturation_warning_steps: must be a positive number of steps");
  expectError("collision: {enabled: false}", "collision: {enabled: false, hull_tolerance: -1}",
              "collision.hull_tolerance: expected a non-negative number, got '-1'");
  expectError("collision: {enabled: false}", "collision: {enabled: false, meshes: blobs}",
              "collision.meshes: expected convex_hull or exact, got 'blobs'");
  expectError("method: rk4", "method: rk4, order: 3", "parameters.integrator.order: only ARKODE's methods take an order, not rk4");
  expectError("method: rk4", "method: arkode_erk, order: 7", "parameters.integrator.order: must be 2 .. 6 or 8 (0: the default, 4) for arkode_erk");
  expectError("  dt: 0.025\n", "  dt: 0.025\n  joint_limits: {margin_fraction: 0.6}\n", "parameters.joint_limits.margin_fraction: must be at most 0.5");
  expectError("robot:\n", "name: ../elsewhere\nrobot:\n", "name: must name a folder under results/");
  expectError("robot:\n", "name: /tmp/x\nrobot:\n", "name: must name a folder under results/");
  expectError("robot:\n", "name: a/../../b\nrobot:\n", "name: must name a folder under results/");
  expectError("method: rk4", "method: arkode_dirk, order: 6", "parameters.integrator.order: must be 2 .. 5 (0: the default, 4) for arkode_dirk");
}

TEST(ScenarioFile, ArkodesMethodsAndTheirOrder) {
  const rhomp::test::TempFile file("scenario.yaml", scenarioText("method: rk4", "method: arkode_erk, order: 5"));
  const rhomp::scenario::Scenario s = loadScenario(file.path());
  EXPECT_EQ(s.integrator.method, rhomp::ode::Method::ArkodeErk);
  EXPECT_EQ(s.integrator.order, 5);
}

TEST(ScenarioFile, MissingFilesAreNamed) {
  const std::string missing_urdf = loadError(scenarioText("iiwa14_no_collision.urdf", "nothing.urdf"));
  EXPECT_NE(missing_urdf.find("scenario.yaml:2: robot.urdf: "), std::string::npos) << missing_urdf;
  EXPECT_NE(missing_urdf.find("nothing.urdf: URDF file not found"), std::string::npos) << missing_urdf;
  try {
    loadScenario("/nonexistent/scenario.yaml");
    FAIL();
  } catch (const rhomp::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/scenario.yaml: file not found"), std::string::npos);
  }
}

TEST(ScenarioFile, HandDisturbanceIsChecked) {
  const std::string base = scenarioText();
  EXPECT_NE(loadError(base + "human_hand:\n  radius: 0.05\n").find("human_hand: give either waypoints or csv"), std::string::npos);
  EXPECT_NE(loadError(base + "human_hand:\n  waypoints: [{t: 1, position: [0, 0, 0]}, {t: 0.5, position: [0, 0, 0]}]\n")
                .find("human_hand.waypoints[1].t: times must increase"),
            std::string::npos);
  const std::string hand = "human_hand:\n  waypoints: [{t: 0, position: [1, 0, 1]}]\n  risk_objects: [";
  EXPECT_NE(loadError(base + hand + "moon]\n").find("human_hand.risk_objects: unknown object 'moon'"), std::string::npos);
  const rhomp::test::TempFile file("scenario.yaml", base + hand + "target]\n");
  EXPECT_EQ(loadScenario(file.path()).hand.risk_objects, std::vector<int>{0});
}

TEST(ScenarioFile, HandFromCsvWithDropouts) {
  const rhomp::test::TempFile csv("hand.csv", "t,x,y,z\n0,1.0,0,1\n0.5,0.9,0,1\n1.0,nan,nan,nan\n1.5,0.7,0,1\n");
  const rhomp::test::TempFile file("scenario.yaml", scenarioText() + "human_hand:\n  csv: " + csv.path() + "\n");
  const rhomp::scenario::Scenario s = loadScenario(file.path());
  ASSERT_TRUE(s.hand.present);
  EXPECT_TRUE(s.hand.samples_are_tracked);
  ASSERT_EQ(s.hand.times.size(), 4u);
  EXPECT_FALSE(s.hand.positions[2].allFinite());  // a dropout row
  EXPECT_NEAR(s.hand.positionAt(0.25).x(), 0.95, 1e-12);
  EXPECT_NEAR(s.hand.sampleAt(0.75).x(), 0.9, 1e-12);       // held: the latest row before 0.75
  EXPECT_FALSE(s.hand.sampleAt(1.2).allFinite());           // the dropout row is in effect
  EXPECT_NEAR(s.hand.sampleAt(1.5).x(), 0.7, 1e-12);
  const rhomp::test::TempFile bad("bad.csv", "0,1,2\n");
  const rhomp::test::TempFile bad_file("scenario.yaml", scenarioText() + "human_hand:\n  csv: " + bad.path() + "\n");
  try {
    loadScenario(bad_file.path());
    FAIL();
  } catch (const rhomp::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("bad.csv:1: expected t,x,y,z"), std::string::npos) << error.what();
  }
}

TEST(ScenarioFile, IncludeCyclesAreReported) {
  const rhomp::test::TempFile a("a.yaml", "include: b.yaml\n");
  std::ofstream(std::filesystem::path(a.dir()) / "b.yaml") << "include: a.yaml\n";
  const std::string message = loadErrorOfFile(a.path());
  EXPECT_NE(message.find("includes nest deeper than 8 files"), std::string::npos) << message;
}

TEST(ScenarioFile, AGigabyteFileIsRefusedByItsSize) {
  // Included or not, a scenario, scene or CSV file beyond 64 MB is one error before it is read.
  const rhomp::test::TempFile huge("huge.yaml", "name: x\n");
  std::filesystem::resize_file(huge.path(), std::uintmax_t{1} << 30);  // sparse: no disk used
  const std::string direct = loadErrorOfFile(huge.path());
  EXPECT_NE(direct.find("huge.yaml: the YAML file is 1024 MB; rhomp reads input files of up to 64 MB"), std::string::npos) << direct;
  std::ofstream(std::filesystem::path(huge.dir()) / "top.yaml") << "include: huge.yaml\n";
  const std::string included = loadErrorOfFile((std::filesystem::path(huge.dir()) / "top.yaml").string());
  EXPECT_NE(included.find("top.yaml:1: include:"), std::string::npos) << included;
  EXPECT_NE(included.find("the YAML file is 1024 MB"), std::string::npos) << included;
}

TEST(ScenarioFile, IncludeMergesMapsAndNamesWhereItFailed) {
  const rhomp::test::TempFile base("base.yaml", scenarioText());
  std::ofstream(std::filesystem::path(base.dir()) / "over.yaml") << "include: base.yaml\nparameters:\n  duration: 3.5\n";
  const rhomp::scenario::Scenario s = loadScenario((std::filesystem::path(base.dir()) / "over.yaml").string());
  EXPECT_DOUBLE_EQ(s.duration, 3.5);
  EXPECT_EQ(s.integrator.method, rhomp::ode::Method::Rk4);  // kept from the included file's parameters
  std::ofstream(std::filesystem::path(base.dir()) / "missing.yaml") << "include: nothere.yaml\n";
  const std::string message = loadErrorOfFile((std::filesystem::path(base.dir()) / "missing.yaml").string());
  EXPECT_NE(message.find("missing.yaml:1: include:"), std::string::npos) << message;
  EXPECT_NE(message.find("nothere.yaml: file not found"), std::string::npos) << message;
}

TEST(ScenarioFile, ARobotWithoutCollisionGeometryNeedsCollisionDisabled) {
  const std::string message = loadError(scenarioText("collision: {enabled: false}\n", ""));
  EXPECT_NE(message.find("collision: robot 'iiwa14'"), std::string::npos) << message;
  EXPECT_NE(message.find("has no collision geometry"), std::string::npos) << message;
  EXPECT_NE(message.find("collision: {enabled: false}"), std::string::npos) << message;
  // Disabled on a robot with shapes: the shapes stay (drawn), no pair is checked.
  std::string panda = scenarioText("iiwa14_no_collision.urdf", "panda.urdf");
  panda.replace(panda.find("iiwa_link_ee"), 12, "panda_hand");
  const rhomp::test::TempFile file("scenario.yaml", panda);
  const rhomp::scenario::Scenario s = loadScenario(file.path());
  EXPECT_FALSE(s.collision->shapes().empty());
  EXPECT_TRUE(s.collision->pairs().empty());
}

TEST(ScenarioFile, ADurationShorterThanOneStepIsAnError) {
  expectError("  dt: 0.025\n", "  dt: 0.025\n  duration: 0.01\n", "parameters.duration: shorter than one control step");
}

TEST(ScenarioFile, PathsInAnIncludedFileAreRelativeToIt) {
  // <dir>/robots/robot.yaml names its scene beside it; <dir>/task.yaml includes it.
  const rhomp::test::TempFile task("task.yaml", "include: robots/robot.yaml\n");
  const std::filesystem::path robots = std::filesystem::path(task.dir()) / "robots";
  std::filesystem::create_directories(robots);
  std::ofstream(robots / "robot.yaml") << scenarioText("objects:\n  - {name: target, shape: sphere, radius: 0.02, position: [0.5, 0.2, 0.5]}\n",
                                                       "scene: scene.yaml\n");
  std::ofstream(robots / "scene.yaml") << "objects:\n  - {name: target, shape: sphere, radius: 0.02, position: [0.5, 0.2, 0.5]}\n";
  const rhomp::scenario::Scenario s = loadScenario(task.path());
  EXPECT_EQ(s.collision->environment().size(), 1u);
  EXPECT_TRUE(s.warnings.empty());
  // The earlier rule (relative to the including file) still finds a file, with a deprecation note.
  std::filesystem::rename(robots / "scene.yaml", std::filesystem::path(task.dir()) / "scene.yaml");
  const rhomp::scenario::Scenario old = loadScenario(task.path());
  EXPECT_EQ(old.collision->environment().size(), 1u);
  ASSERT_EQ(old.warnings.size(), 1u);
  EXPECT_NE(old.warnings[0].find("'scene.yaml' is resolved relative to"), std::string::npos) << old.warnings[0];
  EXPECT_NE(old.warnings[0].find("deprecated"), std::string::npos) << old.warnings[0];
  // Found neither way: the error names the included file's folder.
  std::filesystem::remove(std::filesystem::path(task.dir()) / "scene.yaml");
  const std::string message = loadErrorOfFile(task.path());
  EXPECT_NE(message.find((robots / "scene.yaml").string()), std::string::npos) << message;
}

TEST(ScenarioFile, OneBehaviourServesTwoRobotsThroughNamedFramesAndJointGroups) {
  // behaviour.yaml names `tool` and `wrist`; each robot file binds them and lays itself over it.
  const rhomp::test::TempFile behaviour(
      "behaviour.yaml",
      "objects:\n  - {name: target, shape: sphere, radius: 0.02, position: [0.5, 0.2, 0.5]}\n"
      "collision: {enabled: false}\n"
      "mps:\n  - {name: reach, task: {type: position, link: tool, reference: target}, goal: [0, 0, 0]}\n"
      "  - {name: bend, task: {type: joints, joints: [wrist]}, goal: [0.1, 0.2]}\n"
      "skills:\n  - name: main\n    children:\n      - {node: reach, excitation: 2.5}\n      - {node: bend, excitation: 2.5}\n");
  const std::filesystem::path dir(behaviour.dir());
  const std::string robots = std::string(RHOMP_SOURCE_DIR) + "/models/robots/third_party/";
  std::ofstream(dir / "iiwa.yaml") << "include: behaviour.yaml\nrobot:\n  urdf: " << robots << "iiwa14_no_collision.urdf\n"
                                   << "  initial: {iiwa_joint_2: 0.5}\n  frames: {tool: iiwa_link_ee}\n"
                                   << "  joint_groups: {wrist: [iiwa_joint_6, iiwa_joint_7]}\n";
  std::ofstream(dir / "panda.yaml") << "include: behaviour.yaml\nrobot:\n  urdf: " << robots << "panda.urdf\n"
                                    << "  frames: {tool: panda_hand}\n  joint_groups: {wrist: [panda_joint6, panda_joint7]}\n";
  for (const auto& [file, tool, joint] : {std::tuple<const char*, const char*, const char*>{"iiwa.yaml", "iiwa_link_ee", "iiwa_joint_7"},
                                          {"panda.yaml", "panda_hand", "panda_joint7"}}) {
    const rhomp::scenario::Scenario s = loadScenario((dir / file).string());
    rhomp::robot::KinematicsData kinematics = s.robot->createData();
    Eigen::VectorXd q = s.initial_q;
    q[s.robot->jointIndex(joint)] += 0.3;
    s.robot->calcKinematics(kinematics, q);
    const rhomp::motion::TaskMap& reach = *s.motion->mps()[0].task;
    const rhomp::motion::TaskMap& bend = *s.motion->mps()[1].task;
    ASSERT_EQ(bend.dimension(), 2) << file;
    rhomp::motion::TaskScratch scratch(s.robot->dof());
    std::vector<Eigen::Isometry3d> object_pose;
    for (const rhomp::robot::EnvironmentObject& object : s.collision->environment()) object_pose.push_back(object.pose);
    const std::vector<int> carried_by(object_pose.size(), -1);
    const rhomp::motion::TaskContext context{*s.robot, kinematics, object_pose, carried_by};
    Eigen::VectorXd offset(3);
    Eigen::MatrixXd jacobian(3, s.robot->dof());
    reach.calc(context, scratch, offset, jacobian);
    const Eigen::Vector3d tool_position = s.robot->linkPose(kinematics, s.robot->linkIndex(tool)).translation();
    EXPECT_NEAR((offset - (tool_position - Eigen::Vector3d(0.5, 0.2, 0.5))).norm(), 0.0, 1e-12) << file;
  }
  // The iiwa file's initial pose does not leak into a file that lays the panda over it.
  std::ofstream(dir / "over.yaml") << "include: iiwa.yaml\nrobot:\n  urdf: " << robots << "panda.urdf\n"
                                   << "  frames: {tool: panda_hand}\n  joint_groups: {wrist: [panda_joint6, panda_joint7]}\n";
  EXPECT_EQ(loadErrorOfFile((dir / "over.yaml").string()), "");
  std::ofstream(dir / "bad.yaml") << "include: behaviour.yaml\nrobot:\n  urdf: " << robots << "panda.urdf\n"
                                  << "  frames: {tool: panda_claw}\n";
  EXPECT_NE(loadErrorOfFile((dir / "bad.yaml").string()).find("robot.frames.tool: unknown link 'panda_claw'"), std::string::npos);
}

TEST(ScenarioFile, GraspablesAreChecked) {
  const std::string graspable =
      "graspables:\n  - {object: target, hand: iiwa_link_ee, joints: [iiwa_joint_7], closed_below: 0.9, open_above: 0.8}\n";
  EXPECT_NE(loadError(scenarioText() + graspable).find("closed_below must be below open_above"), std::string::npos);
  const std::string twice = "graspables:\n  - {object: target, hand: iiwa_link_ee, joints: [iiwa_joint_7]}\n"
                            "  - {object: target, hand: iiwa_link_7, joints: [iiwa_joint_6]}\n";
  EXPECT_NE(loadError(scenarioText() + twice).find("graspables[1].object: 'target' is graspable twice"), std::string::npos);
  EXPECT_NE(loadError(scenarioText("name: target", "name: world")).find("has the name of the world frame"), std::string::npos);
  const std::string both = "graspables:\n  - {object: target, hand: iiwa_link_ee, joints: [iiwa_joint_7], attach_mp: reach, release_mp: reach}\n";
  EXPECT_NE(loadError(scenarioText() + both).find("give either joints (a hand with fingers) or attach_mp and release_mp"), std::string::npos);
  const std::string unknown = "graspables:\n  - {object: target, hand: iiwa_link_ee, attach_mp: reach, release_mp: let_go}\n";
  EXPECT_NE(loadError(scenarioText() + unknown).find("graspables[0].release_mp: unknown MP 'let_go'"), std::string::npos);
}

TEST(ScenarioFile, NamedFramesCarryAPointAndAxesAndNamedPosesSetJointGoals) {
  // grip: 10 cm along the flange's z, its x turned onto the flange's -z (rpy [0, pi/2, 0]).
  const std::string robot = std::string("robot:\n  urdf: ") + RHOMP_SOURCE_DIR +
                            "/models/robots/third_party/iiwa14_no_collision.urdf\n"
                            "  frames: {grip: {link: iiwa_link_ee, point: [0, 0, 0.1], rpy: [0, 1.5707963267948966, 0]}}\n"
                            "  joint_groups: {wrist: [iiwa_joint_6, iiwa_joint_7]}\n"
                            "  poses: {bent: {iiwa_joint_7: 0.2, iiwa_joint_6: 0.1, iiwa_joint_1: 0.5}}\n";
  const std::string mps =
      "mps:\n  - {name: reach, task: {type: position, link: grip, point: [0.01, 0, 0], reference: target}, goal: [0, 0, 0]}\n"
      "  - {name: level, task: {type: orientation, link: grip}, goal: [0.3, -0.2, 0.1]}\n"
      "  - {name: bend, task: {type: joints, joints: wrist}, goal: bent}\n";
  std::string text = scenarioText().substr(scenarioText().find("objects:"));
  text = robot + text.substr(0, text.find("mps:")) + mps +
         "skills:\n  - name: main\n    children:\n      - {node: reach, excitation: 2.5}\n      - {node: level, excitation: 2.5}\n"
         "      - {node: bend, excitation: 2.5}\n";
  const rhomp::test::TempFile scenario("frames.yaml", text);
  const rhomp::scenario::Scenario s = loadScenario(scenario.path());
  rhomp::robot::KinematicsData kinematics = s.robot->createData();
  Eigen::VectorXd q = s.initial_q;
  q[s.robot->jointIndex("iiwa_joint_6")] = 0.1;
  q[s.robot->jointIndex("iiwa_joint_7")] = 0.2;
  q[s.robot->jointIndex("iiwa_joint_2")] = 0.4;
  s.robot->calcKinematics(kinematics, q);
  rhomp::motion::TaskScratch scratch(s.robot->dof());
  std::vector<Eigen::Isometry3d> object_pose;
  for (const rhomp::robot::EnvironmentObject& object : s.collision->environment()) object_pose.push_back(object.pose);
  const std::vector<int> carried_by(object_pose.size(), -1);
  const rhomp::motion::TaskContext context{*s.robot, kinematics, object_pose, carried_by};
  const Eigen::Isometry3d flange = s.robot->linkPose(kinematics, s.robot->linkIndex("iiwa_link_ee"));
  const Eigen::Matrix3d grip_axes = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, M_PI / 2, 0)).linear();
  Eigen::VectorXd offset(3);
  Eigen::MatrixXd jacobian(3, s.robot->dof());
  // The point 1 cm along the grip's x: the flange's point (0, 0, 0.1) + (0, 0, -0.01).
  s.motion->mps()[0].task->calc(context, scratch, offset, jacobian);
  const Eigen::Vector3d point = flange * Eigen::Vector3d(0, 0, 0.09);
  EXPECT_NEAR((offset - (point - Eigen::Vector3d(0.5, 0.2, 0.5))).norm(), 0.0, 1e-12);
  // The orientation error is the grip's (not the flange's) angle to the goal.
  s.motion->mps()[1].task->calc(context, scratch, offset, jacobian);
  const Eigen::Matrix3d goal = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.3, -0.2, 0.1)).linear();
  EXPECT_NEAR(offset.norm(), Eigen::AngleAxisd(goal.transpose() * flange.linear() * grip_axes).angle(), 1e-9);
  // The pose gives the wrist's goal, in the group's order; at it, the offset is zero.
  Eigen::VectorXd joint_offset(2);
  Eigen::MatrixXd joint_jacobian(2, s.robot->dof());
  s.motion->mps()[2].task->calc(context, scratch, joint_offset, joint_jacobian);
  EXPECT_NEAR(joint_offset.norm(), 0.0, 1e-15);
  // Errors name the key.
  expectErrorIn(text, "iiwa_joint_6: 0.1, ", "", "mps[2].goal: pose 'bent' gives no value for joint 'iiwa_joint_6'");
  expectErrorIn(text, "goal: bent", "goal: bnet", "mps[2].goal: expected a list of joint values or a robot.poses name, got 'bnet'");
  expectErrorIn(text, "iiwa_joint_1: 0.5", "iiwa_joint_9: 0.5", "robot.poses.bent.iiwa_joint_9: unknown key");
  expectErrorIn(text, "link: iiwa_link_ee,", "link: iiwa_link_99,", "robot.frames.grip: unknown link 'iiwa_link_99'");
  expectErrorIn(text, "skills:", "  - {name: look, task: {type: gaze, link: grip, target: target}}\nskills:",
                "mps[3].task.link: a gaze turns an axis through the link's origin; this frame has a point");
}

TEST(ScenarioFile, ReplaceMpsSwapsAStepForAnAttachmentThatWaitsForTheGrasp) {
  // A file that includes a behaviour changes how one of its MPs is done, by name.
  std::string text = scenarioText() + "      - {node: close, excitation: 2.5}\n"
                                      "graspables:\n  - {object: target, hand: iiwa_link_ee, joints: [iiwa_joint_7]}\n";
  text.insert(text.find("skills:"), "  - {name: close, task: {type: joints, joints: [iiwa_joint_7]}, goal: [0.3]}\n");
  const rhomp::test::TempFile behaviour("behaviour.yaml", text);
  const std::filesystem::path dir(behaviour.dir());
  std::ofstream(dir / "attach.yaml")
      << "include: behaviour.yaml\n"
         "replace_mps:\n  - {name: close, task: {type: attachment, object: target}, goal: attached}\n"
         "graspables:\n  - {object: target, hand: iiwa_link_ee, attach_mp: close, release_mp: reach}\n";
  const rhomp::scenario::Scenario s = loadScenario((dir / "attach.yaml").string());
  ASSERT_EQ(s.motion->mps().size(), 2u);
  const rhomp::motion::MovementPrimitive& close = s.motion->mps()[s.motion->findMp("close")];
  EXPECT_EQ(close.task->dimension(), 0);
  rhomp::robot::KinematicsData kinematics = s.robot->createData();
  s.robot->calcKinematics(kinematics, s.initial_q);
  const std::vector<Eigen::Isometry3d> object_pose(1, Eigen::Isometry3d::Identity());
  std::vector<int> carried_by(1, -1);
  const rhomp::motion::TaskContext context{*s.robot, kinematics, object_pose, carried_by};
  const Eigen::VectorXd none(0);
  EXPECT_EQ(close.task->goalDistance(context, none), std::numeric_limits<double>::infinity());
  carried_by[0] = s.robot->linkIndex("iiwa_link_ee");
  EXPECT_EQ(close.task->goalDistance(context, none), 0.0);
  // Errors name the key.
  std::ofstream(dir / "unknown.yaml") << "include: behaviour.yaml\nreplace_mps:\n  - {name: clsoe, task: {type: joints, "
                                         "joints: [iiwa_joint_7]}, goal: [0.1]}\n";
  EXPECT_NE(loadErrorOfFile((dir / "unknown.yaml").string()).find("replace_mps[0].name: no MP 'clsoe' to replace"),
            std::string::npos);
  std::ofstream(dir / "goal.yaml") << "include: behaviour.yaml\nreplace_mps:\n  - {name: close, task: {type: attachment, "
                                      "object: target}, goal: closed}\n";
  EXPECT_NE(loadErrorOfFile((dir / "goal.yaml").string()).find("goal: expected attached or released, got 'closed'"),
            std::string::npos);
}

TEST(ScenarioFile, AnErrorInAnIncludedFileNamesThatFileAndItsLine) {
  // top.yaml includes mid.yaml, which includes base.yaml: a bad value in base.yaml, a missing key
  // of a map in mid.yaml and an unknown key of a merged map are reported at their files, not at top.yaml.
  std::string base = scenarioText();
  base.replace(base.find("    goal: [0, 0, 0]\n"), 20, "    goal: [0, 0, zero]\n");
  const rhomp::test::TempFile file("base.yaml", base);
  ASSERT_EQ(base.substr(0, base.find("goal: [0, 0, zero]")).find("goal"), std::string::npos);
  const int line = 1 + static_cast<int>(std::count(base.begin(), base.begin() + static_cast<long>(base.find("goal: [0, 0, zero]")), '\n'));
  const std::filesystem::path dir(file.dir());
  std::ofstream(dir / "mid.yaml") << "include: base.yaml\nname: mid\n";
  std::ofstream(dir / "top.yaml") << "include: mid.yaml\nname: top\n";
  const std::string message = loadErrorOfFile((dir / "top.yaml").string());
  EXPECT_EQ(message.rfind((dir / "base.yaml").string() + ":" + std::to_string(line) + ": mps[0].goal[2]:", 0), 0u) << message;
  std::ofstream(dir / "mid.yaml") << "include: base.yaml\nname: mid\nhuman_hand:\n  radius: 0.05\n  noise: 0.01\n";
  std::ofstream(dir / "base.yaml") << scenarioText();
  const std::string missing = loadErrorOfFile((dir / "top.yaml").string());
  EXPECT_NE(missing.find((dir / "mid.yaml").string() + ":4: human_hand"), std::string::npos) << missing;
  // An unknown key in a map both files give (parameters) keeps its own file and line.
  std::ofstream(dir / "mid.yaml") << "include: base.yaml\nname: mid\nparameters:\n  dtt: 0.01\n";
  const std::string unknown = loadErrorOfFile((dir / "top.yaml").string());
  EXPECT_EQ(unknown.rfind((dir / "mid.yaml").string() + ":4: parameters.dtt: unknown key", 0), 0u) << unknown;
}
