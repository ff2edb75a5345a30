#include <algorithm>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "common/pose.hpp"
#include "robot/robot_model.hpp"
#include "robot/simbody_access.hpp"
#include "test_support.hpp"

using namespace rhomp::robot;
using rhomp::test::kFiniteDifferenceStep;

namespace {

/// base -(yaw: z, at z=0.5)-> a -(tilt: joint frame rolled 90 deg about x, axis z, at x=0.3)-> b
///      -(slide: prismatic along x, at x=0.2)-> c -(fixed, z=0.1)-> tip (no <inertial>)
const char* kChainUrdf = R"(<robot name="chain">
  <link name="base"><inertial><mass value="2"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="a"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="c"><inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="yaw" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="tilt" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0.2 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.5" effort="50" velocity="0.5"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="c"/><child link="tip"/><origin xyz="0 0 0.1"/></joint>
</robot>)";

/// Two fingers, the second mimicking the first with multiplier -2 and offset 0.1, plus an
/// oblique continuous joint.
const char* kMimicUrdf = R"(<robot name="mimic">
  <link name="palm"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="wrist"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="f1"><inertial><mass value="0.1"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="f2"><inertial><mass value="0.1"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="palm"/><child link="wrist"/><origin xyz="0 0 0.2" rpy="0.3 -0.2 0.5"/>
    <axis xyz="1 2 3"/></joint>
  <joint name="finger" type="revolute"><parent link="wrist"/><child link="f1"/><origin xyz="0.05 0 0.1"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="finger_mimic" type="revolute"><parent link="f1"/><child link="f2"/><origin xyz="0 0 0.06"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/><mimic joint="finger" multiplier="-2" offset="0.1"/></joint>
</robot>)";

RobotModel chainModel(const Eigen::Isometry3d& base = Eigen::Isometry3d::Identity()) {
  return RobotModel(readUrdfString(kChainUrdf, "chain.urdf"), base);
}

/// Checks the 6D Jacobian of `point_in_link` on `link` against central differences of the
/// position and of the orientation (omega from log(R(q+h) R(q-h)^T) / 2h).
void expectJacobianMatchesFiniteDifferences(const RobotModel& robot, const Eigen::VectorXd& q, int link,
                                            const Eigen::Vector3d& point_in_link) {
  KinematicsData data = robot.createData();
  robot.calcKinematics(data, q);
  Jacobian6 jacobian(6, robot.dof());
  robot.calcFrameJacobian(data, link, robot.pointPosition(data, link, point_in_link), jacobian);
  Eigen::Matrix3Xd point_jacobian(3, robot.dof());
  robot.calcPointJacobian(data, link, robot.pointPosition(data, link, point_in_link), point_jacobian);
  EXPECT_LT((point_jacobian - jacobian.topRows<3>()).norm(), 1e-14);

  const double h = kFiniteDifferenceStep;
  for (int i = 0; i < robot.dof(); ++i) {
    Eigen::VectorXd plus = q, minus = q;
    plus[i] += h;
    minus[i] -= h;
    robot.calcKinematics(data, plus);
    const Eigen::Vector3d p_plus = robot.pointPosition(data, link, point_in_link);
    const Eigen::Matrix3d R_plus = robot.linkPose(data, link).linear();
    robot.calcKinematics(data, minus);
    const Eigen::Vector3d p_minus = robot.pointPosition(data, link, point_in_link);
    const Eigen::Matrix3d R_minus = robot.linkPose(data, link).linear();
    const Eigen::AngleAxisd rotation(R_plus * R_minus.transpose());
    const Eigen::Vector3d linear = (p_plus - p_minus) / (2 * h);
    const Eigen::Vector3d angular = rotation.angle() * rotation.axis() / (2 * h);
    EXPECT_LT((jacobian.col(i).head<3>() - linear).norm(), 1e-7) << "linear column " << robot.jointNames()[i];
    EXPECT_LT((jacobian.col(i).tail<3>() - angular).norm(), 1e-7) << "angular column " << robot.jointNames()[i];
  }
}

}  // namespace

