#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>
#include <random>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include "common/input_error.hpp"
#include "common/pose.hpp"
#include "robot/collision_model.hpp"
#include "robot/convex_hull.hpp"
#include "scenario/scene_file.hpp"
#include "test_support.hpp"

using namespace rhomp::robot;
using rhomp::test::kFiniteDifferenceStep;

// Every malloc of the process while `counting` is set, for the no-allocation test of the Hessian.
#include "malloc_counter.hpp"
using rhomp::test::allocations;
using rhomp::test::counting;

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

/// Central differences of grad d of pair `pair` (rows of calcDistancesAndJacobian) around q;
/// `prepare(q)` sets the kinematics and the poses of carried objects. Leaves the data at q.
template <typename Prepare>
Eigen::MatrixXd numericDistanceHessian(const CollisionModel& model, KinematicsData& kinematics, CollisionData& data, int pair,
                                       const Eigen::VectorXd& q, Prepare prepare, double step) {
  const Eigen::Index dof = q.size(), pairs = static_cast<Eigen::Index>(model.pairs().size());
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::VectorXd distance(pairs);
  Eigen::MatrixXd jacobian(pairs, dof), numeric(dof, dof);
  for (Eigen::Index i = 0; i < dof; ++i) {
    Eigen::VectorXd plus = q, minus = q;
    plus[i] += step;
    minus[i] -= step;
    prepare(plus);
    model.calcDistancesAndJacobian(kinematics, data, inf, distance, jacobian);
    const Eigen::VectorXd gradient_plus = jacobian.row(pair).transpose();
    prepare(minus);
    model.calcDistancesAndJacobian(kinematics, data, inf, distance, jacobian);
    numeric.col(i) = (gradient_plus - jacobian.row(pair).transpose()) / (2 * step);
  }
  prepare(q);
  model.calcDistances(kinematics, data);
  return numeric;
}

/// max |analytic - numeric| relative to the largest entry of the numeric Hessian (plus 1e-4,
/// above the differences' rounding noise of about 1e-10, for Hessians that vanish).
double relativeMismatch(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  return (analytic - numeric).cwiseAbs().maxCoeff() / (numeric.cwiseAbs().maxCoeff() + 1e-4);
}

/// "sphere-capsule", "capsule-box", ...: the shape kinds of a pair, in the order sphere,
/// capsule, cylinder, box, mesh.
std::string pairKinds(const CollisionModel& model, int pair) {
  auto rank = [](Shape::Kind k) {
    switch (k) {
      case Shape::Kind::Sphere: return 0;
      case Shape::Kind::Capsule: return 1;
      case Shape::Kind::Cylinder: return 2;
      case Shape::Kind::Box: return 3;
      case Shape::Kind::Mesh: break;
    }
    return 4;
  };
  const char* names[] = {"sphere", "capsule", "cylinder", "box", "mesh"};
  const int a = rank(model.shapes()[model.pairs()[pair].a].shape.kind), b = rank(model.shapes()[model.pairs()[pair].b].shape.kind);
  return std::string(names[std::min(a, b)]) + "-" + names[std::max(a, b)];
}

/// Largest relative Hessian mismatch and the number of pairs checked, per kind of pair.
struct MismatchTable {
  std::map<std::string, std::pair<double, int>> rows;
  void add(const std::string& kind, double mismatch) {
    auto& row = rows[kind];
    row.first = std::max(row.first, mismatch);
    ++row.second;
  }
  int count(const std::string& kind) const { return rows.count(kind) ? rows.at(kind).second : 0; }
  void print(const std::string& title) const {
    std::cout << title << ": largest relative Hess d mismatch per pair kind (pairs checked)\n";
    for (const auto& [kind, row] : rows) std::cout << "  " << kind << ": " << row.first << " (" << row.second << ")\n";
  }
};

/// Moves environment object `object` (a static one) along `direction` from `center` until the
/// distance of pair `pair` is about `target`; random orientation from the caller.
void placeObjectAt(const CollisionModel& model, const KinematicsData& kinematics, CollisionData& data, int object, int pair,
                   const Eigen::Vector3d& center, const Eigen::Vector3d& direction, const Eigen::Matrix3d& rotation,
                   double target) {
  double offset = model.shapes()[model.pairs()[pair].a].bound_radius + model.shapes()[model.pairs()[pair].b].bound_radius;
  for (int iteration = 0; iteration < 8; ++iteration) {
    data.object_pose[object].linear() = rotation;
    data.object_pose[object].translation() = center + offset * direction;
    model.calcDistances(kinematics, data);
    offset += target - data.pair[pair].distance;
  }
  data.object_pose[object].translation() = center + offset * direction;
  model.calcDistances(kinematics, data);
}

/// q moved by Gauss-Newton steps on the joints until pair `pair` is at distance `target`.
Eigen::VectorXd reachDistance(const RobotModel& robot, const CollisionModel& model, KinematicsData& kinematics,
                              CollisionData& data, int pair, Eigen::VectorXd q, double target) {
  const Eigen::Index pairs = static_cast<Eigen::Index>(model.pairs().size());
  Eigen::VectorXd distance(pairs);
  Eigen::MatrixXd jacobian(pairs, robot.dof());
  for (int iteration = 0; iteration < 30; ++iteration) {
    robot.calcKinematics(kinematics, q);
    model.calcDistancesAndJacobian(kinematics, data, std::numeric_limits<double>::infinity(), distance, jacobian);
    const Eigen::VectorXd g = jacobian.row(pair).transpose();
    if (std::abs(distance[pair] - target) < 1e-6 || g.squaredNorm() == 0.0) break;
    q -= (distance[pair] - target) / g.squaredNorm() * g;
    q = q.cwiseMax(robot.lowerLimits()).cwiseMin(robot.upperLimits());
  }
  return q;
}

/// Each primitive twice: as the probe's URDF geometry and, of other sizes, as an object's shape.
std::vector<std::pair<std::string, Shape>> probeAndObjectPrimitives() {
  return {{"<sphere radius=\"0.05\"/>", Shape::sphere(0.07)},
          {"<capsule radius=\"0.03\" length=\"0.2\"/>", Shape::capsule(0.04, 0.15)},
          {"<cylinder radius=\"0.04\" length=\"0.12\"/>", Shape::cylinder(0.05, 0.1)},
          {"<box size=\"0.1 0.16 0.06\"/>", Shape::box(Eigen::Vector3d(0.12, 0.08, 0.2))}};
}

