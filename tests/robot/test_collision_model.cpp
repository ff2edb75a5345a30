#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include "common/input_error.hpp"
#include "common/pose.hpp"
#include "robot/collision_model.hpp"
#include "scenario/scene_file.hpp"
#include "test_support.hpp"

using namespace rhomp::robot;
using rhomp::test::kFiniteDifferenceStep;

namespace {

/// A probe on three prismatic joints (x, y, z), so q is the probe's position, then a revolute
/// joint about x; `geometry` is its collision element.
RobotModel probe(const std::string& geometry) {
  auto slide = [](const std::string& name, const std::string& parent, const std::string& child, const std::string& axis) {
    return "<joint name=\"" + name + "\" type=\"prismatic\"><parent link=\"" + parent + "\"/><child link=\"" + child +
           "\"/><axis xyz=\"" + axis + "\"/><limit lower=\"-5\" upper=\"5\" effort=\"1\" velocity=\"1\"/></joint>";
  };
  const std::string xml = "<robot name=\"probe\"><link name=\"world\"/><link name=\"px\"/><link name=\"py\"/><link name=\"pz\"/>"
                          "<link name=\"tool\"><collision><geometry>" + geometry + "</geometry></collision></link>" +
                          slide("x", "world", "px", "1 0 0") + slide("y", "px", "py", "0 1 0") + slide("z", "py", "pz", "0 0 1") +
                          "<joint name=\"roll\" type=\"revolute\"><parent link=\"pz\"/><child link=\"tool\"/><axis xyz=\"1 0 0\"/>"
                          "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint></robot>";
  return RobotModel(readUrdfString(xml, "probe.urdf"));
}

EnvironmentObject object(const std::string& name, const Shape& shape, const Eigen::Vector3d& position,
                         const Eigen::Vector3d& rpy = Eigen::Vector3d::Zero()) {
  return {name, shape, rhomp::poseFromXyzRpy(position, rpy)};
}

/// Distance between the probe at `q` and the single environment object.
PairDistance probeDistance(const RobotModel& robot, const EnvironmentObject& obstacle, const Eigen::Vector4d& q) {
  const CollisionModel model(robot, {obstacle});
  EXPECT_EQ(model.pairs().size(), 1u);
  KinematicsData kinematics = robot.createData();
  robot.calcKinematics(kinematics, q);
  CollisionData data = model.createData();
  model.calcDistances(kinematics, data);
  return data.pair[0];
}

/// Central differences of the collision cost at q (the kinematics are left at the last perturbation).
Eigen::VectorXd numericCostGradient(const RobotModel& robot, const CollisionModel& model, KinematicsData& kinematics,
                                    CollisionData& data, const CollisionCostParams& params, const Eigen::VectorXd& q) {
  Eigen::VectorXd numeric(robot.dof());
  for (int i = 0; i < robot.dof(); ++i) {
    Eigen::VectorXd plus = q, minus = q;
    plus[i] += kFiniteDifferenceStep;
    minus[i] -= kFiniteDifferenceStep;
    robot.calcKinematics(kinematics, plus);
    const double c_plus = model.calcCost(kinematics, data, params);
    robot.calcKinematics(kinematics, minus);
    numeric[i] = (c_plus - model.calcCost(kinematics, data, params)) / (2 * kFiniteDifferenceStep);
  }
  return numeric;
}

}  // namespace

TEST(CollisionModel, SphereSphereDistanceIsAnalytic) {
  const RobotModel robot = probe("<sphere radius=\"0.1\"/>");
  const PairDistance d =
      probeDistance(robot, object("ball", Shape::sphere(0.2), Eigen::Vector3d(1, 0.5, 0)), Eigen::Vector4d(0.2, 0.1, 0.3, 0));
  const Eigen::Vector3d c1(0.2, 0.1, 0.3), c2(1, 0.5, 0);
  const Eigen::Vector3d n = (c1 - c2).normalized();
  EXPECT_NEAR(d.distance, (c1 - c2).norm() - 0.3, 1e-9);
  EXPECT_TRUE(d.point_a.isApprox(c1 - 0.1 * n, 1e-8));
  EXPECT_TRUE(d.point_b.isApprox(c2 + 0.2 * n, 1e-8));
  EXPECT_TRUE(d.normal.isApprox(n, 1e-8));
}

