/// One 25 ms control step of the plants on the humanoid: the dynamic plant (Simbody forward
/// dynamics, computed torque at 1 kHz = 25 servo updates) while it tracks a 0.3 rad / 0.5 Hz
/// motion of eleven joints, and holding a pose; the kinematic plant for scale.
/// Run: build/validation/benchmarks/bench_plant

#include <cmath>

#include <benchmark/benchmark.h>

#include "plant/plant.hpp"
#include "robot/robot_model.hpp"

namespace {

using namespace rhomp;

constexpr double kControlStep = 0.025;

const robot::RobotModel& humanoid() {
  static const robot::RobotModel model =
      robot::RobotModel::fromUrdfFile(std::string(RHOMP_SOURCE_DIR) + "/models/robots/humanoid/humanoid.urdf");
  return model;
}

/// The tracking test's motion (tests/plant/test_plant.cpp): c + s 0.3 (1 - cos(pi t)).
Eigen::VectorXd command(const robot::RobotModel& robot, double t) {
  static const std::vector<std::tuple<const char*, double, double>> moving = {
      {"torso_yaw", -0.3, 1},        {"torso_pitch", -0.05, 1},     {"head_pan", -0.3, 1},
      {"head_tilt", 0.0, 1},         {"l_shoulder_pitch", -0.5, -1}, {"l_shoulder_roll", 0.2, 1},
      {"l_elbow", -0.3, -1},         {"r_shoulder_pitch", -0.3, -1}, {"r_shoulder_yaw", -0.3, 1},
      {"r_elbow", -1.0, 1},          {"r_wrist_pitch", -0.3, 1}};
  Eigen::VectorXd q = robot.homeConfiguration();
  for (const auto& [name, centre, direction] : moving)
    q[robot.jointIndex(name)] = centre + direction * 0.3 * (1 - std::cos(M_PI * t));
  return q;
}

void runTracking(benchmark::State& state, plant::PlantKind kind, plant::PlantSettings settings = {}) {
  const robot::RobotModel& robot = humanoid();
  auto p = plant::makePlant(kind, robot, settings);
  std::vector<Eigen::VectorXd> commands;
  for (int step = 0; step <= 160; ++step) commands.push_back(command(robot, step * kControlStep));
  p->reset(commands[0]);
  std::size_t step = 1;
  double max_error = 0.0;
  for (auto _ : state) {
    if (step == commands.size()) {  // start the 4 s motion again (outside the timing)
      state.PauseTiming();
      p->reset(commands[0]);
      step = 1;
      state.ResumeTiming();
    }
    p->advance(commands[step++], kControlStep);
    max_error = std::max(max_error, p->trackingError());
    benchmark::DoNotOptimize(p->q().data());
  }
  state.counters["max_error_rad"] = max_error;
}

void BM_DynamicPlantAdvanceTracking(benchmark::State& state) { runTracking(state, plant::PlantKind::Dynamic); }
BENCHMARK(BM_DynamicPlantAdvanceTracking)->Unit(benchmark::kMicrosecond);

void BM_DynamicPlantAdvanceTracking500Hz(benchmark::State& state) {
  plant::PlantSettings settings;
  settings.servo_rate_hz = 500;
  runTracking(state, plant::PlantKind::Dynamic, settings);
}
BENCHMARK(BM_DynamicPlantAdvanceTracking500Hz)->Unit(benchmark::kMicrosecond);

void BM_DynamicPlantAdvanceHolding(benchmark::State& state) {
  const robot::RobotModel& robot = humanoid();
  auto p = plant::makePlant(plant::PlantKind::Dynamic, robot);
  const Eigen::VectorXd q0 = command(robot, 0.5);
  p->reset(q0);
  for (auto _ : state) {
    p->advance(q0, kControlStep);
    benchmark::DoNotOptimize(p->q().data());
  }
}
BENCHMARK(BM_DynamicPlantAdvanceHolding)->Unit(benchmark::kMicrosecond);

void BM_KinematicPlantAdvance(benchmark::State& state) { runTracking(state, plant::PlantKind::Kinematic); }
BENCHMARK(BM_KinematicPlantAdvance)->Unit(benchmark::kMicrosecond);

}  // namespace