int pairIndex(const CollisionModel& model, const std::string& name) {
  for (int p = 0; p < static_cast<int>(model.pairs().size()); ++p)
    if (model.pairName(p) == name) return p;
  ADD_FAILURE() << "no pair " << name;
  return 0;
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

TEST(CollisionModel, CostIsC2AndZeroBeyondTheMargin) {
  const CollisionCostParams params{0.05, 2.0, 3.0};
  const double ws = params.weight * params.slope, dl = params.margin;
  auto c = [&](double d) { return CollisionModel::pairCost(d, params); };
  auto c1 = [&](double d) { return CollisionModel::pairCostDerivative(d, params); };
  auto c2 = [&](double d) { return CollisionModel::pairCostSecondDerivative(d, params); };
  for (const double d : {0.06, dl + 1e-12}) EXPECT_EQ(c(d) + c1(d) + c2(d), 0.0) << d;
  // The formula: w s u^3 (2 - u) inside, w s (1 - 2 d / d_l) in penetration.
  for (const double d : {0.01, 0.025, 0.04}) {
    const double u = (dl - d) / dl;
    EXPECT_NEAR(c(d), ws * u * u * u * (2 - u), 1e-14) << d;
  }
  EXPECT_NEAR(c(-0.02), ws * (1 + 2 * 0.02 / dl), 1e-14);
  // At contact: c = w s, c' = -2 w s / d_l, c'' = 0.
  EXPECT_NEAR(c(0.0), ws, 1e-14);
  EXPECT_NEAR(c1(0.0), -2 * ws / dl, 1e-12);
  EXPECT_EQ(c2(0.0), 0.0);
  // Value, slope and curvature continuous at d = 0 and at d = margin, seen from both sides.
  for (const double kink : {0.0, dl}) {
    for (const double h : {1e-6, 1e-9}) {
      EXPECT_NEAR(c(kink - h), c(kink + h), 2 * h * 2 * ws / dl + 1e-15) << kink;
      EXPECT_NEAR(c1(kink - h), c1(kink + h), 1e-12 + 30 * ws / (dl * dl) * h) << kink;
      EXPECT_NEAR(c2(kink - h), c2(kink + h), 1e-12 + 30 * ws / (dl * dl * dl) * h) << kink;
    }
  }
  // Derivatives against central differences, on both branches and near both joints.
  for (const double d : {-0.02, -1e-4, 1e-4, 0.01, 0.03, 0.049, 0.0499}) {
    const double h = 1e-6;
    EXPECT_NEAR(c1(d), (c(d + h) - c(d - h)) / (2 * h), 1e-7 * ws / dl) << d;
    EXPECT_NEAR(c2(d), (c1(d + h) - c1(d - h)) / (2 * h), 1e-6 * ws / (dl * dl)) << d;
  }
}

TEST(CollisionModel, ResidualsReproduceCostAndGradient) {
  // 1/2 |rho|^2 = c and J^T rho = grad c, at humanoid configurations with pairs within the margin
  // (penetrating ones included), and rho' = c' / rho along d (-> 0 at d_l: C1).
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  const CollisionCostParams params{0.08, 2.0, 1.5};
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  const int pairs = static_cast<int>(model.pairs().size());
  Eigen::VectorXd residual(pairs), gradient(robot.dof());
  Eigen::MatrixXd jacobian(pairs, robot.dof());
  std::mt19937 rng(21);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    robot.calcKinematics(kinematics, rhomp::test::randomConfiguration(robot, rng, 0.1));
    const double cost = model.calcCostAndGradient(kinematics, data, params, gradient);
    model.calcResiduals(kinematics, data, params, residual, jacobian);
    if (cost == 0.0) continue;
    ++checked;
    EXPECT_NEAR(0.5 * residual.squaredNorm(), cost, 1e-12 * (1 + cost));
    const Eigen::VectorXd projected = jacobian.transpose() * residual;
    EXPECT_LT((projected - gradient).lpNorm<Eigen::Infinity>(), 1e-10 * (1 + gradient.lpNorm<Eigen::Infinity>()));
  }
  EXPECT_GE(checked, 10);
  // rho(d) of one pair: the probe sphere above a ball, moved along the line of centres.
  const RobotModel probe_robot = probe("<sphere radius=\"0.1\"/>");
  const CollisionModel probe_model(probe_robot, {object("ball", Shape::sphere(0.1), Eigen::Vector3d::Zero())});
  KinematicsData probe_kinematics = probe_robot.createData();
  CollisionData probe_data = probe_model.createData();
  Eigen::VectorXd rho(1);
  Eigen::MatrixXd rho_jacobian(1, 4);
  auto residualAt = [&](double d, double* slope) {
    probe_robot.calcKinematics(probe_kinematics, Eigen::Vector4d(0, 0, 0.2 + d, 0));
    probe_model.calcResiduals(probe_kinematics, probe_data, params, rho, rho_jacobian);
    if (slope) *slope = rho_jacobian(0, 2);  // d rho / dz = rho'(d)
    return rho[0];
  };
  for (const double d : {-0.01, 0.02, 0.05, 0.079}) {
    double slope = 0.0;
    residualAt(d, &slope);
    const double h = 1e-6;
    EXPECT_NEAR(slope, (residualAt(d + h, nullptr) - residualAt(d - h, nullptr)) / (2 * h), 1e-6) << d;
  }
  double slope_near_margin = 1.0;  // rho' ~ sqrt(d_l - d) near the margin
  residualAt(params.margin - 1e-12, &slope_near_margin);
  EXPECT_LT(std::abs(slope_near_margin), 1e-3);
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

namespace {

/// ASCII STL facets of the unit cube centred at `center`.
std::string cubeFacets(const Eigen::Vector3d& center) {
  std::string stl;
  const int faces[12][3][3] = {
      {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}}, {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}}, {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}},
      {{0, 0, 1}, {1, 1, 1}, {0, 1, 1}}, {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}}, {{0, 0, 0}, {1, 0, 1}, {0, 0, 1}},
      {{0, 1, 0}, {1, 1, 1}, {1, 1, 0}}, {{0, 1, 0}, {0, 1, 1}, {1, 1, 1}}, {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}},
      {{0, 0, 0}, {0, 1, 1}, {0, 1, 0}}, {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}}, {{1, 0, 0}, {1, 1, 1}, {1, 0, 1}}};
  for (const auto& face : faces) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (const auto& v : face)
      stl += "vertex " + std::to_string(v[0] - 0.5 + center.x()) + " " + std::to_string(v[1] - 0.5 + center.y()) + " " +
             std::to_string(v[2] - 0.5 + center.z()) + "\n";
    stl += "endloop\nendfacet\n";
  }
  return stl;
}

/// Distances of the probe's mesh (at q = 0) to a ball at each position, with the given mesh model.
std::vector<double> meshDistances(const std::string& mesh_file, MeshCollision meshes, const std::vector<Eigen::Vector3d>& balls) {
  const RobotModel robot = probe("<mesh filename=\"" + mesh_file + "\" scale=\"0.2 0.2 0.2\"/>");
  CollisionPairOptions options;
  options.meshes = meshes;
  std::vector<double> distances;
  for (const Eigen::Vector3d& ball : balls) {
    const CollisionModel model(robot, {object("ball", Shape::sphere(0.05), ball)}, options);
    KinematicsData kinematics = robot.createData();
    CollisionData data = model.createData();
    model.calcDistances(kinematics, data);
    distances.push_back(data.pair[0].distance);
  }
  return distances;
}

}  // namespace

TEST(CollisionModel, CollisionMeshLoadsAsHullOrBvh) {
  const rhomp::test::TempFile mesh("cube.stl", "solid cube\n" + cubeFacets(Eigen::Vector3d::Zero()) + "endsolid cube\n");
  for (const MeshCollision meshes : {MeshCollision::ConvexHull, MeshCollision::Exact})
    EXPECT_NEAR(meshDistances(mesh.path(), meshes, {Eigen::Vector3d(0.5, 0, 0)})[0], 0.5 - 0.1 - 0.05, 1e-6);  // half-size 0.1
  const RobotModel robot = probe("<mesh filename=\"" + mesh.path() + "\" scale=\"0.2 0.2 0.2\"/>");

  const rhomp::test::TempFile broken("broken.stl", "this is not a mesh");
  const RobotModel bad = probe("<mesh filename=\"" + broken.path() + "\"/>");
  try {
    CollisionModel failing(bad, {});
    FAIL() << "no error for a broken mesh";
  } catch (const rhomp::InputError& error) {
    EXPECT_NE(std::string(error.what()).find(broken.path()), std::string::npos) << error.what();
  }
}

