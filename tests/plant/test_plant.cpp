/// Tests of the plants (src/plant): the passive Simbody humanoid conserves energy under gravity,
/// the computed-torque servo tracks a smooth trajectory and holds poses against gravity, torques
/// saturate at the effort limits, the kinematic plant returns the command, bad input is rejected.

#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "plant/divergence.hpp"
#include "plant/plant.hpp"
#include "robot/simbody_access.hpp"
#include "test_support.hpp"

using namespace rhomp;
using namespace rhomp::plant;

namespace {

constexpr double kControlStep = 0.025;  // s, the control step of DESIGN.md

const robot::RobotModel& humanoid() {
  static const robot::RobotModel model = robot::RobotModel::fromUrdfFile(test::humanoidUrdf());
  return model;
}

Eigen::VectorXd pose(const robot::RobotModel& robot, std::initializer_list<std::pair<const char*, double>> joints) {
  Eigen::VectorXd q = robot.homeConfiguration();
  for (const auto& [name, value] : joints) q[robot.jointIndex(name)] = value;
  return q;
}

/// Arms raised forward and out, torso leaning, head tilted: far from equilibrium.
Eigen::VectorXd raisedPose(const robot::RobotModel& robot) {
  return pose(robot, {{"torso_pitch", 0.3},
                      {"head_tilt", 0.5},
                      {"l_shoulder_pitch", -1.2},
                      {"l_shoulder_roll", 0.4},
                      {"l_elbow", -0.6},
                      {"r_shoulder_pitch", -0.9},
                      {"r_shoulder_roll", -0.3},
                      {"r_elbow", -1.0},
                      {"r_wrist_pitch", 0.5}});
}

/// The gravity-worst pose of the humanoid: torso leaning fully forward, both arms stretched
/// horizontally forward (shoulder pitch = -pi/2 - torso pitch), head tilted fully down.
Eigen::VectorXd armsForwardPose(const robot::RobotModel& robot) {
  const double torso = robot.upperLimits()[robot.jointIndex("torso_pitch")];
  return pose(robot, {{"torso_pitch", torso},
                      {"head_tilt", robot.upperLimits()[robot.jointIndex("head_tilt")]},
                      {"l_shoulder_pitch", -M_PI / 2 - torso},
                      {"r_shoulder_pitch", -M_PI / 2 - torso}});
}

struct Energy {
  double kinetic, potential;
};

/// Energy of the humanoid's Simbody system at (q, qdot), computed independently of the plant
/// (the humanoid has no mimic joints, so u = qdot in the movable order).
Energy energyAt(const robot::RobotModel& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& qdot) {
  const robot::SimbodySystem& sb = robot::simbodySystem(robot);
  SimTK::State state = robot::simbodyStateAt(robot, q);
  for (int i = 0; i < robot.dof(); ++i) state.updU()[sb.movable_u[static_cast<std::size_t>(i)]] = qdot[i];
  sb.system.realize(state, SimTK::Stage::Dynamics);
  return {sb.system.calcKineticEnergy(state), sb.system.calcPotentialEnergy(state)};
}

}  // namespace

// 1. Energy: passive (control = false), no damping, gravity: E = T + V stays constant while the
// robot falls from a raised pose and swings for 2 s (no joint stops: the light links spin through).
// Measured drift: 3e-5 J, 3e-7 of the 106 J of potential energy exchanged (integrator accuracy
// 1e-6); bound 1e-5.
TEST(DynamicPlant, PassiveRobotConservesEnergyUnderGravity) {
  const robot::RobotModel& robot = humanoid();
  PlantSettings settings;
  settings.control = false;
  auto plant = makePlant(PlantKind::Dynamic, robot, settings);
  const Eigen::VectorXd q0 = raisedPose(robot);
  plant->reset(q0);
  const Energy e0 = energyAt(robot, plant->q(), plant->qdot());
  EXPECT_NEAR(e0.kinetic, 0.0, 1e-12);
  double drift = 0.0, potential_swing = 0.0, moved = 0.0;
  for (int step = 0; step < 80; ++step) {
    plant->advance(q0, kControlStep);
    EXPECT_DOUBLE_EQ(plant->peakEffortRatio(), 0.0);
    EXPECT_TRUE(plant->torque().isZero());
    const Energy e = energyAt(robot, plant->q(), plant->qdot());
    drift = std::max(drift, std::abs(e.kinetic + e.potential - e0.kinetic - e0.potential));
    potential_swing = std::max(potential_swing, std::abs(e.potential - e0.potential));
    moved = std::max(moved, (plant->q() - q0).cwiseAbs().maxCoeff());
  }
  std::cout << "[ energy ] |E - E0| max " << drift << " J, potential swing " << potential_swing
            << " J, relative drift " << drift / potential_swing << ", max |q - q0| " << moved << " rad\n";
  // Gravity is there and does work: the arms fall (several joules, more than a radian).
  EXPECT_GT(potential_swing, 5.0);
  EXPECT_GT(moved, 1.0);
  EXPECT_LT(drift / potential_swing, 1e-5);
}

