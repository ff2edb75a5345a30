/// The per-step update (kinematics, task-frame Jacobians, collision cost and gradient, joint-limit
/// cost and gradient, and the whole control step of the MP layer) must not allocate. This binary
/// counts every malloc in the process (malloc_counter.hpp), which covers
/// Eigen, std containers, Simbody and FCL; Eigen's malloc guard is set too, though it only asserts
/// in builds without NDEBUG. One exception is FCL's own: its GJK path (box or cylinder pairs that
/// rhomp does not compute itself) creates two small libccd objects per query
/// (GJKInitializer::createGJKObject), counted by CollisionData::gjk_queries.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iostream>
#include <limits>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "common/pose.hpp"
#include "eks/extended_kalman_smoother.hpp"
#include "robot/collision_model.hpp"
#include "robot/joint_limit_cost.hpp"
#include "scenario/scenario.hpp"
#include "scenario/scene_file.hpp"
#include "test_support.hpp"

#include "malloc_counter.hpp"

using rhomp::test::allocations;
using rhomp::test::counting;


namespace {

using namespace rhomp::robot;

/// Runs `step` over the configurations twice (the first pass warms up lazily sized caches) and
/// returns the malloc count of the second pass.
template <typename Step>
long allocationsIn(const std::vector<Eigen::VectorXd>& configurations, Step step) {
  for (int pass = 0; pass < 2; ++pass) {
    allocations = 0;
    counting = pass == 1;
    Eigen::internal::set_is_malloc_allowed(pass == 0);
    for (const Eigen::VectorXd& q : configurations) step(q);
    Eigen::internal::set_is_malloc_allowed(true);
    counting = false;
  }
  return allocations.load();
}

std::vector<Eigen::VectorXd> randomConfigurations(const RobotModel& robot, int count) {
  std::mt19937 rng(9);
  std::vector<Eigen::VectorXd> result;
  for (int i = 0; i < count; ++i) result.push_back(rhomp::test::randomConfiguration(robot, rng, 0.1));
  return result;
}

}  // namespace

TEST(NoAllocation, KinematicsJacobiansAndJointLimits) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const JointLimitCost joint_limits(robot);
  KinematicsData kinematics = robot.createData();
  const int frames[3] = {robot.linkIndex("l_hand_link"), robot.linkIndex("r_hand_link"), robot.linkIndex("head_link")};
  Jacobian6 jacobian(6, robot.dof());
  Eigen::VectorXd limit_gradient(robot.dof());
  double total = 0.0;
  const long count = allocationsIn(randomConfigurations(robot, 20), [&](const Eigen::VectorXd& q) {
    robot.calcKinematics(kinematics, q);
    for (const int frame : frames) {
      robot.calcFrameJacobian(kinematics, frame, robot.linkPose(kinematics, frame).translation(), jacobian);
      total += jacobian.squaredNorm();
    }
    total += joint_limits.calcWithGradient(q, limit_gradient) + robot.calcCenterOfMass(kinematics).norm();
  });
  EXPECT_EQ(count, 0) << "mallocs";
  EXPECT_TRUE(std::isfinite(total));
}

