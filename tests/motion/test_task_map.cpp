#include <random>

#include <gtest/gtest.h>

#include "common/pose.hpp"
#include "motion/task_map.hpp"
#include "test_support.hpp"

using namespace rhomp::motion;
using rhomp::robot::RobotModel;

namespace {

struct TaskFixture {
  RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  std::vector<Eigen::Isometry3d> objects = {
      rhomp::poseFromXyzRpy(Eigen::Vector3d(0.5, -0.3, 0.75), Eigen::Vector3d(0.1, 0.2, 0.7))};
  std::vector<int> carried_by = {-1};
};

/// de/dq of `task` against central differences at random configurations. A carried object moves
/// with its link: its pose is recomputed from the link for each perturbed q.
void expectJacobianMatches(const TaskMap& task, TaskFixture& s, bool carried = false) {
  std::mt19937 rng(21);
  rhomp::robot::KinematicsData data = s.robot.createData();
  TaskScratch scratch(s.robot.dof());
  const int hand = s.robot.linkIndex("r_hand_link");
  const Eigen::Isometry3d in_hand = rhomp::poseFromXyzRpy(Eigen::Vector3d(0.02, 0.0, -0.17), Eigen::Vector3d(0.3, 0, 0));
  if (carried) s.carried_by[0] = hand;
  auto evaluate = [&](const Eigen::VectorXd& q, Eigen::VectorXd& e, Eigen::MatrixXd& J) {
    s.robot.calcKinematics(data, q);
    if (carried) s.objects[0] = data.link_pose[hand] * in_hand;
    const TaskContext context{s.robot, data, s.objects, s.carried_by};
    task.calc(context, scratch, e, J);
  };
  const int m = task.dimension(), n = s.robot.dof();
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(s.robot, rng, 0.1);
    Eigen::VectorXd e(m), ep(m), em(m);
    Eigen::MatrixXd J(m, n), unused(m, n);
    evaluate(q, e, J);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += rhomp::test::kFiniteDifferenceStep;
      qm[i] -= rhomp::test::kFiniteDifferenceStep;
      evaluate(qp, ep, unused);
      evaluate(qm, em, unused);
      const Eigen::VectorXd numeric = (ep - em) / (2 * rhomp::test::kFiniteDifferenceStep);
      EXPECT_LT((J.col(i) - numeric).norm(), 1e-6) << s.robot.jointNames()[i] << " trial " << trial;
    }
  }
  s.carried_by[0] = -1;
}

}  // namespace

TEST(TaskMap, PositionJacobians) {
  TaskFixture s;
  const int hand = s.robot.linkIndex("r_hand_link");
  const Eigen::Vector3d point(0, 0, -0.15), goal(0.1, -0.05, 0.2);
  expectJacobianMatches(PositionTaskMap(hand, point, {FrameRef::Kind::World, -1}, goal), s);
  expectJacobianMatches(PositionTaskMap(hand, point, {FrameRef::Kind::Object, 0}, goal), s);
  expectJacobianMatches(PositionTaskMap(hand, point, {FrameRef::Kind::Link, s.robot.linkIndex("torso_link")}, goal), s);
  expectJacobianMatches(PositionTaskMap(s.robot.linkIndex("l_hand_link"), point, {FrameRef::Kind::Object, 0}, goal), s, true);
}

TEST(TaskMap, PositionOffsetIsInTheReferenceFrame) {
  TaskFixture s;
  rhomp::robot::KinematicsData data = s.robot.createData();
  TaskScratch scratch(s.robot.dof());
  const int hand = s.robot.linkIndex("r_hand_link");
  const PositionTaskMap task(hand, Eigen::Vector3d::Zero(), {FrameRef::Kind::Object, 0}, Eigen::Vector3d(0.1, 0, 0));
  Eigen::VectorXd e(3);
  Eigen::MatrixXd J(3, s.robot.dof());
  task.calc({s.robot, data, s.objects, s.carried_by}, scratch, e, J);
  const Eigen::Vector3d expected =
      s.objects[0].linear().transpose() * (data.link_pose[hand].translation() - s.objects[0].translation()) -
      Eigen::Vector3d(0.1, 0, 0);
  EXPECT_TRUE(e.isApprox(expected, 1e-12));
}

TEST(TaskMap, OrientationJacobians) {
  TaskFixture s;
  const Eigen::Matrix3d goal = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), Eigen::Vector3d(-1.2, 0.3, 1.4)).linear();
  const int hand = s.robot.linkIndex("r_hand_link");
  expectJacobianMatches(OrientationTaskMap(hand, {FrameRef::Kind::World, -1}, goal), s);
  expectJacobianMatches(OrientationTaskMap(hand, {FrameRef::Kind::Link, s.robot.linkIndex("torso_link")}, goal), s);
  expectJacobianMatches(OrientationTaskMap(hand, {FrameRef::Kind::Object, 0}, goal), s);
}

TEST(TaskMap, JointAndGazeJacobians) {
  TaskFixture s;
  expectJacobianMatches(JointTaskMap({s.robot.jointIndex("r_finger_a"), s.robot.jointIndex("r_finger_b")},
                                     Eigen::Vector2d(0.9, 0.9)),
                        s);
  const int head = s.robot.linkIndex("head_link");
  expectJacobianMatches(GazeTaskMap(head, Eigen::Vector3d::UnitX(), {FrameRef::Kind::Object, 0}, Eigen::Vector3d::Zero()), s);
  expectJacobianMatches(GazeTaskMap(head, Eigen::Vector3d::UnitX(), {FrameRef::Kind::Object, 0}, Eigen::Vector3d::Zero()), s, true);
}

TEST(TaskMap, InverseLeftJacobianInvertsTheLeftJacobian) {
  // J_l(phi) = I + (1 - cos t)/t^2 [phi] + (t - sin t)/t^3 [phi]^2
  for (const Eigen::Vector3d& phi : {Eigen::Vector3d(0.3, -0.2, 0.5), Eigen::Vector3d(1e-6, 0, 0), Eigen::Vector3d(2.0, 1.0, -0.5)}) {
    const double t = phi.norm();
    Eigen::Matrix3d P;
    P << 0, -phi.z(), phi.y(), phi.z(), 0, -phi.x(), -phi.y(), phi.x(), 0;
    const double a = t < 1e-4 ? 0.5 : (1 - std::cos(t)) / (t * t), b = t < 1e-4 ? 1.0 / 6.0 : (t - std::sin(t)) / (t * t * t);
    const Eigen::Matrix3d left = Eigen::Matrix3d::Identity() + a * P + b * P * P;
    EXPECT_TRUE((inverseLeftJacobian(phi) * left).isIdentity(1e-9)) << phi.transpose();
  }
}