TEST(CollisionModel, CapsuleCapsuleDistanceIsAnalytic) {
  // Probe capsule along z, length 0.4, radius 0.05; object capsule along x (rotated about y),
  // centred at (0.3, 0.1, 0.1) with length 0.2: the segments' closest points are (0, 0, 0.1) and
  // (0.2, 0.1, 0.1).
  const RobotModel robot = probe("<capsule radius=\"0.05\" length=\"0.4\"/>");
  const EnvironmentObject rod =
      object("rod", Shape::capsule(0.02, 0.2), Eigen::Vector3d(0.3, 0.1, 0.1), Eigen::Vector3d(0, M_PI / 2, 0));
  const PairDistance d = probeDistance(robot, rod, Eigen::Vector4d::Zero());
  EXPECT_NEAR(d.distance, std::sqrt(0.05) - 0.07, 1e-9);
  const Eigen::Vector3d n = (Eigen::Vector3d(0, 0, 0.1) - Eigen::Vector3d(0.2, 0.1, 0.1)).normalized();
  EXPECT_TRUE(d.point_a.isApprox(Eigen::Vector3d(0, 0, 0.1) - 0.05 * n, 1e-8)) << d.point_a.transpose();
  EXPECT_TRUE(d.point_b.isApprox(Eigen::Vector3d(0.2, 0.1, 0.1) + 0.02 * n, 1e-8)) << d.point_b.transpose();

  // Pushed into each other, the distance is negative: |c1 - c2| - r1 - r2, normal unchanged.
  const PairDistance inside = probeDistance(robot, rod, Eigen::Vector4d(0.18, 0.09, 0, 0));
  EXPECT_NEAR(inside.distance, std::hypot(0.02, 0.01) - 0.07, 1e-9);
  EXPECT_TRUE(inside.normal.isApprox(n, 1e-6)) << inside.normal.transpose();
}

TEST(CollisionModel, SphereCapsuleDistanceIsAnalytic) {
  const RobotModel robot = probe("<capsule radius=\"0.05\" length=\"0.4\"/>");
  const PairDistance d =
      probeDistance(robot, object("ball", Shape::sphere(0.1), Eigen::Vector3d(0.3, 0, 0.5)), Eigen::Vector4d::Zero());
  EXPECT_NEAR(d.distance, std::hypot(0.3, 0.3) - 0.15, 1e-9);
}

TEST(CollisionModel, BoxDistancesAgreeWithGeometry) {
  // Sphere over a box face, and a capsule lying above a box (through GJK).
  const RobotModel robot = probe("<capsule radius=\"0.05\" length=\"0.4\"/>");
  const EnvironmentObject table = object("table", Shape::box(Eigen::Vector3d(1, 1, 0.1)), Eigen::Vector3d(0, 0, -0.5));
  // Upright capsule: lowest point at z = -0.25; table top at -0.45. GJK converges to about 1e-7
  // in these axis-aligned configurations.
  EXPECT_NEAR(probeDistance(robot, table, Eigen::Vector4d::Zero()).distance, 0.2, 1e-6);
  // Rolled 90 deg about x: the capsule lies flat at z = 0, its bottom at -0.05.
  EXPECT_NEAR(probeDistance(robot, table, Eigen::Vector4d(0, 0, 0, M_PI / 2)).distance, 0.4, 1e-6);
  // Pushed 0.03 into the table top (through the contact query): depth and normal (+z).
  const PairDistance inside = probeDistance(robot, table, Eigen::Vector4d(0, 0, -0.23, 0));
  EXPECT_NEAR(inside.distance, -0.03, 1e-5);
  EXPECT_TRUE(inside.normal.isApprox(Eigen::Vector3d::UnitZ(), 1e-4)) << inside.normal.transpose();
}

TEST(CollisionModel, CostIsC1AndZeroBeyondTheMargin) {
  const CollisionCostParams params{0.05, 2.0, 3.0};
  EXPECT_EQ(CollisionModel::pairCost(0.06, params), 0.0);
  EXPECT_EQ(CollisionModel::pairCostDerivative(0.06, params), 0.0);
  EXPECT_NEAR(CollisionModel::pairCost(0.0, params), params.weight * params.slope, 1e-12);
  // Value and slope continuous at d = 0 and at d = margin.
  for (const double kink : {0.0, params.margin}) {
    EXPECT_NEAR(CollisionModel::pairCost(kink - 1e-12, params), CollisionModel::pairCost(kink + 1e-12, params), 1e-9);
    EXPECT_NEAR(CollisionModel::pairCostDerivative(kink - 1e-12, params),
                CollisionModel::pairCostDerivative(kink + 1e-12, params), 1e-6);
  }
  for (const double d : {-0.02, 0.01, 0.03, 0.049}) {
    const double h = 1e-7;
    const double numeric = (CollisionModel::pairCost(d + h, params) - CollisionModel::pairCost(d - h, params)) / (2 * h);
    EXPECT_NEAR(CollisionModel::pairCostDerivative(d, params), numeric, 1e-5) << d;
  }
}