TEST(RobotModel, ChainForwardKinematicsMatchesHandComputation) {
  const RobotModel robot = chainModel();
  ASSERT_EQ(robot.dof(), 3);
  EXPECT_EQ(robot.jointNames(), (std::vector<std::string>{"yaw", "tilt", "slide"}));
  KinematicsData data = robot.createData();
  const int tip = robot.linkIndex("tip");

  // q = 0: b sits at (0.3, 0, 0.5) rolled 90 deg about x, so its z axis is world -y; c is 0.2
  // further along x (slide = 0), the tip 0.1 along b's z.
  robot.calcKinematics(data, Eigen::Vector3d::Zero());
  EXPECT_TRUE(robot.linkPose(data, tip).translation().isApprox(Eigen::Vector3d(0.5, -0.1, 0.5), 1e-12));

  // q = (pi/2, pi/2, 0.1): R_b = Rz(pi/2) Rx(pi/2) Rz(pi/2) maps x -> z and z -> x, so
  // c = (0, 0.3, 0.5) + 0.3 z = (0, 0.3, 0.8) and the tip = c + 0.1 x = (0.1, 0.3, 0.8).
  robot.calcKinematics(data, Eigen::Vector3d(M_PI / 2, M_PI / 2, 0.1));
  const Eigen::Vector3d p_tip = robot.linkPose(data, tip).translation();
  EXPECT_TRUE(p_tip.isApprox(Eigen::Vector3d(0.1, 0.3, 0.8), 1e-12)) << p_tip.transpose();
  Eigen::Matrix3d R_expected;  // columns: images of x (-> z), y (-> -y), z (-> x)
  R_expected << 0, 0, 1,  //
      0, -1, 0,           //
      1, 0, 0;
  EXPECT_TRUE(robot.linkPose(data, tip).linear().isApprox(R_expected, 1e-12));

  // Jacobian columns: yaw about world z through (0,0,0.5); tilt about world x through (0,0.3,0.5);
  // slide along world z.
  Jacobian6 J(6, 3);
  robot.calcFrameJacobian(data, tip, p_tip, J);
  Jacobian6 expected(6, 3);
  expected.col(0) << -0.3, 0.1, 0, 0, 0, 1;
  expected.col(1) << 0, -0.3, 0, 1, 0, 0;
  expected.col(2) << 0, 0, 1, 0, 0, 0;
  EXPECT_TRUE(J.isApprox(expected, 1e-12)) << J;
}

TEST(RobotModel, BasePoseMovesEverything) {
  const Eigen::Isometry3d base = rhomp::poseFromXyzRpy(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.1, -0.2, 1.0));
  const RobotModel at_origin = chainModel();
  const RobotModel moved = chainModel(base);
  KinematicsData d0 = at_origin.createData(), d1 = moved.createData();
  const Eigen::Vector3d q(0.4, -0.7, 0.2);
  at_origin.calcKinematics(d0, q);
  moved.calcKinematics(d1, q);
  const int tip = at_origin.linkIndex("tip");
  EXPECT_TRUE((base * at_origin.linkPose(d0, tip)).isApprox(moved.linkPose(d1, tip), 1e-12));
  expectJacobianMatchesFiniteDifferences(moved, q, tip, Eigen::Vector3d(0.01, 0.02, 0.03));
}

TEST(RobotModel, MassesAndCentreOfMass) {
  const RobotModel robot = chainModel();
  EXPECT_DOUBLE_EQ(robot.totalMass(), 4.5);  // the tip has no <inertial>: mass 0
  KinematicsData data = robot.createData();
  robot.calcKinematics(data, Eigen::Vector3d::Zero());
  // base (0,0,0) 2 kg; a: com (0.1,0,0.5) 1 kg; b (0.3,0,0.5) 1 kg; c (0.5,0,0.5) 0.5 kg
  const Eigen::Vector3d expected = (Eigen::Vector3d(0.1, 0, 0.5) + Eigen::Vector3d(0.3, 0, 0.5) +
                                    0.5 * Eigen::Vector3d(0.5, 0, 0.5)) / 4.5;
  EXPECT_TRUE(robot.calcCenterOfMass(data).isApprox(expected, 1e-12));
}

TEST(RobotModel, HumanoidJacobiansMatchFiniteDifferences) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  std::mt19937 rng(7);
  const std::vector<std::string> task_frames = {"l_hand_link", "r_hand_link", "head_link", "torso_link",
                                                "r_finger_a_link", "l_forearm_link"};
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng);
    for (const std::string& frame : task_frames)
      expectJacobianMatchesFiniteDifferences(robot, q, robot.linkIndex(frame), Eigen::Vector3d(0.02, -0.01, -0.08));
  }
}

