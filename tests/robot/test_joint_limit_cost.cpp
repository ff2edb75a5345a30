#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "robot/joint_limit_cost.hpp"
#include "test_support.hpp"

using namespace rhomp::robot;

namespace {

void expectGradientMatchesFiniteDifferences(const JointLimitCost& cost, const RobotModel& robot, std::mt19937& rng) {
  Eigen::VectorXd gradient(robot.dof());
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng, -0.05);  // also beyond the limits
    const double value = cost.calcWithGradient(q, gradient);
    EXPECT_DOUBLE_EQ(value, cost.calc(q));
    for (int i = 0; i < robot.dof(); ++i) {
      Eigen::VectorXd plus = q, minus = q;
      plus[i] += rhomp::test::kFiniteDifferenceStep;
      minus[i] -= rhomp::test::kFiniteDifferenceStep;
      const double numeric = (cost.calc(plus) - cost.calc(minus)) / (2 * rhomp::test::kFiniteDifferenceStep);
      EXPECT_NEAR(gradient[i], numeric, 1e-6 * (1 + std::abs(numeric))) << robot.jointNames()[i];
    }
  }
}

}  // namespace

TEST(JointLimitCost, CenteredShapeMatchesTheFormula) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const JointLimitCost cost(robot, {JointLimitCostParams::Shape::Centered, 0.1, 2.0});
  const Eigen::VectorXd middle = 0.5 * (robot.lowerLimits() + robot.upperLimits());
  EXPECT_NEAR(cost.calc(middle), 0.0, 1e-15);
  // At the upper limit each joint contributes ((range/2)/range)^2 = 1/4.
  EXPECT_NEAR(cost.calc(robot.upperLimits()), 0.5 * 2.0 * 0.25 * robot.dof(), 1e-12);
  std::mt19937 rng(1);
  expectGradientMatchesFiniteDifferences(cost, robot, rng);
}

TEST(JointLimitCost, BorderShapeIsFlatInsideTheMargin) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const JointLimitCost cost(robot, {JointLimitCostParams::Shape::Border, 0.1, 1.0});
  const Eigen::VectorXd range = robot.upperLimits() - robot.lowerLimits();
  EXPECT_EQ(cost.calc(robot.lowerLimits() + 0.11 * range), 0.0);
  EXPECT_EQ(cost.calc(robot.upperLimits() - 0.11 * range), 0.0);
  // At a limit each joint contributes (m/m)^2 = 1.
  EXPECT_NEAR(cost.calc(robot.upperLimits()), 0.5 * robot.dof(), 1e-12);
  EXPECT_NEAR(cost.calc(robot.lowerLimits()), 0.5 * robot.dof(), 1e-12);
  std::mt19937 rng(2);
  expectGradientMatchesFiniteDifferences(cost, robot, rng);
}

TEST(JointLimitCost, ContinuousJointsCostNothing) {
  const RobotModel robot(readUrdfString(
      "<robot name=\"c\"><link name=\"a\"/><link name=\"b\"/><joint name=\"spin\" type=\"continuous\"><parent link=\"a\"/>"
      "<child link=\"b\"/><axis xyz=\"0 0 1\"/></joint></robot>",
      "c.urdf"));
  const JointLimitCost cost(robot);
  Eigen::VectorXd gradient(1);
  EXPECT_EQ(cost.calcWithGradient(Eigen::VectorXd::Constant(1, 100.0), gradient), 0.0);
  EXPECT_EQ(gradient[0], 0.0);
}

TEST(JointLimitCost, RejectsBadParameters) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  EXPECT_THROW(JointLimitCost(robot, {JointLimitCostParams::Shape::Border, 0.0, 1.0}), rhomp::InputError);
  EXPECT_THROW(JointLimitCost(robot, {JointLimitCostParams::Shape::Border, 0.1, -1.0}), rhomp::InputError);
}