TEST(CollisionModel, HumanoidPairsExcludeAdjacentAndTouchingLinks) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  ASSERT_GT(model.numSelfPairs(), 0);
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  model.calcDistances(kinematics, data);
  const RobotDescription& d = robot.description();
  for (int p = 0; p < model.numSelfPairs(); ++p) {
    const int la = model.shapes()[model.pairs()[p].a].link, lb = model.shapes()[model.pairs()[p].b].link;
    ASSERT_GE(lb, 0);
    const bool adjacent = (d.links[la].parent_joint >= 0 && d.joints[d.links[la].parent_joint].parent_link == lb) ||
                          (d.links[lb].parent_joint >= 0 && d.joints[d.links[lb].parent_joint].parent_link == la);
    EXPECT_FALSE(adjacent) << model.pairName(p);
    EXPECT_GT(data.pair[p].distance, 1e-3) << model.pairName(p) << " touches at home";
  }
  // Environment pairs: every robot shape against the table, the cup and the obstacle.
  int robot_shapes = 0;
  for (const CollisionShape& shape : model.shapes()) robot_shapes += shape.link >= 0;
  EXPECT_EQ(static_cast<int>(model.pairs().size()) - model.numSelfPairs(), 3 * robot_shapes);
}

TEST(CollisionModel, PairOptionsAreHonoured) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const auto scene = rhomp::scenario::readSceneFile(rhomp::test::candyScene());
  const CollisionModel full(robot, scene);
  CollisionPairOptions options;
  options.include_environment = false;
  options.excluded = {{"l_hand_link", "r_hand_link"}};
  const CollisionModel reduced(robot, scene, options);
  EXPECT_EQ(reduced.pairs().size(), static_cast<std::size_t>(full.numSelfPairs() - 1));
  options.exclude_touching_at_home = false;
  options.exclude_adjacent = false;
  const CollisionModel all(robot, scene, options);
  EXPECT_GT(all.numSelfPairs(), full.numSelfPairs());
  options.excluded = {{"l_hand_link", "no_such_link"}};
  EXPECT_THROW(CollisionModel(robot, scene, options), rhomp::InputError);
}

TEST(CollisionModel, CutoffGivesLowerBounds) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  std::mt19937 rng(3);
  KinematicsData kinematics = robot.createData();
  robot.calcKinematics(kinematics, rhomp::test::randomConfiguration(robot, rng));
  CollisionData exact = model.createData(), bounded = model.createData();
  model.calcDistances(kinematics, exact);
  model.calcDistances(kinematics, bounded, 0.05);
  int skipped = 0;
  for (std::size_t p = 0; p < model.pairs().size(); ++p) {
    ASSERT_TRUE(exact.pair[p].exact);
    if (bounded.pair[p].exact) {
      EXPECT_DOUBLE_EQ(bounded.pair[p].distance, exact.pair[p].distance);
    } else {
      ++skipped;
      EXPECT_GT(bounded.pair[p].distance, 0.05);
      EXPECT_LE(bounded.pair[p].distance, exact.pair[p].distance + 1e-12) << model.pairName(static_cast<int>(p));
    }
  }
  EXPECT_GT(skipped, 0);
}

TEST(CollisionModel, CostGradientMatchesFiniteDifferences) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  const CollisionCostParams params{0.08, 1.0, 1.0};
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  Eigen::VectorXd gradient(robot.dof());
  std::mt19937 rng(5);
  int checked = 0;
  for (int trial = 0; trial < 40 && checked < 8; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng, 0.1);
    robot.calcKinematics(kinematics, q);
    const double cost = model.calcCostAndGradient(kinematics, data, params, gradient);
    // Away from contact: some pairs within the margin, none touching.
    bool near_contact = false;
    for (const PairDistance& pair : data.pair) near_contact |= pair.exact && pair.distance < 5e-3;
    if (cost == 0.0 || near_contact) continue;
    ++checked;
    EXPECT_NEAR(cost, model.calcCost(kinematics, data, params), 1e-14);
    const Eigen::VectorXd numeric = numericCostGradient(robot, model, kinematics, data, params, q);
    for (int i = 0; i < robot.dof(); ++i)
      EXPECT_NEAR(gradient[i], numeric[i], 1e-4 * (1.0 + std::abs(numeric[i]))) << robot.jointNames()[i] << " trial " << trial;
  }
  EXPECT_GE(checked, 8) << "too few configurations with active collision pairs";
}