TEST(RobotModel, KinematicsMatchSimbody) {
  // rhomp's recursion against the Simbody system built from the same description: every link pose
  // and every frame Jacobian, for the humanoid and for a tree with a mimic joint.
  for (const RobotModel& robot : {RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf()),
                                  RobotModel(readUrdfString(kMimicUrdf, "mimic.urdf"))}) {
    const SimbodySystem& impl = simbodySystem(robot);
    std::mt19937 rng(11);
    KinematicsData data = robot.createData();
    Jacobian6 ours(6, robot.dof());
    SimTK::Matrix simbody;
    for (int trial = 0; trial < 3; ++trial) {
      const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng);
      robot.calcKinematics(data, q);
      const SimTK::State state = simbodyStateAt(robot, q);
      for (int link = 0; link < robot.numLinks(); ++link) {
        const SimTK::Transform& X_GB = impl.matter.getMobilizedBody(impl.link_body[link]).getBodyTransform(state);
        for (int r = 0; r < 3; ++r) {
          EXPECT_NEAR(robot.linkPose(data, link).translation()[r], X_GB.p()[r], 1e-12);
          for (int c = 0; c < 3; ++c) EXPECT_NEAR(robot.linkPose(data, link).linear()(r, c), X_GB.R().asMat33()(r, c), 1e-12);
        }
        if (robot.description().name == "mimic") continue;  // Simbody's columns are per mobility
        const Eigen::Vector3d station(0.03, 0.01, -0.05);
        robot.calcFrameJacobian(data, link, robot.pointPosition(data, link, station), ours);
        impl.matter.calcFrameJacobian(state, impl.link_body[link], SimTK::Vec3(0.03, 0.01, -0.05), simbody);
        ASSERT_EQ(simbody.ncol(), robot.dof());  // Pins and Sliders: u order = q order here
        for (int c = 0; c < robot.dof(); ++c)
          for (int r = 0; r < 3; ++r) {
            EXPECT_NEAR(ours(r, c), simbody(3 + r, c), 1e-12);  // Simbody: rows 0-2 angular, 3-5 linear
            EXPECT_NEAR(ours(3 + r, c), simbody(r, c), 1e-12);
          }
      }
    }
  }
}

TEST(RobotModel, SimbodySystemCarriesTheMasses) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const SimbodySystem& simbody = simbodySystem(robot);
  const SimTK::State state = simbodyStateAt(robot, robot.homeConfiguration());
  EXPECT_NEAR(simbody.matter.calcSystemMass(state), robot.totalMass(), 1e-9);
  KinematicsData data = robot.createData();
  const SimTK::Vec3 com = simbody.matter.calcSystemMassCenterLocationInGround(state);
  const Eigen::Vector3d ours = robot.calcCenterOfMass(data);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(ours[i], com[i], 1e-12);
}

TEST(RobotModel, CalcOverwritesNanFilledData) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  KinematicsData data = robot.createData();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto& pose : data.link_pose) pose.matrix().setConstant(nan);
  for (auto& axis : data.joint_axis_world) axis.setConstant(nan);
  for (auto& origin : data.joint_origin_world) origin.setConstant(nan);
  robot.calcKinematics(data, robot.homeConfiguration());
  for (const auto& pose : data.link_pose) EXPECT_TRUE(pose.matrix().allFinite());
  Jacobian6 jacobian = Jacobian6::Constant(6, robot.dof(), nan);
  robot.calcFrameJacobian(data, robot.linkIndex("r_hand_link"), Eigen::Vector3d::Zero(), jacobian);
  EXPECT_TRUE(jacobian.allFinite());
  EXPECT_TRUE(robot.calcCenterOfMass(data).allFinite());
}

TEST(RobotModel, MimicJointsFollowTheirMaster) {
  const RobotModel robot(readUrdfString(kMimicUrdf, "mimic.urdf"));
  // In Simbody the coupling is a constraint, satisfied by the states rhomp makes.
  const SimbodySystem& simbody = simbodySystem(robot);
  EXPECT_EQ(simbody.matter.getNumConstraints(), 1);
  const SimTK::State state = simbodyStateAt(robot, Eigen::Vector2d(0.3, 0.4));
  EXPECT_LT(state.getQErr().normInf(), 1e-12);
  ASSERT_EQ(robot.dof(), 2);
  EXPECT_EQ(robot.jointNames(), (std::vector<std::string>{"spin", "finger"}));
  KinematicsData data = robot.createData();
  const int f1 = robot.linkIndex("f1"), f2 = robot.linkIndex("f2");
  robot.calcKinematics(data, Eigen::Vector2d(0.3, 0.4));
  // f2 relative to f1: rotation about y by -2 * 0.4 + 0.1
  const Eigen::Matrix3d relative = robot.linkPose(data, f1).linear().transpose() * robot.linkPose(data, f2).linear();
  EXPECT_TRUE(relative.isApprox(Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitY()).toRotationMatrix(), 1e-12));
  EXPECT_THROW(robot.jointIndex("finger_mimic"), rhomp::InputError);
  expectJacobianMatchesFiniteDifferences(robot, Eigen::Vector2d(0.3, 0.4), f2, Eigen::Vector3d(0.01, 0.0, 0.05));
}