// 2. Tracking: 0.3 rad (half of peak to peak), 0.5 Hz on eleven joints at once, starting at rest
// (q = c + 0.3 (1 - cos w t) s_i), commanded every 25 ms for 4 s. Measured: max error 5.7e-4 rad
// (the lag behind the velocity jumps of the piecewise-linear reference, about
// a_max dt / (w e) = 4.3e-4 rad for w = 2 pi 10 Hz), peak effort ratio 0.38; bound 1e-3.
TEST(DynamicPlant, TracksSmoothSinusoidsWithinBound) {
  const robot::RobotModel& robot = humanoid();
  auto plant = makePlant(PlantKind::Dynamic, robot);
  // joint, centre, direction (so that c and c + 0.6 s lie inside the limits)
  const std::vector<std::tuple<const char*, double, double>> moving = {
      {"torso_yaw", -0.3, 1},       {"torso_pitch", -0.05, 1},    {"head_pan", -0.3, 1},
      {"head_tilt", 0.0, 1},        {"l_shoulder_pitch", -0.5, -1}, {"l_shoulder_roll", 0.2, 1},
      {"l_elbow", -0.3, -1},        {"r_shoulder_pitch", -0.3, -1}, {"r_shoulder_yaw", -0.3, 1},
      {"r_elbow", -1.0, 1},         {"r_wrist_pitch", -0.3, 1}};
  const double amplitude = 0.3, omega = 2 * M_PI * 0.5;
  auto command = [&](double t) {
    Eigen::VectorXd q = robot.homeConfiguration();
    for (const auto& [name, centre, direction] : moving)
      q[robot.jointIndex(name)] = centre + direction * amplitude * (1 - std::cos(omega * t));
    return q;
  };
  plant->reset(command(0.0));
  double max_error = 0.0, max_ratio = 0.0, max_violation = 0.0;
  for (int step = 1; step <= 160; ++step) {
    const Eigen::VectorXd q_command = command(step * kControlStep);
    plant->advance(q_command, kControlStep);
    ASSERT_TRUE(plant->q().allFinite());
    EXPECT_NEAR(plant->trackingError(), (q_command - plant->q()).cwiseAbs().maxCoeff(), 1e-15);
    max_error = std::max(max_error, plant->trackingError());
    max_ratio = std::max(max_ratio, plant->peakEffortRatio());
    max_violation = std::max(max_violation, plant->limitViolation());
  }
  std::cout << "[ tracking ] max error " << max_error << " rad, peak effort ratio " << max_ratio
            << ", limit violation " << max_violation << "\n";
  EXPECT_LT(max_error, 1e-3);
  EXPECT_TRUE(std::isfinite(max_ratio));
  EXPECT_GT(max_ratio, 0.0);
  EXPECT_LT(max_ratio, 1.0);  // this motion needs no saturation
  EXPECT_LT(max_violation, 1e-3);  // commands inside the limits (the fingers sit on theirs)
}

