/// Per-step geometry of the humanoid in the candy scene at random configurations:
/// kinematics with the task-frame Jacobians (both hands, head), and the collision cost with its
/// gradient over all pairs; and the UR10's mesh collision as convex hulls against exact BVH
/// meshes (time, and how far the hull distance lies below the mesh's).
/// Run: build/validation/benchmarks/bench_robot

#include <algorithm>
#include <random>

#include <benchmark/benchmark.h>

#include "robot/collision_model.hpp"
#include "robot/joint_limit_cost.hpp"
#include "robot/robot_model.hpp"
#include "common/percentile.hpp"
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

/// The UR10 of reach-avoid-ur10.yaml (its 7 link meshes, the post and a target) at random
/// configurations in [-pi, pi], with hulls (Arg 0) and exact meshes (Arg 1).
struct Ur10Fixture {
  RobotModel robot = RobotModel::fromUrdfFile(std::string(RHOMP_SOURCE_DIR) + "/models/robots/third_party/ur10_robot.urdf");
  std::vector<EnvironmentObject> scene{
      {"post", Shape::box(Eigen::Vector3d(0.08, 0.08, 0.5)), Eigen::Isometry3d(Eigen::Translation3d(0.55, 0.0, 0.1))},
      {"target", Shape::sphere(0.02), Eigen::Isometry3d(Eigen::Translation3d(0.7, -0.45, 0.35))}};
  CollisionModel hull{robot, scene, options(MeshCollision::ConvexHull)};
  CollisionModel exact{robot, scene, options(MeshCollision::Exact)};
  std::vector<Eigen::VectorXd> configurations;
  std::vector<double> hull_shortfall;  ///< exact - hull distance of the pairs within 0.2 m (>= 0)

  static CollisionPairOptions options(MeshCollision meshes) {
    CollisionPairOptions o;
    o.meshes = meshes;
    return o;
  }
  Ur10Fixture() {
    std::mt19937 rng(7);
    KinematicsData kinematics = robot.createData();
    CollisionData hull_data = hull.createData(), exact_data = exact.createData();
    for (int i = 0; i < 256; ++i) {
      Eigen::VectorXd q(robot.dof());
      for (int j = 0; j < robot.dof(); ++j) q[j] = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
      configurations.push_back(q);
      robot.calcKinematics(kinematics, q);
      hull.calcDistances(kinematics, hull_data);
      exact.calcDistances(kinematics, exact_data);
      for (std::size_t p = 0; p < hull_data.pair.size(); ++p)
        if (exact_data.pair[p].distance < 0.2 && exact_data.pair[p].distance > 0.0)
          hull_shortfall.push_back(exact_data.pair[p].distance - hull_data.pair[p].distance);
    }
  }
  static const Ur10Fixture& get() {
    static const Ur10Fixture fixture;
    return fixture;
  }
};

/// The collision cost and gradient of one control step (pairs culled at the 5 cm margin).
void BM_Ur10CollisionCostGradient(benchmark::State& state) {
  const Ur10Fixture& f = Ur10Fixture::get();
  const CollisionModel& model = state.range(0) == 0 ? f.hull : f.exact;
  KinematicsData kinematics = f.robot.createData();
  CollisionData data = model.createData();
  Eigen::VectorXd gradient(f.robot.dof());
  const CollisionCostParams params;
  std::size_t i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    f.robot.calcKinematics(kinematics, f.configurations[i++ % f.configurations.size()]);
    state.ResumeTiming();
    benchmark::DoNotOptimize(model.calcCostAndGradient(kinematics, data, params, gradient));
  }
  state.SetLabel(state.range(0) == 0 ? "convex hulls" : "exact meshes");
}
BENCHMARK(BM_Ur10CollisionCostGradient)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// Every pair's distance; the hull run reports the hull's shortfall against the mesh distance
/// (pairs within 0.2 m at the fixture's configurations) in metres.
void BM_Ur10AllDistances(benchmark::State& state) {
  const Ur10Fixture& f = Ur10Fixture::get();
  const CollisionModel& model = state.range(0) == 0 ? f.hull : f.exact;
  KinematicsData kinematics = f.robot.createData();
  CollisionData data = model.createData();
  std::size_t i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    f.robot.calcKinematics(kinematics, f.configurations[i++ % f.configurations.size()]);
    state.ResumeTiming();
    model.calcDistances(kinematics, data);
  }
  state.SetLabel(state.range(0) == 0 ? "convex hulls" : "exact meshes");
  if (state.range(0) == 0) {
    state.counters["pairs_within_0.2m"] = static_cast<double>(f.hull_shortfall.size());
    state.counters["shortfall_median_m"] = rhomp::percentile(f.hull_shortfall, 0.5);
    state.counters["shortfall_p90_m"] = rhomp::percentile(f.hull_shortfall, 0.9);
    state.counters["shortfall_p99_m"] = rhomp::percentile(f.hull_shortfall, 0.99);
    state.counters["shortfall_max_m"] = rhomp::percentile(f.hull_shortfall, 1.0);
    state.counters["over_1cm"] = static_cast<double>(
        std::count_if(f.hull_shortfall.begin(), f.hull_shortfall.end(), [](double s) { return s > 0.01; }));
  }
}
BENCHMARK(BM_Ur10AllDistances)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