TEST(RobotModel, UnknownNamesAreInputErrors) {
  const RobotModel robot = chainModel();
  try {
    robot.linkIndex("gripper");
    FAIL();
  } catch (const rhomp::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("unknown link 'gripper'"), std::string::npos);
  }
  EXPECT_THROW(robot.jointIndex("tip_joint"), rhomp::InputError);
  EXPECT_EQ(robot.jointIndex("slide"), 2);
}

TEST(RobotModel, HomeConfigurationIsZeroClippedToLimits) {
  const RobotModel robot = chainModel();
  EXPECT_TRUE(robot.homeConfiguration().isApprox(Eigen::Vector3d(0, 0, 0)));
  const RobotModel offset_limits(readUrdfString(
      "<robot name=\"o\"><link name=\"a\"/><link name=\"b\"/><link name=\"c\"/><joint name=\"up\" type=\"revolute\">"
      "<parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/><limit lower=\"0.5\" upper=\"1\" effort=\"1\" velocity=\"1\"/>"
      "</joint><joint name=\"down\" type=\"prismatic\"><parent link=\"b\"/><child link=\"c\"/><axis xyz=\"1 0 0\"/>"
      "<limit lower=\"-2\" upper=\"-1\" effort=\"1\" velocity=\"1\"/></joint></robot>",
      "o.urdf"));
  EXPECT_TRUE(offset_limits.homeConfiguration().isApprox(Eigen::Vector2d(0.5, -1.0)));
  EXPECT_DOUBLE_EQ(robot.lowerLimits()[2], 0.0);
  EXPECT_DOUBLE_EQ(robot.effortLimits()[2], 50.0);
}

namespace {

/// calcFrameJacobianDerivative against central differences of calcFrameJacobian at the moving
/// point (fixed to the link), and zero outside supportingCoordinates.
void expectJacobianDerivativeMatchesFiniteDifferences(const RobotModel& robot, const Eigen::VectorXd& q, int link,
                                                      const Eigen::Vector3d& point_in_link) {
  KinematicsData data = robot.createData();
  Jacobian6 plus(6, robot.dof()), minus(6, robot.dof()), derivative(6, robot.dof());
  const std::vector<int>& support = robot.supportingCoordinates(link);
  const double h = 1e-5;
  for (int k = 0; k < robot.dof(); ++k) {
    robot.calcKinematics(data, q);
    robot.calcFrameJacobianDerivative(data, link, robot.pointPosition(data, link, point_in_link), k, derivative);
    Eigen::VectorXd shifted = q;
    shifted[k] += h;
    robot.calcKinematics(data, shifted);
    robot.calcFrameJacobian(data, link, robot.pointPosition(data, link, point_in_link), plus);
    shifted[k] -= 2 * h;
    robot.calcKinematics(data, shifted);
    robot.calcFrameJacobian(data, link, robot.pointPosition(data, link, point_in_link), minus);
    const Jacobian6 expected = (plus - minus) / (2 * h);
    EXPECT_LT((derivative - expected).cwiseAbs().maxCoeff(), 1e-8) << "d/dq of " << robot.jointNames()[k];
    if (std::find(support.begin(), support.end(), k) == support.end()) {
      EXPECT_EQ(derivative.cwiseAbs().maxCoeff(), 0.0);
    }
  }
}

}  // namespace

TEST(RobotModel, JacobianDerivativesMatchFiniteDifferences) {
  const RobotModel chain = chainModel();
  expectJacobianDerivativeMatchesFiniteDifferences(chain, Eigen::Vector3d(0.4, -0.7, 0.2), chain.linkIndex("tip"),
                                                   Eigen::Vector3d(0.03, 0.02, -0.01));
  const RobotModel mimic(readUrdfString(kMimicUrdf, "mimic.urdf"));
  expectJacobianDerivativeMatchesFiniteDifferences(mimic, Eigen::Vector2d(0.3, 0.4), mimic.linkIndex("f2"),
                                                   Eigen::Vector3d(0.01, 0.0, 0.05));
  const RobotModel humanoid = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  std::mt19937 rng(11);
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(humanoid, rng);
    for (const char* frame : {"r_hand_link", "head_link", "l_finger_b_link"})
      expectJacobianDerivativeMatchesFiniteDifferences(humanoid, q, humanoid.linkIndex(frame), Eigen::Vector3d(0.02, -0.01, -0.08));
  }
}