TEST(NoAllocation, CollisionCostOfTheCandySceneAllocatesOnlyFclsGjkObjects) {
  // Every pair type of the humanoid and the candy scene at random configurations. Where no pair
  // penetrates, the heap objects are exactly FCL's two per GJK query; where pairs penetrate,
  // FCL's contact query (MPR) allocates too, a number of its own, and Eigen's guard still aborts
  // on an allocation of ours.
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel collision(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  const CollisionCostParams params{0.08, 1.0, 1.0};
  KinematicsData kinematics = robot.createData();
  CollisionData distances = collision.createData();
  Eigen::VectorXd gradient(robot.dof());
  std::vector<Eigen::VectorXd> apart, near_or_penetrating;
  for (const Eigen::VectorXd& q : randomConfigurations(robot, 200)) {
    robot.calcKinematics(kinematics, q);
    collision.calcDistances(kinematics, distances, std::numeric_limits<double>::infinity());
    double closest = std::numeric_limits<double>::infinity();
    for (const PairDistance& pair : distances.pair) closest = std::min(closest, pair.distance);
    (closest > 1e-3 ? apart : near_or_penetrating).push_back(q);
  }
  ASSERT_GE(apart.size(), 5u);
  ASSERT_GE(near_or_penetrating.size(), 5u);
  int active = 0;
  long gjk_queries = 0;
  const long count = allocationsIn(apart, [&](const Eigen::VectorXd& q) {
    robot.calcKinematics(kinematics, q);
    active += collision.calcCostAndGradient(kinematics, distances, params, gradient) > 0.0;
    if (counting) gjk_queries += distances.gjk_queries;
  });
  EXPECT_GT(active, 0) << "no configuration exercised the collision gradient";
  EXPECT_GT(gjk_queries, 0);
  EXPECT_EQ(count, 2 * gjk_queries) << "mallocs beyond FCL's GJK objects";
  double total = 0.0;
  allocationsIn(near_or_penetrating, [&](const Eigen::VectorXd& q) {
    robot.calcKinematics(kinematics, q);
    total += collision.calcCostAndGradient(kinematics, distances, params, gradient);
  });
  EXPECT_TRUE(std::isfinite(total));
}

TEST(NoAllocation, CollisionCostOfSpheresAndCapsules) {
  // The humanoid's arms, fingers, head and shoulders against a capsule bar and a sphere.
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  CollisionPairOptions options;
  for (const char* box_or_cylinder : {"base_link", "waist_link", "torso_link", "l_hand_link", "r_hand_link"})
    for (const LinkDescription& link : robot.description().links) options.excluded.emplace_back(box_or_cylinder, link.name);
  for (const char* box_or_cylinder : {"base_link", "waist_link", "torso_link", "l_hand_link", "r_hand_link"})
    for (const char* object : {"bar", "ball"}) options.excluded.emplace_back(box_or_cylinder, object);
  std::vector<EnvironmentObject> environment = {
      {"bar", Shape::capsule(0.03, 0.6), rhomp::poseFromXyzRpy(Eigen::Vector3d(0.3, 0, 0.8), Eigen::Vector3d(M_PI / 2, 0, 0))},
      {"ball", Shape::sphere(0.1), rhomp::poseFromXyzRpy(Eigen::Vector3d(0.3, -0.3, 0.9), Eigen::Vector3d::Zero())}};
  const CollisionModel collision(robot, environment, options);
  const CollisionCostParams params{0.3, 1.0, 1.0};
  KinematicsData kinematics = robot.createData();
  CollisionData distances = collision.createData();
  Eigen::VectorXd gradient(robot.dof());
  int active = 0;
  const long count = allocationsIn(randomConfigurations(robot, 20), [&](const Eigen::VectorXd& q) {
    robot.calcKinematics(kinematics, q);
    active += collision.calcCostAndGradient(kinematics, distances, params, gradient) > 0.0;
  });
  EXPECT_GT(active, 0);
  EXPECT_EQ(count, 0) << "mallocs";
}

class CandyControlStep : public ::testing::TestWithParam<rhomp::ode::Method> {};

TEST_P(CandyControlStep, AllocatesNothingButFclGjkObjects) {
  // One control step of the MP layer (signals, ODE advance, RMRC with collision) on the candy
  // scenario, along the first seconds of the undisturbed run, with each integrator.
  rhomp::scenario::Scenario s = rhomp::scenario::loadScenario(rhomp::test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  s.integrator.method = GetParam();
  s.simulator = std::make_unique<rhomp::predict::KinematicSimulator>(*s.robot, *s.collision, *s.motion, *s.rmrc, s.integrator,
                                                                     s.simulator->graspables(), s.dt);
  rhomp::predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  rhomp::predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  for (int k = 0; k < 40; ++k) s.simulator->step(state, 0.0, ws);  // warm up
  long gjk_queries = 0;
  allocations = 0;
  for (int k = 0; k < 200; ++k) {
    counting = true;
    Eigen::internal::set_is_malloc_allowed(false);
    s.simulator->step(state, 0.3, ws);
    Eigen::internal::set_is_malloc_allowed(true);
    counting = false;
    gjk_queries += ws.collision.gjk_queries;
  }
  // The only heap objects are FCL's: two per GJK query (box-box pairs here).
  EXPECT_EQ(allocations.load(), 2 * gjk_queries) << "mallocs beyond FCL's GJK objects";
  std::cout << "GJK queries in 200 control steps: " << gjk_queries << "\n";
}

INSTANTIATE_TEST_SUITE_P(Integrators, CandyControlStep,
                         ::testing::Values(rhomp::ode::Method::Rk4, rhomp::ode::Method::CvodeBdf, rhomp::ode::Method::CvodeAdams),
                         [](const auto& info) { return std::string(rhomp::ode::toString(info.param)); });

namespace {

/// The candy scenario with every collision pair that goes through FCL's GJK (box-box, and a
/// cylinder against anything) left out, so that nothing but rhomp allocates: the model, RMRC and
/// simulator rebuilt on it.
struct CandyWithoutGjkPairs {
  rhomp::scenario::Scenario s = rhomp::scenario::loadScenario(rhomp::test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  std::unique_ptr<CollisionModel> collision;
  std::unique_ptr<rhomp::control::Rmrc> rmrc;

  CandyWithoutGjkPairs() {
    const CollisionModel& original = *s.collision;
    CollisionPairOptions options;
    options.carriable_objects = {"cup"};
    options.home = s.initial_q;
    const std::vector<CollisionShape>& shapes = original.shapes();
    auto ownerName = [&](const CollisionShape& c) {
      return c.link >= 0 ? s.robot->description().links[c.link].name : original.environment()[c.object].name;
    };
    auto boxOrCylinder = [](const CollisionShape& c) { return c.shape.kind == Shape::Kind::Box || c.shape.kind == Shape::Kind::Cylinder; };
    for (std::size_t i = 0; i < shapes.size(); ++i)
      for (std::size_t j = i + 1; j < shapes.size(); ++j) {
        const bool cylinder = shapes[i].shape.kind == Shape::Kind::Cylinder || shapes[j].shape.kind == Shape::Kind::Cylinder;
        if ((boxOrCylinder(shapes[i]) && boxOrCylinder(shapes[j])) || cylinder)
          options.excluded.emplace_back(ownerName(shapes[i]), ownerName(shapes[j]));
      }
    std::vector<EnvironmentObject> environment = original.environment();
    collision = std::make_unique<CollisionModel>(*s.robot, environment, options);
    rmrc = std::make_unique<rhomp::control::Rmrc>(*s.robot, *collision, s.rmrc->params(), s.rmrc->collisionParams(),
                                                  s.optimizer.joint_limits);
    s.simulator = std::make_unique<rhomp::predict::KinematicSimulator>(*s.robot, *collision, *s.motion, *rmrc, s.integrator,
                                                                       s.simulator->graspables(), s.dt);
  }
};

}  // namespace

TEST(NoAllocation, EksSweepsAfterTheFirst) {
  // The EKS on a 20-step candy horizon (exact derivatives, both threads): a solve of 4 sweeps
  // allocates exactly what a solve of 1 sweep does (its result), so the sweeps after the first
  // allocate nothing, on either thread.
  CandyWithoutGjkPairs candy;
  const rhomp::scenario::Scenario& s = candy.s;
  rhomp::predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  rhomp::predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  for (int k = 0; k < 150; ++k) s.simulator->step(state, 0.0, ws);
  const rhomp::predict::Prediction prior = s.simulator->predict(state, 20, 0.0, ws);
  const std::unique_ptr<rhomp::optimize::HorizonProblem> problem = rhomp::scenario::makeHorizonProblem(s, prior);
  const Eigen::MatrixXd start = problem->priorStates();
  auto allocationsOfASolve = [&](int sweeps) {
    rhomp::eks::EksSettings settings = s.optimizer.eks;
    settings.max_sweeps = sweeps;
    settings.threads = 2;
    settings.step_tolerance = settings.relative_decrease_tolerance = 0.0;  // every sweep runs
    rhomp::eks::ExtendedKalmanSmoother smoother(settings);
    // Sizes the workspace. Three times: on a loaded machine the pool may run a whole solve without
    // its worker (ThreadPool's contention fallback), and a slot's first time steps of some kind can
    // still size something (seen once in a loaded ctest run: 8 mallocs against 2).
    for (int warm = 0; warm < 3; ++warm) smoother.solve(*problem, start);
    allocations = 0;
    counting = true;
    const rhomp::eks::EksResult result = smoother.solve(*problem, start);
    counting = false;
    EXPECT_EQ(result.sweeps, sweeps);
    return allocations.load();
  };
  const long one = allocationsOfASolve(1), four = allocationsOfASolve(4);
  std::cout << "mallocs of an EKS solve: " << one << " with 1 sweep, " << four << " with 4\n";
  EXPECT_EQ(four, one) << "the sweeps after the first allocate";
}