TEST(CollisionModel, ConvexHullFillsConcavitiesAndNeverLiesBeyondTheMesh) {
  // Two cubes (unit cubes at x = -2 and 2, scaled by 0.2: half-size 0.1 at x = -0.4 and 0.4).
  const rhomp::test::TempFile mesh("two_cubes.stl", "solid two\n" + cubeFacets(Eigen::Vector3d(-2, 0, 0)) +
                                                         cubeFacets(Eigen::Vector3d(2, 0, 0)) + "endsolid two\n");
  const std::vector<Eigen::Vector3d> balls{{0, 0, 0}, {0, 0.3, 0}, {0.8, 0, 0}, {0.4, 0, 0.5}};
  const std::vector<double> hull = meshDistances(mesh.path(), MeshCollision::ConvexHull, balls);
  const std::vector<double> exact = meshDistances(mesh.path(), MeshCollision::Exact, balls);
  EXPECT_NEAR(exact[0], 0.3 - 0.05, 1e-6);  // in the gap between the cubes
  EXPECT_LT(hull[0], 0.0);                  // inside the hull: penetrating
  EXPECT_NEAR(hull[1], 0.3 - 0.1 - 0.05, 1e-6);  // beside the gap: to the hull's flat side
  for (std::size_t i = 0; i < balls.size(); ++i) EXPECT_LE(hull[i], exact[i] + 1e-9) << i;
  EXPECT_NEAR(hull[2], exact[2], 1e-6);  // beyond a cube's outer face both agree
  EXPECT_NEAR(hull[3], exact[3], 1e-6);

  const rhomp::test::TempFile flat("flat.stl", "solid f\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                                               "vertex 0 1 0\nendloop\nendfacet\nendsolid f\n");
  try {
    meshDistances(flat.path(), MeshCollision::ConvexHull, {Eigen::Vector3d(1, 1, 1)});
    FAIL() << "no error for a flat mesh";
  } catch (const rhomp::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("flat.stl: no convex hull of its 3 vertices"), std::string::npos) << error.what();
  }
  EXPECT_EQ(meshDistances(flat.path(), MeshCollision::Exact, {Eigen::Vector3d(0, 0, 1)}).size(), 1u);  // exact still works
}

TEST(ConvexHull, SimplifiedHullsHaveFewVerticesAndAConservativeInflation) {
  // 3000 points on a sphere of radius 0.1 m (a finely tessellated round link).
  TriangleMesh sphere;
  const int n = 3000;
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / n, r = std::sqrt(1.0 - z * z), phi = M_PI * (3.0 - std::sqrt(5.0)) * k;
    sphere.vertices.emplace_back(0.1 * r * std::cos(phi), 0.1 * r * std::sin(phi), 0.1 * z);
  }
  const TriangleMesh hull = convexHull(sphere, "sphere");
  EXPECT_EQ(hull.vertices.size(), sphere.vertices.size());  // every point is extreme
  const SimplifiedHull simple = simplifyHull(hull, 1e-3, "sphere");
  std::cout << "[ hull ] " << hull.vertices.size() << " vertices -> " << simple.mesh.vertices.size() << ", inflation "
            << simple.inflation << " m\n";
  EXPECT_LT(simple.mesh.vertices.size(), hull.vertices.size() / 4);
  EXPECT_GT(simple.inflation, 0.0);
  EXPECT_LT(simple.inflation, 1.5e-3);
  // Grown by the inflation it holds every point: no point lies farther above a face plane.
  double worst = 0.0;
  for (const Eigen::Vector3d& p : hull.vertices)
    for (const Eigen::Vector3i& t : simple.mesh.triangles) {
      const Eigen::Vector3d& a = simple.mesh.vertices[t[0]];
      const Eigen::Vector3d normal = (simple.mesh.vertices[t[1]] - a).cross(simple.mesh.vertices[t[2]] - a).normalized();
      worst = std::max(worst, normal.dot(p - a));
    }
  EXPECT_LE(worst, simple.inflation + 1e-12);
  // Its vertices are points of the hull: it lies inside.
  for (const Eigen::Vector3d& v : simple.mesh.vertices) EXPECT_NEAR(v.norm(), 0.1, 1e-12);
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
  // The Hessian's work space too, at a configuration with pairs within the margin.
  for (auto* work : {&data.jacobian_a, &data.jacobian_b, &data.jacobian_derivative}) work->setConstant(nan);
  data.contact_rows.setConstant(nan);
  data.contact_solved.setConstant(nan);
  data.distance_gradient.setConstant(nan);
  data.distance_hessian.setConstant(nan);
  std::mt19937 rng(7);
  robot.calcKinematics(kinematics, rhomp::test::randomConfiguration(robot, rng, 0.1));
  Eigen::MatrixXd hessian = Eigen::MatrixXd::Constant(robot.dof(), robot.dof(), nan);
  gradient.setConstant(nan);
  EXPECT_GT(model.calcCostGradientAndHessian(kinematics, data, CollisionCostParams{0.1, 1.0, 1.0}, gradient, hessian), 0.0);
  EXPECT_TRUE(gradient.allFinite());
  EXPECT_TRUE(hessian.allFinite());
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

TEST(CollisionModel, SphereSphereHessianIsAnalytic) {
  // Probe sphere (centre on the roll axis) and a ball: Hess d = (I - n n^T) / |c_a - c_b| on the
  // three slides, zero in the roll.
  const RobotModel robot = probe("<sphere radius=\"0.1\"/>");
  const CollisionModel model(robot, {object("ball", Shape::sphere(0.2), Eigen::Vector3d(1, 0.5, 0))});
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  const Eigen::Vector4d q(0.2, 0.1, 0.3, 0.7);
  robot.calcKinematics(kinematics, q);
  model.calcDistances(kinematics, data);
  Eigen::VectorXd gradient(4);
  Eigen::MatrixXd hessian(4, 4);
  model.calcDistanceHessian(kinematics, data, 0, gradient, hessian);
  EXPECT_TRUE(data.pair[0].hessian_exact);
  const Eigen::Vector3d difference = Eigen::Vector3d(0.2, 0.1, 0.3) - Eigen::Vector3d(1, 0.5, 0);
  const Eigen::Vector3d n = difference.normalized();
  Eigen::Matrix4d expected = Eigen::Matrix4d::Zero();
  expected.topLeftCorner<3, 3>() = (Eigen::Matrix3d::Identity() - n * n.transpose()) / difference.norm();
  EXPECT_LT((hessian - expected).cwiseAbs().maxCoeff(), 1e-12) << hessian;
  EXPECT_LT((gradient.head<3>() - n).norm(), 1e-12);
}