// 3. Holding against gravity: commanded constantly for 1 s, the servo's gravity compensation keeps
// the pose. Measured error 0 to double precision (the inverse dynamics cancels gravity exactly);
// bound 1e-6. The gravity-worst pose of the humanoid (torso fully forward, arms stretched forward)
// needs 0.44 of an effort limit.
TEST(DynamicPlant, HoldsPosesAgainstGravity) {
  const robot::RobotModel& robot = humanoid();
  auto plant = makePlant(PlantKind::Dynamic, robot);
  for (const Eigen::VectorXd& q0 : {raisedPose(robot), armsForwardPose(robot)}) {
    plant->reset(q0);
    double max_error = 0.0, max_ratio = 0.0;
    for (int step = 0; step < 40; ++step) {
      plant->advance(q0, kControlStep);
      max_error = std::max(max_error, plant->trackingError());
      max_ratio = std::max(max_ratio, plant->peakEffortRatio());
    }
    Eigen::Index worst = 0;
    plant->torque().cwiseQuotient(robot.effortLimits()).cwiseAbs().maxCoeff(&worst);
    std::cout << "[ holding ] max error " << max_error << " rad, peak effort ratio " << max_ratio << " ("
              << robot.jointNames()[static_cast<std::size_t>(worst)] << ")\n";
    EXPECT_LT(max_error, 1e-6);
    EXPECT_GT(max_ratio, 0.1);  // gravity is there, and compensated
    EXPECT_LT(max_ratio, 1.0) << "the effort limits cannot hold this pose";
    EXPECT_LT(plant->qdot().cwiseAbs().maxCoeff(), 1e-6);
  }
}

// The same for random poses within the limits: gravity alone never saturates the humanoid.
TEST(DynamicPlant, EffortLimitsHoldRandomPosesAgainstGravity) {
  const robot::RobotModel& robot = humanoid();
  auto plant = makePlant(PlantKind::Dynamic, robot);
  std::mt19937 rng(7);
  double max_ratio = 0.0;
  for (int sample = 0; sample < 50; ++sample) {
    const Eigen::VectorXd q0 = test::randomConfiguration(robot, rng, 0.0);
    plant->reset(q0);
    plant->advance(q0, kControlStep);
    max_ratio = std::max(max_ratio, plant->peakEffortRatio());
    EXPECT_LT(plant->trackingError(), 1e-6);
  }
  std::cout << "[ gravity ] peak effort ratio over random poses " << max_ratio << "\n";
  EXPECT_LT(max_ratio, 1.0);
}

// 4. Saturation: a 0.8 rad jump of the shoulders and elbows within one 25 ms step asks for far
// more than the effort limits; the torques saturate (ratio > 1) and the state stays finite.
TEST(DynamicPlant, SaturatesAtEffortLimitsAndStaysFinite) {
  const robot::RobotModel& robot = humanoid();
  auto plant = makePlant(PlantKind::Dynamic, robot);
  const Eigen::VectorXd q0 = robot.homeConfiguration();
  const Eigen::VectorXd q1 = pose(robot, {{"l_shoulder_pitch", -0.8}, {"r_shoulder_pitch", -0.8}, {"l_elbow", -0.8}, {"r_elbow", -0.8}});
  plant->reset(q0);
  plant->advance(q1, kControlStep);
  std::cout << "[ saturation ] peak effort ratio " << plant->peakEffortRatio() << ", error " << plant->trackingError() << "\n";
  EXPECT_GT(plant->peakEffortRatio(), 1.0);
  EXPECT_GT(plant->trackingError(), 0.1);  // saturated: it cannot follow
  for (int i = 0; i < robot.dof(); ++i) {
    const double effort = robot.effortLimits()[i];
    EXPECT_LE(std::abs(plant->torque()[i]), effort + 1e-12) << robot.jointNames()[static_cast<std::size_t>(i)];
  }
  for (int step = 0; step < 40; ++step) {
    plant->advance(q1, kControlStep);
    ASSERT_TRUE(plant->q().allFinite());
    ASSERT_TRUE(plant->qdot().allFinite());
  }
  EXPECT_LT(plant->trackingError(), 1e-3);  // and it gets there afterwards
}