TEST(CollisionModel, PenetrationGradientMatchesFiniteDifferences) {
  const RobotModel robot = probe("<capsule radius=\"0.05\" length=\"0.4\"/>");
  const CollisionModel model(robot, {object("rod", Shape::capsule(0.05, 0.3), Eigen::Vector3d(0.06, 0.02, 0.1),
                                            Eigen::Vector3d(0.3, M_PI / 2, 0))});
  const CollisionCostParams params{0.05, 1.0, 1.0};
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  Eigen::VectorXd gradient(4);
  const Eigen::Vector4d q(0.01, -0.02, 0.03, 0.2);
  robot.calcKinematics(kinematics, q);
  model.calcCostAndGradient(kinematics, data, params, gradient);
  ASSERT_LT(data.pair[0].distance, 0.0);
  const Eigen::VectorXd numeric = numericCostGradient(robot, model, kinematics, data, params, q);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(gradient[i], numeric[i], 1e-6) << i;
}

TEST(CollisionModel, CollisionMeshLoadsAsBvh) {
  // A unit cube as ASCII STL, centred at the origin.
  std::string stl = "solid cube\n";
  const int faces[12][3][3] = {
      {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}}, {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}}, {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}},
      {{0, 0, 1}, {1, 1, 1}, {0, 1, 1}}, {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}}, {{0, 0, 0}, {1, 0, 1}, {0, 0, 1}},
      {{0, 1, 0}, {1, 1, 1}, {1, 1, 0}}, {{0, 1, 0}, {0, 1, 1}, {1, 1, 1}}, {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}},
      {{0, 0, 0}, {0, 1, 1}, {0, 1, 0}}, {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}}, {{1, 0, 0}, {1, 1, 1}, {1, 0, 1}}};
  for (const auto& face : faces) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (const auto& v : face)
      stl += "vertex " + std::to_string(v[0] - 0.5) + " " + std::to_string(v[1] - 0.5) + " " + std::to_string(v[2] - 0.5) + "\n";
    stl += "endloop\nendfacet\n";
  }
  stl += "endsolid cube\n";
  const rhomp::test::TempFile mesh("cube.stl", stl);
  const RobotModel robot = probe("<mesh filename=\"" + mesh.path() + "\" scale=\"0.2 0.2 0.2\"/>");
  ASSERT_EQ(robot.description().links.back().collisions.size(), 1u);
  const CollisionModel model(robot, {object("ball", Shape::sphere(0.05), Eigen::Vector3d(0.5, 0, 0))});
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  model.calcDistances(kinematics, data);
  EXPECT_NEAR(data.pair[0].distance, 0.5 - 0.1 - 0.05, 1e-6);  // cube half-size 0.1

  const rhomp::test::TempFile broken("broken.stl", "this is not a mesh");
  const RobotModel bad = probe("<mesh filename=\"" + broken.path() + "\"/>");
  try {
    CollisionModel failing(bad, {});
    FAIL() << "no error for a broken mesh";
  } catch (const rhomp::InputError& error) {
    EXPECT_NE(std::string(error.what()).find(broken.path()), std::string::npos) << error.what();
  }
}

TEST(CollisionModel, CalcOverwritesNanFilledData) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto& pose : data.shape_pose) pose.matrix().setConstant(nan);
  for (auto& pair : data.pair) pair.distance = nan, pair.point_a.setConstant(nan), pair.normal.setConstant(nan);
  Eigen::VectorXd gradient = Eigen::VectorXd::Constant(robot.dof(), nan);
  EXPECT_TRUE(std::isfinite(model.calcCostAndGradient(kinematics, data, CollisionCostParams{}, gradient)));
  EXPECT_TRUE(gradient.allFinite());
  for (const PairDistance& pair : data.pair) EXPECT_TRUE(std::isfinite(pair.distance));
}