TEST(CollisionModel, DistanceHessianOfEveryFeatureMatchesFiniteDifferences) {
  // The probe (slides and a roll) as sphere, capsule, cylinder or box against each primitive at
  // random poses: faces, edges, vertices, cylinder sides, caps and rims, capsule sides and caps.
  const std::vector<std::pair<std::string, Shape>> shapes = probeAndObjectPrimitives();
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MismatchTable table;
  int approximate = 0;
  for (const auto& [geometry, unused] : shapes) {
    const RobotModel robot = probe(geometry);
    for (const auto& [unused_geometry, shape] : shapes) {
      const CollisionModel model(robot, {object("thing", shape, Eigen::Vector3d::Zero())});
      KinematicsData kinematics = robot.createData();
      CollisionData data = model.createData();
      auto prepare = [&](const Eigen::VectorXd& q) { robot.calcKinematics(kinematics, q); };
      Eigen::VectorXd gradient(4);
      Eigen::MatrixXd hessian(4, 4);
      for (int trial = 0; trial < 30; ++trial) {
        const Eigen::Vector4d q(0, 0, 0, 3.0 * u(rng));
        prepare(q);
        const Eigen::Vector3d direction = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
        const Eigen::Matrix3d rotation = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), 3.0 * Eigen::Vector3d(u(rng), u(rng), u(rng))).linear();
        placeObjectAt(model, kinematics, data, 0, 0, Eigen::Vector3d::Zero(), direction, rotation, 0.01 + 0.04 * (1 + u(rng)));
        if (!(data.pair[0].distance > 2e-3)) continue;
        model.calcDistanceHessian(kinematics, data, 0, gradient, hessian);
        if (!data.pair[0].hessian_exact) {
          ++approximate;
          continue;
        }
        const Eigen::MatrixXd numeric = numericDistanceHessian(model, kinematics, data, 0, q, prepare, 1e-6);
        const double mismatch = relativeMismatch(hessian, numeric);
        table.add(pairKinds(model, 0), mismatch);
        EXPECT_LT(mismatch, 1e-5) << geometry << " against " << toString(shape.kind) << ", trial " << trial << "\n"
                                  << hessian << "\n numeric\n" << numeric;
        EXPECT_LT((hessian - hessian.transpose()).cwiseAbs().maxCoeff(), 1e-14);
      }
    }
  }
  table.print("probe against primitives");
  std::cout << "  approximate (feature switch within tolerance): " << approximate << "\n";
  for (const auto& [kind, row] : table.rows) EXPECT_GE(row.second, 20) << kind;
  EXPECT_EQ(table.rows.size(), 10u);
}

TEST(CollisionModel, RoundedPrimitivesHaveSmoothDistancesAndExactHessians) {
  // With smoothing, every pair of primitives (probe against object) at random poses, separated
  // or penetrating by up to 5 mm: the distance lies between the exact one minus the two growths
  // and (when separated) the exact one, its gradient and Hessian match central differences, and
  // the Newton iteration converges (hessian_exact wherever separated, and for sphere/capsule
  // pairs also in penetration: no feature switches left).
  const std::vector<std::pair<std::string, Shape>> shapes = probeAndObjectPrimitives();
  CollisionPairOptions rounded;
  rounded.smoothing = 1e-3;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MismatchTable table;
  double worst_gradient = 0.0;
  for (const auto& [geometry, unused] : shapes) {
    const RobotModel robot = probe(geometry);
    for (const auto& [unused_geometry, shape] : shapes) {
      const std::vector<EnvironmentObject> objects = {object("thing", shape, Eigen::Vector3d::Zero())};
      const CollisionModel model(robot, objects, rounded), exact(robot, objects);
      KinematicsData kinematics = robot.createData();
      CollisionData data = model.createData(), exact_data = exact.createData();
      auto prepare = [&](const Eigen::VectorXd& q) { robot.calcKinematics(kinematics, q); };
      Eigen::VectorXd gradient(4), distance(1);
      Eigen::MatrixXd hessian(4, 4), jacobian(1, 4);
      for (int trial = 0; trial < 20; ++trial) {
        const Eigen::Vector4d q(0, 0, 0, 3.0 * u(rng));
        prepare(q);
        const Eigen::Vector3d direction = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
        const Eigen::Matrix3d rotation = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), 3.0 * Eigen::Vector3d(u(rng), u(rng), u(rng))).linear();
        const double target = trial % 4 == 0 ? -0.005 * (1 + u(rng)) / 2 : 0.005 + 0.04 * (1 + u(rng));
        placeObjectAt(model, kinematics, data, 0, 0, Eigen::Vector3d::Zero(), direction, rotation, target);
        const std::string label = geometry + " against " + toString(shape.kind) + ", trial " + std::to_string(trial);
        exact_data.object_pose = data.object_pose;
        exact.calcDistances(kinematics, exact_data);
        const double growth = model.shapes()[0].bound_radius - exact.shapes()[0].bound_radius +
                              model.shapes()[1].bound_radius - exact.shapes()[1].bound_radius;
        if (exact_data.pair[0].distance > 0.0) {  // (penetration depths of FCL's contact query are approximate)
          EXPECT_LE(data.pair[0].distance, exact_data.pair[0].distance + 1e-9) << label;
        }
        EXPECT_GE(data.pair[0].distance, exact_data.pair[0].distance - growth - 1e-9) << label;
        model.calcDistanceHessian(kinematics, data, 0, gradient, hessian);
        auto capsuleLike = [&](int shape) {
          const Shape::Kind kind = model.shapes()[shape].shape.kind;
          return kind == Shape::Kind::Sphere || kind == Shape::Kind::Capsule;
        };
        const bool capsules = capsuleLike(model.pairs()[0].a) && capsuleLike(model.pairs()[0].b);
        if (data.pair[0].distance > 0.0 || capsules) {
          EXPECT_TRUE(data.pair[0].hessian_exact) << label;
        }
        Eigen::VectorXd numeric_gradient(4);
        for (int i = 0; i < 4; ++i) {
          Eigen::VectorXd plus = q, minus = q;
          plus[i] += 1e-6, minus[i] -= 1e-6;
          prepare(plus);
          model.calcDistancesAndJacobian(kinematics, data, 1.0, distance, jacobian);
          const double d_plus = distance[0];
          prepare(minus);
          model.calcDistancesAndJacobian(kinematics, data, 1.0, distance, jacobian);
          numeric_gradient[i] = (d_plus - distance[0]) / 2e-6;
        }
        worst_gradient = std::max(worst_gradient, (gradient - numeric_gradient).cwiseAbs().maxCoeff());
        EXPECT_LT((gradient - numeric_gradient).cwiseAbs().maxCoeff(), 1e-7) << label;
        const Eigen::MatrixXd numeric = numericDistanceHessian(model, kinematics, data, 0, q, prepare, 1e-7);
        const double mismatch = relativeMismatch(hessian, numeric);
        table.add(pairKinds(model, 0), mismatch);
        EXPECT_LT(mismatch, 1e-5) << label << "\n" << hessian << "\n numeric\n" << numeric;
      }
    }
  }
  table.print("rounded probe against rounded primitives");
  std::cout << "  largest gradient mismatch " << worst_gradient << "\n";
  EXPECT_EQ(table.rows.size(), 10u);
}