// A robot with a mimic joint: the coupler keeps the mimic; the master carries its torque.
TEST(DynamicPlant, TracksAndHoldsWithMimicJoint) {
  const char* urdf = R"(<robot name="mimic">
  <link name="palm"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="wrist"><inertial><origin xyz="0.05 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="f1"><inertial><origin xyz="0.03 0 0"/><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="f2"><inertial><origin xyz="0.03 0 0"/><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="wrist_pitch" type="revolute"><parent link="palm"/><child link="wrist"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="1"/></joint>
  <joint name="finger" type="revolute"><parent link="wrist"/><child link="f1"/><origin xyz="0.1 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="2" velocity="1"/></joint>
  <joint name="finger_mimic" type="revolute"><parent link="f1"/><child link="f2"/><origin xyz="0.06 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="2" velocity="1"/><mimic joint="finger" multiplier="-2" offset="0.1"/></joint>
</robot>)";
  const robot::RobotModel robot(robot::readUrdfString(urdf, "mimic.urdf"));
  ASSERT_EQ(robot.dof(), 2);
  auto plant = makePlant(PlantKind::Dynamic, robot);
  const Eigen::Vector2d q0(0.4, -0.3);
  plant->reset(q0);
  double hold_error = 0.0;
  for (int step = 0; step < 40; ++step) {
    plant->advance(q0, kControlStep);
    hold_error = std::max(hold_error, plant->trackingError());
  }
  EXPECT_LT(hold_error, 1e-6);
  EXPECT_GT(plant->torque().norm(), 0.0);
  double track_error = 0.0;
  for (int step = 1; step <= 80; ++step) {
    const double t = step * kControlStep;
    const Eigen::Vector2d q_command = q0 + Eigen::Vector2d(0.3, 0.3) * (1 - std::cos(M_PI * t));
    plant->advance(q_command, kControlStep);
    track_error = std::max(track_error, plant->trackingError());
  }
  std::cout << "[ mimic ] hold error " << hold_error << ", tracking error " << track_error << "\n";
  EXPECT_LT(track_error, 1e-3);
}

// A pendulum whose motor (1 N m) cannot hold its 1 kg, 0.5 m arm (4.9 N m) level: the torque
// saturates (a warning after 8 steps), the arm falls, and the monitor stops it when it lags its
// command by more than the tolerance, naming the joint; a strong motor trips nothing.
TEST(DivergenceMonitor, FiresWhenAPlantIsDrivenPastItsEfforts) {
  auto pendulum = [](double effort) {
    return std::string(R"(<robot name="pendulum"><link name="base"/>
  <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="swing" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort=")") + std::to_string(effort) + R"(" velocity="5"/></joint></robot>)";
  };
  for (const double effort : {1.0, 50.0}) {
    const robot::RobotModel robot(robot::readUrdfString(pendulum(effort), "pendulum.urdf"));
    auto plant = makePlant(PlantKind::Dynamic, robot);
    DivergenceLimits limits;
    limits.tracking_error = 0.5;
    DivergenceMonitor monitor(robot, limits);
    const Eigen::VectorXd level = Eigen::VectorXd::Zero(1);
    plant->reset(level);
    int steps = 0;
    bool healthy = true;
    while (healthy && steps < 80) {
      plant->advance(level, kControlStep);
      ++steps;
      healthy = monitor.check(steps * kControlStep, level, *plant);
    }
    if (effort > 10.0) {
      EXPECT_TRUE(healthy);
      EXPECT_TRUE(monitor.warnings().empty());
      continue;
    }
    ASSERT_FALSE(healthy);
    std::cout << "[ divergence ] after " << steps << " steps: " << monitor.message() << "\n";
    EXPECT_NE(monitor.message().find("the plant diverged at t = "), std::string::npos);
    EXPECT_NE(monitor.message().find("joint 'swing' lags its command by"), std::string::npos) << monitor.message();
    ASSERT_EQ(monitor.warnings().size(), 1u);
    EXPECT_NE(monitor.warnings()[0].find("joint 'swing' saturated at its effort limit 1 for 8 control steps"),
              std::string::npos) << monitor.warnings()[0];
  }
  DivergenceLimits bad;
  bad.effort_ratio = -1.0;
  try {
    bad.validate();
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("plant.divergence.effort_ratio: must be finite and > 0 (got -1)"), std::string::npos);
  }
}

// 5. Kinematic plant: measured = commanded, exactly.
TEST(KinematicPlant, ReturnsTheCommandExactly) {
  const robot::RobotModel& robot = humanoid();
  auto plant = makePlant(PlantKind::Kinematic, robot);
  std::mt19937 rng(3);
  const Eigen::VectorXd q0 = test::randomConfiguration(robot, rng);
  plant->reset(q0);
  EXPECT_EQ(plant->q(), q0);
  EXPECT_TRUE(plant->qdot().isZero());
  Eigen::VectorXd previous = q0;
  for (int step = 0; step < 10; ++step) {
    const Eigen::VectorXd q_command = test::randomConfiguration(robot, rng);
    plant->advance(q_command, kControlStep);
    EXPECT_EQ(plant->q(), q_command);
    EXPECT_TRUE(plant->qdot().isApprox((q_command - previous) / kControlStep));
    EXPECT_EQ(plant->trackingError(), 0.0);
    EXPECT_EQ(plant->peakEffortRatio(), 0.0);
    EXPECT_TRUE(plant->torque().isZero());
    EXPECT_EQ(plant->limitViolation(), 0.0);
    previous = q_command;
  }
  // Outside the limits: reported, not clamped.
  Eigen::VectorXd outside = q0;
  outside[robot.jointIndex("l_elbow")] = 0.25;  // upper limit 0
  plant->advance(outside, kControlStep);
  EXPECT_EQ(plant->q(), outside);
  EXPECT_NEAR(plant->limitViolation(), 0.25, 1e-15);
}

