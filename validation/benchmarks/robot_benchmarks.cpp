/// Per-step geometry of the humanoid in the candy scene at random configurations:
/// kinematics with the task-frame Jacobians (both hands, head), and the collision cost with its
/// gradient over all pairs. Run: build/validation/benchmarks/bench_robot

#include <random>

#include <benchmark/benchmark.h>

#include "robot/collision_model.hpp"
#include "robot/joint_limit_cost.hpp"
#include "robot/robot_model.hpp"
#include "scenario/scene_file.hpp"

namespace {

using namespace rhomp::robot;

struct Fixture {
  RobotModel robot = RobotModel::fromUrdfFile(std::string(RHOMP_SOURCE_DIR) + "/models/robots/humanoid/humanoid.urdf");
  CollisionModel collision{robot, rhomp::scenario::readSceneFile(std::string(RHOMP_SOURCE_DIR) + "/models/scenes/candy_table.yaml")};
  JointLimitCost joint_limits{robot};
  std::vector<int> task_frames{robot.linkIndex("l_hand_link"), robot.linkIndex("r_hand_link"), robot.linkIndex("head_link")};
  std::vector<Eigen::VectorXd> configurations;

  Fixture() {
    std::mt19937 rng(42);
    for (int i = 0; i < 256; ++i) {
      Eigen::VectorXd q(robot.dof());
      for (int j = 0; j < robot.dof(); ++j)
        q[j] = std::uniform_real_distribution<double>(robot.lowerLimits()[j], robot.upperLimits()[j])(rng);
      configurations.push_back(q);
    }
  }
  static const Fixture& get() {
    static const Fixture fixture;
    return fixture;
  }
};

void BM_Kinematics(benchmark::State& state) {
  const Fixture& f = Fixture::get();
  KinematicsData data = f.robot.createData();
  std::size_t i = 0;
  for (auto _ : state) f.robot.calcKinematics(data, f.configurations[i++ % f.configurations.size()]);
}
BENCHMARK(BM_Kinematics);

void BM_TaskFrameJacobians(benchmark::State& state) {
  const Fixture& f = Fixture::get();
  KinematicsData data = f.robot.createData();
  f.robot.calcKinematics(data, f.configurations[0]);
  Jacobian6 jacobian(6, f.robot.dof());
  for (auto _ : state)
    for (const int frame : f.task_frames) {
      f.robot.calcFrameJacobian(data, frame, f.robot.linkPose(data, frame).translation(), jacobian);
      benchmark::DoNotOptimize(jacobian.data());
    }
}
BENCHMARK(BM_TaskFrameJacobians);

void BM_KinematicsWithTaskJacobians(benchmark::State& state) {
  const Fixture& f = Fixture::get();
  KinematicsData data = f.robot.createData();
  Jacobian6 jacobian(6, f.robot.dof());
  std::size_t i = 0;
  for (auto _ : state) {
    f.robot.calcKinematics(data, f.configurations[i++ % f.configurations.size()]);
    for (const int frame : f.task_frames) {
      f.robot.calcFrameJacobian(data, frame, f.robot.linkPose(data, frame).translation(), jacobian);
      benchmark::DoNotOptimize(jacobian.data());
    }
  }
}
BENCHMARK(BM_KinematicsWithTaskJacobians);

/// Collision cost + gradient alone, kinematics computed beforehand.
void BM_CollisionCostGradient(benchmark::State& state) {
  const Fixture& f = Fixture::get();
  std::vector<KinematicsData> kinematics;
  for (const Eigen::VectorXd& q : f.configurations) {
    kinematics.push_back(f.robot.createData());
    f.robot.calcKinematics(kinematics.back(), q);
  }
  CollisionData data = f.collision.createData();
  Eigen::VectorXd gradient(f.robot.dof());
  const CollisionCostParams params;
  std::size_t i = 0, exact = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.collision.calcCostAndGradient(kinematics[i++ % kinematics.size()], data, params, gradient));
    for (const PairDistance& pair : data.pair) exact += pair.exact;
  }
  state.counters["pairs"] = static_cast<double>(f.collision.pairs().size());
  state.counters["narrow_phase_pairs"] = static_cast<double>(exact) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_CollisionCostGradient);

/// Signed distance of every pair (no margin culling), for comparison.
void BM_CollisionAllDistances(benchmark::State& state) {
  const Fixture& f = Fixture::get();
  KinematicsData kinematics = f.robot.createData();
  CollisionData data = f.collision.createData();
  std::size_t i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    f.robot.calcKinematics(kinematics, f.configurations[i++ % f.configurations.size()]);
    state.ResumeTiming();
    f.collision.calcDistances(kinematics, data);
  }
}
BENCHMARK(BM_CollisionAllDistances);

/// The geometry of one control step: kinematics, task Jacobians, collision and joint-limit costs with gradients.
void BM_ControlStepGeometry(benchmark::State& state) {
  const Fixture& f = Fixture::get();
  KinematicsData kinematics = f.robot.createData();
  CollisionData data = f.collision.createData();
  Jacobian6 jacobian(6, f.robot.dof());
  Eigen::VectorXd gradient(f.robot.dof()), limit_gradient(f.robot.dof());
  const CollisionCostParams params;
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& q = f.configurations[i++ % f.configurations.size()];
    f.robot.calcKinematics(kinematics, q);
    for (const int frame : f.task_frames) {
      f.robot.calcFrameJacobian(kinematics, frame, f.robot.linkPose(kinematics, frame).translation(), jacobian);
      benchmark::DoNotOptimize(jacobian.data());
    }
    benchmark::DoNotOptimize(f.collision.calcCostAndGradient(kinematics, data, params, gradient));
    benchmark::DoNotOptimize(f.joint_limits.calcWithGradient(q, limit_gradient));
  }
}
BENCHMARK(BM_ControlStepGeometry);

}  // namespace