TEST(CollisionModel, RoundingRemovesTheKinkOfParallelFaces) {
  // A box 20 mm above a box, faces parallel: rolling it by +-1e-7 rad tilts one or the other
  // edge down, so the exact distance's roll derivative jumps (by the face's half width); the
  // rounded one changes by its curvature only.
  const RobotModel robot = probe("<box size=\"0.1 0.16 0.06\"/>");
  const std::vector<EnvironmentObject> objects = {object("slab", Shape::box(Eigen::Vector3d(0.3, 0.3, 0.1)), Eigen::Vector3d(0, 0, -0.1))};
  CollisionPairOptions rounded;
  rounded.smoothing = 1e-3;
  auto rollDerivativeJump = [&](const CollisionPairOptions& options) {
    const CollisionModel model(robot, objects, options);
    KinematicsData kinematics = robot.createData();
    CollisionData data = model.createData();
    Eigen::VectorXd distance(1);
    Eigen::MatrixXd jacobian(1, 4);
    double derivative[2];
    for (int side = 0; side < 2; ++side) {
      robot.calcKinematics(kinematics, Eigen::Vector4d(0, 0, 0, side == 0 ? -1e-7 : 1e-7));
      model.calcDistancesAndJacobian(kinematics, data, 1.0, distance, jacobian);
      EXPECT_NEAR(distance[0], 0.02, 0.01);
      derivative[side] = jacobian(0, 3);
    }
    return std::abs(derivative[1] - derivative[0]);
  };
  EXPECT_NEAR(rollDerivativeJump({}), 0.16, 1e-6);  // from -0.08 to 0.08: the half widths
  EXPECT_LT(rollDerivativeJump(rounded), 1e-4);
}

TEST(CollisionModel, CylinderAndBoxPointsArePolishedNearRimsAndCorners) {
  // A cylinder (the cup) against a box (the obstacle) at random poses 1 .. 50 mm apart, many
  // with a rim near a box edge or corner: GJK's points, off by up to 1e-5 m there, are replaced
  // by polished ones (unpolished false), which lie on both surfaces at the distance apart.
  const RobotModel robot = probe("<cylinder radius=\"0.04\" length=\"0.1\"/>");
  const CollisionModel model(robot, {object("obstacle", Shape::box(Eigen::Vector3d(0.08, 0.06, 0.2)), Eigen::Vector3d::Zero())});
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int trials = 0, unpolished = 0;
  for (int trial = 0; trial < 400; ++trial) {
    robot.calcKinematics(kinematics, Eigen::Vector4d(0, 0, 0, 3.0 * u(rng)));
    const Eigen::Vector3d direction = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Matrix3d rotation = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), 3.0 * Eigen::Vector3d(u(rng), u(rng), u(rng))).linear();
    placeObjectAt(model, kinematics, data, 0, 0, Eigen::Vector3d::Zero(), direction, rotation, 0.0255 + 0.0245 * u(rng));
    const PairDistance& pair = data.pair[0];
    if (!(pair.distance > 1e-3)) continue;
    ++trials;
    unpolished += pair.unpolished;
    if (pair.unpolished) continue;
    EXPECT_NEAR((pair.point_a - pair.point_b).norm(), pair.distance, 1e-12) << "trial " << trial;
  }
  std::cout << "  " << unpolished << " of " << trials << " pairs kept GJK's points\n";
  EXPECT_GT(trials, 300);
  EXPECT_EQ(unpolished, 0);
}

TEST(CollisionModel, ANearlyParallelCupBottomOverABoxCornerIsPolished) {
  // Met in the carrying phase of the candy task: the cup's bottom 40 mm above the obstacle's top
  // face, tilted by 5 mrad, over the face's corner. GJK's points put the box point at the corner
  // and the rim's nearest point 0.38 rad along the rim from where it is; the polish has to walk
  // the rim and leave the corner for an edge (before, it gave up and GJK's points were used).
  const RobotModel robot = probe("<box size=\"0.08 0.06 0.2\"/>");
  const CollisionModel model(robot, {object("cup", Shape::cylinder(0.04, 0.1), Eigen::Vector3d::Zero())});
  KinematicsData kinematics = robot.createData();
  robot.calcKinematics(kinematics, Eigen::Vector4d(0.51771658842885493, -0.11736196258357881, 0.80080520700592206, 0.0));
  CollisionData data = model.createData();
  Eigen::Matrix4d cup;
  cup << 0.99998707836385436, -9.1254964666895807e-05, -0.0050827923284649211, 0.5148915833911295,
         8.8654199013356273e-05, 0.99999986504763971, -0.00051190344358562957, -0.07321061376296191,
         0.0050828383562605047, 0.00051144621807294028, 0.9999869515033738, 0.99065680560538827, 0, 0, 0, 1;
  data.object_pose[0].matrix() = cup;
  data.object_pose[0].linear() = Eigen::Quaterniond(data.object_pose[0].linear()).normalized().toRotationMatrix();
  model.calcDistances(kinematics, data);
  const PairDistance& pair = data.pair[0];
  EXPECT_FALSE(pair.unpolished);
  EXPECT_NEAR(pair.distance, 0.0396548, 1e-6);
  EXPECT_NEAR((pair.point_a - pair.point_b).norm(), pair.distance, 1e-12);
  // Both points on their surfaces: the box point on its top face, the cup point on its bottom rim.
  const Eigen::Vector3d box_point = (pair.point_a.z() < pair.point_b.z() ? pair.point_a : pair.point_b);
  const Eigen::Vector3d cup_point = data.object_pose[0].inverse() * (pair.point_a.z() < pair.point_b.z() ? pair.point_b : pair.point_a);
  EXPECT_NEAR(box_point.z(), 0.80080520700592206 + 0.1, 1e-12);
  EXPECT_NEAR(cup_point.z(), -0.05, 1e-12);
  EXPECT_NEAR(cup_point.head<2>().norm(), 0.04, 1e-12);
}

TEST(CollisionModel, HumanoidDistanceHessiansMatchFiniteDifferences) {
  // The pairs of the humanoid and the candy scene at random configurations: self pairs
  // (capsule-capsule, sphere-capsule, capsule-box with the torso, capsule-cylinder with the
  // waist), arms against table, cup and obstacle, and penetrating capsule pairs.
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  auto prepare = [&](const Eigen::VectorXd& q) { robot.calcKinematics(kinematics, q); };
  Eigen::VectorXd gradient(robot.dof());
  Eigen::MatrixXd hessian(robot.dof(), robot.dof());
  std::mt19937 rng(41);
  MismatchTable table;
  int approximate = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng, 0.05);
    prepare(q);
    model.calcDistances(kinematics, data);
    for (int p = 0; p < static_cast<int>(model.pairs().size()); ++p) {
      const double d = data.pair[p].distance;
      const bool capsules = pairKinds(model, p) == "capsule-capsule" || pairKinds(model, p) == "sphere-capsule" ||
                            pairKinds(model, p) == "sphere-sphere";
      const std::string kind = pairKinds(model, p) + (d < 0 ? " penetrating" : "");
      if (d > 0.1 || (d < 0 && !capsules) || std::abs(d) < 2e-3 || table.count(kind) >= 6) continue;
      model.calcDistanceHessian(kinematics, data, p, gradient, hessian);
      if (!data.pair[p].hessian_exact) {
        ++approximate;
        continue;
      }
      if (hessian.cwiseAbs().maxCoeff() == 0.0) continue;  // both sides static (base)
      const Eigen::MatrixXd numeric = numericDistanceHessian(model, kinematics, data, p, q, prepare, 1e-6);
      const double mismatch = relativeMismatch(hessian, numeric);
      table.add(kind, mismatch);
      EXPECT_LT(mismatch, 1e-5) << model.pairName(p) << " d = " << d << " trial " << trial;
    }
  }
  // Penetrating sphere/capsule pairs (their signed distance is analytic): rare at random
  // configurations, so the joints are moved until the pair is 1 cm deep.
  for (const char* name : {"l_forearm_link/r_forearm_link", "l_hand_link/r_upper_arm_link", "l_finger_a_link/r_finger_b_link",
                           "head_link/l_hand_link", "l_shoulder_link/r_forearm_link", "head_link/r_forearm_link"}) {
    const int p = pairIndex(model, name);
    for (int trial = 0; trial < 4; ++trial) {
      const Eigen::VectorXd q =
          reachDistance(robot, model, kinematics, data, p, rhomp::test::randomConfiguration(robot, rng, 0.1), -0.01 - 0.005 * trial);
      prepare(q);
      model.calcDistances(kinematics, data);
      if (!(data.pair[p].distance < -2e-3)) continue;
      model.calcDistanceHessian(kinematics, data, p, gradient, hessian);
      EXPECT_TRUE(data.pair[p].hessian_exact) << name;
      const Eigen::MatrixXd numeric = numericDistanceHessian(model, kinematics, data, p, q, prepare, 1e-6);
      const double mismatch = relativeMismatch(hessian, numeric);
      table.add(pairKinds(model, p) + " penetrating", mismatch);
      EXPECT_LT(mismatch, 1e-5) << name << " d = " << data.pair[p].distance;
    }
  }
  table.print("humanoid and candy scene");
  std::cout << "  approximate (skipped): " << approximate << "\n";
  for (const char* kind : {"capsule-capsule", "sphere-capsule", "capsule-box", "capsule-cylinder", "box-box",
                           "capsule-capsule penetrating", "sphere-capsule penetrating"})
    EXPECT_GE(table.count(kind), 3) << kind;
}