// 6. Errors: the plant name, the settings, bad commands (before anything is integrated).
TEST(Plant, ParsePlantKind) {
  EXPECT_EQ(parsePlantKind("kinematic"), PlantKind::Kinematic);
  EXPECT_EQ(parsePlantKind("dynamic"), PlantKind::Dynamic);
  for (const char* bad : {"", "Dynamic", "simbody"}) {
    try {
      parsePlantKind(bad);
      FAIL() << "accepted '" << bad << "'";
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_EQ(message.rfind("--plant: ", 0), 0u) << message;
      EXPECT_NE(message.find("'" + std::string(bad) + "'"), std::string::npos) << message;
      EXPECT_NE(message.find("kinematic"), std::string::npos) << message;
      EXPECT_NE(message.find("dynamic"), std::string::npos) << message;
    }
  }
  EXPECT_STREQ(toString(PlantKind::Dynamic), "dynamic");
}

TEST(Plant, SettingsValidation) {
  PlantSettings settings;
  EXPECT_NO_THROW(settings.validate());
  settings.servo_rate_hz = -1;
  try {
    settings.validate();
    FAIL();
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "plant.servo_rate_hz: must be > 0 (got -1)");
  }
  settings = {};
  settings.damping_ratio = std::nan("");
  EXPECT_THROW(settings.validate(), InputError);
  settings = {};
  settings.natural_frequency_hz = 200;  // too fast for a 1 kHz servo
  try {
    settings.validate();
    FAIL();
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).rfind("plant.natural_frequency_hz: ", 0), 0u) << error.what();
  }
  settings = {};
  settings.integrator_accuracy = 0;
  EXPECT_THROW(makePlant(PlantKind::Dynamic, humanoid(), settings), InputError);
}

TEST(Plant, RejectsBadCommandsBeforeIntegrating) {
  const robot::RobotModel& robot = humanoid();
  for (const PlantKind kind : {PlantKind::Kinematic, PlantKind::Dynamic}) {
    auto plant = makePlant(kind, robot);
    const Eigen::VectorXd q0 = raisedPose(robot);
    EXPECT_THROW(plant->advance(q0, kControlStep), std::logic_error);  // before reset
    plant->reset(q0);
    Eigen::VectorXd bad = q0;
    bad[robot.jointIndex("r_elbow")] = std::nan("");
    try {
      plant->advance(bad, kControlStep);
      FAIL();
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("'r_elbow'"), std::string::npos) << error.what();
    }
    bad[robot.jointIndex("r_elbow")] = -INFINITY;
    EXPECT_THROW(plant->advance(bad, kControlStep), std::invalid_argument);
    EXPECT_THROW(plant->advance(q0.head(3), kControlStep), std::invalid_argument);
    EXPECT_THROW(plant->advance(q0, 0.0), std::invalid_argument);
    EXPECT_THROW(plant->advance(q0, std::nan("")), std::invalid_argument);
    EXPECT_THROW(plant->reset(bad), std::invalid_argument);
    EXPECT_EQ(plant->q(), q0) << toString(kind);  // nothing was integrated
    plant->advance(q0, kControlStep);              // still usable
    EXPECT_TRUE(plant->q().allFinite());
  }
}

// Per-step code allocates no Eigen memory (Simbody's own vectors are sized once; its integrator
// is outside Eigen's guard).
TEST(Plant, AdvanceAllocatesNoEigenMemory) {
  const robot::RobotModel& robot = humanoid();
  for (const PlantKind kind : {PlantKind::Kinematic, PlantKind::Dynamic}) {
    auto plant = makePlant(kind, robot);
    const Eigen::VectorXd q0 = raisedPose(robot);
    plant->reset(q0);
    Eigen::internal::set_is_malloc_allowed(false);
    plant->advance(q0, kControlStep);
    Eigen::internal::set_is_malloc_allowed(true);
  }
}
