/// Robot descriptions nobody here wrote (models/robots/third_party): they load, their kinematics
/// agree with a reference built from the URDF joint origins alone, and their Jacobians with
/// finite differences.

#include <gtest/gtest.h>

#include "robot/collision_model.hpp"
#include "robot/robot_model.hpp"
#include "test_support.hpp"

using namespace rhomp::robot;

namespace {

struct Case {
  const char* file;
  int dof;
  const char* end_link;
  friend void PrintTo(const Case& c, std::ostream* out) { *out << c.file; }
};

class ThirdPartyUrdf : public ::testing::TestWithParam<Case> {};

/// World pose of every link from the description: T_child = T_parent * origin * motion(axis, q).
std::vector<Eigen::Isometry3d> referencePoses(const RobotModel& robot, const Eigen::VectorXd& q) {
  const RobotDescription& d = robot.description();
  std::vector<double> joint_value(d.joints.size(), 0.0);
  for (int i = 0; i < robot.dof(); ++i) joint_value[robot.jointDescriptionIndex(i)] = q[i];
  for (std::size_t j = 0; j < d.joints.size(); ++j) {  // mimic chains: compose down to an independent joint
    if (!d.joints[j].mimic) continue;
    const RobotDescription::MimicMaster master = d.resolveMimic(static_cast<int>(j));
    joint_value[j] = master.multiplier * joint_value[static_cast<std::size_t>(master.joint)] + master.offset;
  }
  std::vector<Eigen::Isometry3d> pose(d.links.size(), robot.basePose());
  for (std::size_t l = 1; l < d.links.size(); ++l) {
    const JointDescription& joint = d.joints[d.links[l].parent_joint];
    const double value = joint_value[d.links[l].parent_joint];
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    if (joint.type == JointType::Prismatic) motion.translation() = value * joint.axis;
    if (joint.type == JointType::Revolute || joint.type == JointType::Continuous)
      motion.linear() = Eigen::AngleAxisd(value, joint.axis).toRotationMatrix();
    pose[l] = pose[joint.parent_link] * joint.origin * motion;
  }
  return pose;
}

}  // namespace

TEST_P(ThirdPartyUrdf, LoadsAndMatchesReferenceKinematics) {
  const Case& c = GetParam();
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::sourcePath(std::string("models/robots/third_party/") + c.file));
  EXPECT_EQ(robot.dof(), c.dof);
  EXPECT_FALSE(robot.description().warnings.empty()) << "its package:// meshes should be reported missing";
  EXPECT_NO_THROW(CollisionModel(robot, {}));
  KinematicsData data = robot.createData();
  std::mt19937 rng(17);
  const int end = robot.linkIndex(c.end_link);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng);
    robot.calcKinematics(data, q);
    const std::vector<Eigen::Isometry3d> reference = referencePoses(robot, q);
    for (int l = 0; l < robot.numLinks(); ++l)
      EXPECT_TRUE(robot.linkPose(data, l).isApprox(reference[l], 1e-10)) << robot.description().links[l].name;

    Jacobian6 J(6, robot.dof());
    robot.calcFrameJacobian(data, end, robot.linkPose(data, end).translation(), J);
    for (int i = 0; i < robot.dof(); ++i) {
      Eigen::VectorXd plus = q, minus = q;
      plus[i] += rhomp::test::kFiniteDifferenceStep;
      minus[i] -= rhomp::test::kFiniteDifferenceStep;
      const Eigen::Vector3d numeric =
          (referencePoses(robot, plus)[end].translation() - referencePoses(robot, minus)[end].translation()) /
          (2 * rhomp::test::kFiniteDifferenceStep);
      EXPECT_LT((J.col(i).head<3>() - numeric).norm(), 1e-7) << robot.jointNames()[i];
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, ThirdPartyUrdf,
                         ::testing::Values(Case{"ur5_robot.urdf", 6, "tool0"}, Case{"panda.urdf", 8, "panda_rightfinger"},
                                           Case{"romeo_small.urdf", 31, "r_wrist"},
                                           Case{"iiwa14_no_collision.urdf", 7, "iiwa_link_ee"}),
                         [](const auto& info) {
                           std::string name = info.param.file;
                           return name.substr(0, name.find('.'));
                         });