TEST(CollisionModel, HumanoidHessiansWithObjectsMovedNextToLinks) {
  // Pair kinds the random configurations rarely bring within reach: the candy scene's objects
  // placed (at random orientations) next to a robot shape. box-box: torso/obstacle;
  // cylinder-box: waist/obstacle; sphere-box: head/table; cylinder-cylinder: waist/cup;
  // sphere-cylinder: head/cup; capsule-cylinder: forearm/cup.
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  auto prepare = [&](const Eigen::VectorXd& q) { robot.calcKinematics(kinematics, q); };
  Eigen::VectorXd gradient(robot.dof());
  Eigen::MatrixXd hessian(robot.dof(), robot.dof());
  std::mt19937 rng(43);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MismatchTable table;
  int approximate = 0;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"torso_link", "obstacle"}, {"waist_link", "obstacle"}, {"head_link", "table"},
      {"waist_link", "cup"},      {"head_link", "cup"},       {"r_forearm_link", "cup"}};
  for (const auto& [link, name] : cases) {
    const int p = pairIndex(model, link + "/" + name), object = model.objectIndex(name);
    for (int trial = 0; trial < 8; ++trial) {
      const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng, 0.1);
      prepare(q);
      model.calcShapePoses(kinematics, data);
      const Eigen::Vector3d center = data.shape_pose[model.pairs()[p].a].translation();
      const Eigen::Vector3d direction = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
      const Eigen::Matrix3d rotation = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), 3.0 * Eigen::Vector3d(u(rng), u(rng), u(rng))).linear();
      placeObjectAt(model, kinematics, data, object, p, center, direction, rotation, 0.03 + 0.02 * u(rng));
      if (!(data.pair[p].distance > 2e-3)) continue;
      model.calcDistanceHessian(kinematics, data, p, gradient, hessian);
      if (!data.pair[p].hessian_exact) {
        ++approximate;
        continue;
      }
      const Eigen::MatrixXd numeric = numericDistanceHessian(model, kinematics, data, p, q, prepare, 1e-6);
      const double mismatch = relativeMismatch(hessian, numeric);
      table.add(pairKinds(model, p), mismatch);
      EXPECT_LT(mismatch, 1e-5) << model.pairName(p) << " trial " << trial;
    }
    data.object_pose[object] = model.environment()[object].pose;
  }
  table.print("objects next to links");
  std::cout << "  approximate (skipped): " << approximate << "\n";
  for (const char* kind : {"box-box", "cylinder-box", "sphere-box", "cylinder-cylinder", "sphere-cylinder", "capsule-cylinder"})
    EXPECT_GE(table.count(kind), 4) << kind;
}

TEST(CollisionModel, CarriedCupHessianMatchesFiniteDifferences) {
  // The cup carried by the right hand (it moves with the hand's Jacobian) against the obstacle,
  // placed next to it, and against the table.
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  CollisionPairOptions options;
  options.carriable_objects = {"cup"};
  options.excluded = {{"r_hand_link", "cup"}, {"r_finger_a_link", "cup"}, {"r_finger_b_link", "cup"}};
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()), options);
  const int cup = model.objectIndex("cup"), obstacle = model.objectIndex("obstacle"), hand = robot.linkIndex("r_hand_link");
  const int p = pairIndex(model, "cup/obstacle");
  const Eigen::Isometry3d in_hand = rhomp::poseFromXyzRpy(Eigen::Vector3d(0.02, 0.0, -0.09), Eigen::Vector3d(0.2, 0.1, 0));
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  data.object_carrier[cup] = hand;
  auto prepare = [&](const Eigen::VectorXd& q) {
    robot.calcKinematics(kinematics, q);
    data.object_pose[cup] = kinematics.link_pose[hand] * in_hand;
  };
  Eigen::VectorXd gradient(robot.dof());
  Eigen::MatrixXd hessian(robot.dof(), robot.dof());
  std::mt19937 rng(47);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  int checked = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng, 0.1);
    prepare(q);
    const Eigen::Vector3d direction = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Matrix3d rotation = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), 3.0 * Eigen::Vector3d(u(rng), u(rng), u(rng))).linear();
    placeObjectAt(model, kinematics, data, obstacle, p, data.object_pose[cup].translation(), direction, rotation, 0.03 + 0.02 * u(rng));
    if (!(data.pair[p].distance > 2e-3)) continue;
    model.calcDistanceHessian(kinematics, data, p, gradient, hessian);
    if (!data.pair[p].hessian_exact) continue;
    const Eigen::MatrixXd numeric = numericDistanceHessian(model, kinematics, data, p, q, prepare, 1e-6);
    worst = std::max(worst, relativeMismatch(hessian, numeric));
    EXPECT_LT(relativeMismatch(hessian, numeric), 1e-5) << "trial " << trial;
    EXPECT_GT(hessian.cwiseAbs().maxCoeff(), 1e-3) << "the carried cup must move with the hand";
    ++checked;
  }
  std::cout << "carried cup/obstacle: largest relative Hess d mismatch " << worst << " (" << checked << ")\n";
  EXPECT_GE(checked, 6);
}