TEST(CollisionModel, CapsuleBoxDistanceMatchesGjk) {
  // rhomp's exact segment-box distance against FCL's GJK at 1e-12, for capsules and spheres on
  // both sides of the pair, at random poses around a tilted box.
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d size(0.3, 0.2, 0.1);
  const Eigen::Isometry3d box_pose = rhomp::poseFromXyzRpy(Eigen::Vector3d(0.1, -0.05, 0.02), Eigen::Vector3d(0.3, -0.2, 0.5));
  fcl::DistanceRequestd request(true, false, 0.0, 0.0, 1e-12);
  int compared = 0;
  for (const std::string& geometry : {std::string("<capsule radius=\"0.03\" length=\"0.25\"/>"), std::string("<sphere radius=\"0.04\"/>")}) {
    const RobotModel robot = probe(geometry);
    const CollisionModel model(robot, {{"box", Shape::box(size), box_pose}});
    KinematicsData kinematics = robot.createData();
    CollisionData data = model.createData();
    const auto tool_shape = geometry.find("capsule") != std::string::npos
                                ? std::shared_ptr<fcl::CollisionGeometryd>(std::make_shared<fcl::Capsuled>(0.03, 0.25))
                                : std::shared_ptr<fcl::CollisionGeometryd>(std::make_shared<fcl::Sphered>(0.04));
    const fcl::Boxd box(size);
    for (int trial = 0; trial < 200; ++trial) {
      const Eigen::Vector4d q(0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng), 3.0 * u(rng));
      robot.calcKinematics(kinematics, q);
      model.calcDistances(kinematics, data);
      if (data.pair[0].distance < 1e-3) continue;  // penetration goes through FCL anyway
      fcl::DistanceResultd result;
      fcl::distance(tool_shape.get(), data.shape_pose[0], &box, box_pose, request, result);
      EXPECT_NEAR(data.pair[0].distance, result.min_distance, 1e-8);
      EXPECT_LT((data.pair[0].point_a - result.nearest_points[0]).norm(), 1e-5);
      EXPECT_NEAR((data.pair[0].point_a - data.pair[0].point_b).norm(), data.pair[0].distance, 1e-12);
      ++compared;
    }
  }
  EXPECT_GT(compared, 200);
}

TEST(CollisionModel, CarriedObjectsMoveWithTheirLink) {
  // A ball carried 10 cm in front of the probe's tool near a wall: the ball-wall pair exists
  // (the ball is carriable) and its gradient follows the tool's Jacobian.
  const RobotModel robot = probe("<sphere radius=\"0.02\"/>");
  CollisionPairOptions options;
  options.carriable_objects = {"ball"};
  options.excluded = {{"tool", "ball"}};
  const CollisionModel model(robot, {object("ball", Shape::sphere(0.04), Eigen::Vector3d::Zero()),
                                     object("wall", Shape::box(Eigen::Vector3d(1, 0.05, 1)), Eigen::Vector3d(0, 0.2, 0))},
                             options);
  ASSERT_EQ(model.pairName(static_cast<int>(model.pairs().size()) - 1), "ball/wall");
  const int tool = robot.linkIndex("tool");
  const Eigen::Isometry3d in_tool = rhomp::poseFromXyzRpy(Eigen::Vector3d(0.0, 0.1, 0.0), Eigen::Vector3d::Zero());
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  data.object_carrier[0] = tool;
  const CollisionCostParams params{0.1, 1.0, 1.0};
  auto cost = [&](const Eigen::Vector4d& q, Eigen::VectorXd* gradient) {
    robot.calcKinematics(kinematics, q);
    data.object_pose[0] = kinematics.link_pose[tool] * in_tool;
    Eigen::VectorXd unused(4);
    return model.calcCostAndGradient(kinematics, data, params, gradient ? *gradient : unused);
  };
  const Eigen::Vector4d q(0.08, -0.02, 0.01, 0.4);
  Eigen::VectorXd gradient(4);
  ASSERT_GT(cost(q, &gradient), 0.0);
  for (int i = 0; i < 4; ++i) {
    Eigen::Vector4d plus = q, minus = q;
    plus[i] += kFiniteDifferenceStep;
    minus[i] -= kFiniteDifferenceStep;
    EXPECT_NEAR(gradient[i], (cost(plus, nullptr) - cost(minus, nullptr)) / (2 * kFiniteDifferenceStep), 1e-6) << i;
  }
  EXPECT_GT(std::abs(gradient[1]), 1e-3) << "moving the tool along y moves the ball to the wall";
  EXPECT_GT(std::abs(gradient[3]), 1e-3) << "rolling the tool swings the ball: the roll column must see it";
}