TEST(CollisionModel, CostHessianMatchesFiniteDifferencesOfTheGradient) {
  // calcCostGradientAndHessian against central differences of calcCostAndGradient, at humanoid
  // configurations with several pairs within the margin (all with exact Hessians).
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  const CollisionCostParams params{0.08, 1.0, 2.0};
  const int dof = robot.dof();
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  Eigen::VectorXd gradient(dof), reference_gradient(dof), plus_gradient(dof), minus_gradient(dof);
  Eigen::MatrixXd hessian(dof, dof), numeric(dof, dof);
  std::mt19937 rng(53);
  int checked = 0, approximate = 0;
  double worst = 0.0;
  for (int trial = 0; trial < 200 && checked < 10; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng, 0.1);
    robot.calcKinematics(kinematics, q);
    const double cost = model.calcCostGradientAndHessian(kinematics, data, params, gradient, hessian);
    int active = 0;
    bool near_contact = false;
    for (const PairDistance& pair : data.pair) {
      active += pair.exact && pair.distance <= params.margin;
      near_contact |= pair.exact && std::abs(pair.distance) < 2e-3;
    }
    if (active < 2 || near_contact) continue;
    if (data.approximate_hessians > 0) {
      ++approximate;
      continue;
    }
    EXPECT_NEAR(cost, model.calcCostAndGradient(kinematics, data, params, reference_gradient), 1e-14);
    EXPECT_LT((gradient - reference_gradient).cwiseAbs().maxCoeff(), 1e-12);
    const double step = 1e-6;
    for (int i = 0; i < dof; ++i) {
      Eigen::VectorXd plus = q, minus = q;
      plus[i] += step;
      minus[i] -= step;
      robot.calcKinematics(kinematics, plus);
      model.calcCostAndGradient(kinematics, data, params, plus_gradient);
      robot.calcKinematics(kinematics, minus);
      model.calcCostAndGradient(kinematics, data, params, minus_gradient);
      numeric.col(i) = (plus_gradient - minus_gradient) / (2 * step);
    }
    const double mismatch = relativeMismatch(hessian, numeric);
    worst = std::max(worst, mismatch);
    EXPECT_LT(mismatch, 1e-5) << "trial " << trial << " with " << active << " pairs within the margin";
    ++checked;
  }
  std::cout << "cost Hessian: largest relative mismatch " << worst << " (" << checked << " configurations, " << approximate
            << " skipped with approximate pair Hessians)\n";
  EXPECT_GE(checked, 10);
}

TEST(CollisionModel, ApproximateHessiansAreFlagged) {
  const CollisionCostParams params{0.1, 1.0, 1.0};
  Eigen::VectorXd gradient(4);
  Eigen::MatrixXd hessian(4, 4);
  auto flagged = [&](const std::string& geometry, const EnvironmentObject& thing, const Eigen::Vector4d& q) {
    const RobotModel robot = probe(geometry);
    const CollisionModel model(robot, {thing});
    KinematicsData kinematics = robot.createData();
    CollisionData data = model.createData();
    robot.calcKinematics(kinematics, q);
    model.calcCostGradientAndHessian(kinematics, data, params, gradient, hessian);
    EXPECT_LT(data.pair[0].distance, params.margin) << geometry;
    EXPECT_TRUE(hessian.allFinite()) << geometry;
    EXPECT_LT((hessian - hessian.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(data.approximate_hessians, data.pair[0].hessian_exact ? 0 : 1);
    int within = 0;
    EXPECT_EQ(model.countApproximateHessians(kinematics, data, params.margin, &within), data.approximate_hessians) << geometry;
    EXPECT_EQ(within, 1) << geometry;
    return !data.pair[0].hessian_exact;
  };
  const EnvironmentObject slab = object("slab", Shape::box(Eigen::Vector3d(1, 1, 0.1)), Eigen::Vector3d(0, 0, -0.5));
  const EnvironmentObject tilted_slab =
      object("slab", Shape::box(Eigen::Vector3d(1, 1, 0.1)), Eigen::Vector3d(0, 0, -0.5), Eigen::Vector3d(0, 0.2, 0));
  const std::string cube = "<box size=\"0.1 0.1 0.1\"/>", rod = "<capsule radius=\"0.05\" length=\"0.3\"/>";
  // Parallel faces: the nearest points are not unique, and rolling the cube makes an edge nearest.
  EXPECT_TRUE(flagged(cube, slab, Eigen::Vector4d(0, 0, -0.35, 0)));
  // Rolled, an edge along x is nearest, still not unique, but every motion of the probe keeps
  // it parallel to the slab: exact (the pseudo-inverse of calcDistanceHessian).
  EXPECT_FALSE(flagged(cube, slab, Eigen::Vector4d(0.1, 0, -0.35, 0.3)));
  // On a tilted slab a vertex is nearest: exact.
  EXPECT_FALSE(flagged(cube, tilted_slab, Eigen::Vector4d(0.1, 0, -0.32, 0.3)));
  // A capsule lying parallel to a tilted slab cannot stay parallel when it rolls; upright over
  // it, its cap is nearest.
  EXPECT_TRUE(flagged(rod, object("slab", Shape::box(Eigen::Vector3d(1, 1, 0.1)), Eigen::Vector3d(0, 0, -0.5), Eigen::Vector3d(0.3, 0, 0)),
                      Eigen::Vector4d(0, 0, -0.36, 0.3 + M_PI / 2)));
  EXPECT_FALSE(flagged(rod, tilted_slab, Eigen::Vector4d(0, 0, -0.25, 0.2)));
  // The segment parameter at its clamp: a ball level with the end of an upright capsule.
  EXPECT_TRUE(flagged(rod, object("ball", Shape::sphere(0.05), Eigen::Vector3d(0.15, 0, 0.15)), Eigen::Vector4d::Zero()));
  EXPECT_FALSE(flagged(rod, object("ball", Shape::sphere(0.05), Eigen::Vector3d(0.15, 0, 0.1)), Eigen::Vector4d::Zero()));
  // A sphere right above an edge of a box face: face and edge meet there.
  EXPECT_TRUE(flagged("<sphere radius=\"0.05\"/>", slab, Eigen::Vector4d(0.5, 0.2, -0.35, 0)));
  EXPECT_FALSE(flagged("<sphere radius=\"0.05\"/>", slab, Eigen::Vector4d(0.4, 0.2, -0.35, 0)));
  // Penetration of a box (FCL's contact query) is approximate, of capsules exact.
  EXPECT_TRUE(flagged("<sphere radius=\"0.05\"/>", slab, Eigen::Vector4d(0.1, 0.2, -0.42, 0)));
  EXPECT_FALSE(flagged(rod, object("rod", Shape::capsule(0.05, 0.3), Eigen::Vector3d(0.06, 0.02, 0.1), Eigen::Vector3d(0.3, M_PI / 2, 0)),
                       Eigen::Vector4d(0.01, -0.02, 0.03, 0.2)));
  // A mesh point counts as a face: approximate.
  const rhomp::test::TempFile mesh("tetra.stl",
                                   "solid t\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\n"
                                   "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 0.1\nvertex 0.1 0 0\nendloop\nendfacet\n"
                                   "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0.1 0\nvertex 0 0 0.1\nendloop\nendfacet\n"
                                   "facet normal 0 0 0\nouter loop\nvertex 0.1 0 0\nvertex 0 0 0.1\nvertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n");
  EXPECT_TRUE(flagged("<mesh filename=\"" + mesh.path() + "\"/>", slab, Eigen::Vector4d(0.1, 0, -0.42, 0.2)));
}

TEST(CollisionModel, CostHessianAllocatesNothingForSpheresCapsulesAndBoxes) {
  // The humanoid's spheres and capsules against the table, the obstacle and a capsule bar, at
  // configurations without penetration (FCL's contact query allocates) or GJK pairs.
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  CollisionPairOptions options;
  for (const char* box_or_cylinder : {"base_link", "waist_link", "torso_link"}) {
    for (const LinkDescription& link : robot.description().links) options.excluded.emplace_back(box_or_cylinder, link.name);
    for (const char* name : {"table", "obstacle", "cup", "bar"}) options.excluded.emplace_back(box_or_cylinder, name);
  }
  for (const LinkDescription& link : robot.description().links) options.excluded.emplace_back(link.name, "cup");
  auto environment = rhomp::scenario::readSceneFile(rhomp::test::candyScene());
  environment.push_back({"bar", Shape::capsule(0.03, 0.6), rhomp::poseFromXyzRpy(Eigen::Vector3d(0.3, 0, 0.8), Eigen::Vector3d(M_PI / 2, 0, 0))});
  const CollisionModel collision(robot, environment, options);
  const CollisionCostParams params{0.3, 1.0, 1.0};
  KinematicsData kinematics = robot.createData();
  CollisionData data = collision.createData();
  Eigen::VectorXd gradient(robot.dof());
  Eigen::MatrixXd hessian(robot.dof(), robot.dof());
  std::mt19937 rng(9);
  std::vector<Eigen::VectorXd> configurations;
  for (int i = 0; i < 200 && configurations.size() < 10; ++i) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng, 0.1);
    robot.calcKinematics(kinematics, q);
    collision.calcDistances(kinematics, data, params.margin);
    bool penetrating = false, active = false;
    for (const PairDistance& pair : data.pair) penetrating |= pair.exact && pair.distance < 1e-3, active |= pair.exact;
    if (!penetrating && active) configurations.push_back(q);
  }
  ASSERT_GE(configurations.size(), 5u);
  double total = 0.0;
  for (int pass = 0; pass < 2; ++pass) {
    allocations = 0;
    counting = pass == 1;
    for (const Eigen::VectorXd& q : configurations) {
      robot.calcKinematics(kinematics, q);
      total += collision.calcCostGradientAndHessian(kinematics, data, params, gradient, hessian) + hessian.sum();
      EXPECT_EQ(data.gjk_queries, 0);
    }
    counting = false;
  }
  EXPECT_EQ(allocations.load(), 0) << "mallocs";
  EXPECT_TRUE(std::isfinite(total));
}

TEST(CollisionModel, HessianTimeBesideTheGradient) {
  // Rough timing at candy states with pairs within the margin (printed, no threshold).
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const CollisionModel model(robot, rhomp::scenario::readSceneFile(rhomp::test::candyScene()));
  const CollisionCostParams params{0.05, 1.0, 1.0};
  KinematicsData kinematics = robot.createData();
  CollisionData data = model.createData();
  Eigen::VectorXd gradient(robot.dof());
  Eigen::MatrixXd hessian(robot.dof(), robot.dof());
  std::mt19937 rng(59);
  std::vector<KinematicsData> states;
  int active = 0;
  while (states.size() < 20) {
    robot.calcKinematics(kinematics, rhomp::test::randomConfiguration(robot, rng, 0.15));
    if (model.calcCostAndGradient(kinematics, data, params, gradient) == 0.0) continue;
    for (const PairDistance& pair : data.pair) active += pair.exact && pair.distance <= params.margin;
    states.push_back(kinematics);
  }
  auto time = [&](auto call) {
    const auto start = std::chrono::steady_clock::now();
    const int repeats = 50;
    for (int r = 0; r < repeats; ++r)
      for (const KinematicsData& state : states) call(state);
    return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() / (repeats * states.size());
  };
  double sink = 0.0;
  const double gradient_time = time([&](const KinematicsData& k) { sink += model.calcCostAndGradient(k, data, params, gradient); });
  const double hessian_time =
      time([&](const KinematicsData& k) { sink += model.calcCostGradientAndHessian(k, data, params, gradient, hessian); });
  std::cout << "per call, " << static_cast<double>(active) / states.size() << " pairs within the margin: calcCostAndGradient "
            << gradient_time << " us, calcCostGradientAndHessian " << hessian_time << " us\n";
  EXPECT_TRUE(std::isfinite(sink));
}

// Pairs pruned over the joint ranges never come within the distance: checked at random
// configurations (and at the limits' corners) of the humanoid and of Romeo, against the pairs of
// the unpruned model; a chain of two links shows that a pair the joints can bring close is kept.
TEST(CollisionModel, PairsPrunedOverTheJointRangesNeverComeWithinTheDistance) {
  constexpr double kBeyond = 0.05;
  for (const std::string& urdf : {rhomp::test::humanoidUrdf(), rhomp::test::sourcePath("models/robots/third_party/romeo_small_hulls.urdf")}) {
    const RobotModel robot = RobotModel::fromUrdfFile(urdf);
    CollisionPairOptions pruning;
    pruning.prune_beyond = kBeyond;
    const CollisionModel all(robot), pruned(robot, {}, pruning);
    ASSERT_GT(pruned.numPrunedPairs(), 0) << urdf;
    EXPECT_EQ(pruned.pairs().size() + pruned.numPrunedPairs(), all.pairs().size()) << urdf;
    std::vector<int> left_out;  // pairs of `all` that `pruned` does not have
    for (std::size_t p = 0; p < all.pairs().size(); ++p)
      if (std::none_of(pruned.pairs().begin(), pruned.pairs().end(),
                       [&](const CollisionPair& q) { return q.a == all.pairs()[p].a && q.b == all.pairs()[p].b; }))
        left_out.push_back(static_cast<int>(p));
    ASSERT_EQ(static_cast<int>(left_out.size()), pruned.numPrunedPairs());
    KinematicsData kinematics = robot.createData();
    CollisionData data = all.createData();
    std::mt19937 random(3);
    double closest = INFINITY;
    for (int sample = 0; sample < 3000; ++sample) {
      Eigen::VectorXd q(robot.dof());
      for (int j = 0; j < robot.dof(); ++j) {
        const double lower = std::max(robot.lowerLimits()[j], -M_PI), upper = std::min(robot.upperLimits()[j], M_PI);
        q[j] = sample % 3 == 0 ? (random() % 2 ? lower : upper) : std::uniform_real_distribution<double>(lower, upper)(random);
      }
      robot.calcKinematics(kinematics, q);
      all.calcDistances(kinematics, data);
      for (const int p : left_out) closest = std::min(closest, data.pair[p].distance);
    }
    EXPECT_GT(closest, kBeyond) << urdf;
  }
  // A forearm that swings about one joint towards a post: kept over [-1.5, 1.5], pruned over [-0.5, 0.5].
  auto arm = [](const std::string& range) {
    return RobotModel(readUrdfString(
        "<robot name=\"arm\"><link name=\"base\"><collision><origin xyz=\"0.3 0 0\"/><geometry><sphere radius=\"0.05\"/>"
        "</geometry></collision></link><link name=\"forearm\"><collision><origin xyz=\"0 0.3 0\"/><geometry><sphere "
        "radius=\"0.05\"/></geometry></collision></link><link name=\"mid\"/><joint name=\"j0\" type=\"fixed\"><parent "
        "link=\"base\"/><child link=\"mid\"/><origin xyz=\"0 0 0\"/></joint><joint name=\"swing\" type=\"revolute\">"
        "<parent link=\"mid\"/><child link=\"forearm\"/><axis xyz=\"0 0 1\"/><limit " + range +
            " effort=\"1\" velocity=\"1\"/></joint></robot>",
        "arm.urdf"));
  };
  CollisionPairOptions options;
  options.prune_beyond = kBeyond;
  options.exclude_adjacent = false;
  const RobotModel wide = arm("lower=\"-1.5\" upper=\"1.5\""), narrow = arm("lower=\"-0.5\" upper=\"0.5\"");
  EXPECT_EQ(CollisionModel(wide, {}, options).pairs().size(), 1u);    // at -1.5 rad the spheres overlap
  EXPECT_EQ(CollisionModel(narrow, {}, options).pairs().size(), 0u);  // always 0.206 m apart or more
}
