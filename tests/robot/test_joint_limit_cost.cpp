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
  // At a limit each joint contributes u^3 = 1.
  EXPECT_NEAR(cost.calc(robot.upperLimits()), 0.5 * robot.dof(), 1e-12);
  EXPECT_NEAR(cost.calc(robot.lowerLimits()), 0.5 * robot.dof(), 1e-12);
  std::mt19937 rng(2);
  expectGradientMatchesFiniteDifferences(cost, robot, rng);
}

TEST(JointLimitCost, BorderShapeIsC2AtTheBorder) {
  // c_i = w/2 u^3 within the margin, u = (q - (q_max - m)) / m; value, slope and curvature
  // continuous at q_max - m and q_min + m, seen from both sides.
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const double w = 3.0, f = 0.1;
  const JointLimitCost cost(robot, {JointLimitCostParams::Shape::Border, f, w});
  const int n = robot.dof();
  const Eigen::VectorXd range = robot.upperLimits() - robot.lowerLimits();
  const Eigen::VectorXd middle = 0.5 * (robot.lowerLimits() + robot.upperLimits());
  Eigen::VectorXd gradient(n), hessian(n);
  const int i = 0;  // one joint moves, the others stay in the flat middle
  const double m = f * range[i];
  auto at = [&](double qi) {
    Eigen::VectorXd q = middle;
    q[i] = qi;
    return cost.calcWithGradientAndHessian(q, gradient, hessian);
  };
  for (const double u : {0.3, 1.0, 1.2}) {  // inside the margin, at the limit and beyond it
    EXPECT_NEAR(at(robot.upperLimits()[i] - m + u * m), 0.5 * w * u * u * u, 1e-12) << u;
    EXPECT_NEAR(gradient[i], 1.5 * w * u * u / m, 1e-10) << u;
    EXPECT_NEAR(hessian[i], 3.0 * w * u / (m * m), 1e-9) << u;
    EXPECT_NEAR(at(robot.lowerLimits()[i] + m - u * m), 0.5 * w * u * u * u, 1e-12) << u;
    EXPECT_NEAR(gradient[i], -1.5 * w * u * u / m, 1e-10) << u;
    EXPECT_NEAR(hessian[i], 3.0 * w * u / (m * m), 1e-9) << u;
  }
  for (const double border : {robot.upperLimits()[i] - m, robot.lowerLimits()[i] + m}) {
    for (const double h : {1e-6, 1e-9}) {
      const double inner = at(border - h * (border > middle[i] ? 1 : -1));
      const double inner_slope = gradient[i], inner_curvature = hessian[i];
      const double outer = at(border + h * (border > middle[i] ? 1 : -1));
      EXPECT_EQ(inner, 0.0);
      EXPECT_EQ(inner_slope, 0.0);
      EXPECT_EQ(inner_curvature, 0.0);
      EXPECT_LT(outer, w * std::pow(h / m, 3));
      EXPECT_LT(std::abs(gradient[i]), 2 * w * std::pow(h / m, 2) / m);
      EXPECT_LT(std::abs(hessian[i]), 4 * w * (h / m) / (m * m));
    }
  }
}

TEST(JointLimitCost, HessianAndResidualsMatchFiniteDifferences) {
  // The diagonal Hessian against central differences of the gradient, and the residuals:
  // 1/2 |r|^2 = c, r_i dr_i/dq_i = dc/dq_i, dr_i/dq_i against central differences of r_i; both
  // shapes, at configurations also beyond the limits.
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  const int n = robot.dof();
  const double step = rhomp::test::kFiniteDifferenceStep;
  std::mt19937 rng(4);
  for (const auto shape : {JointLimitCostParams::Shape::Border, JointLimitCostParams::Shape::Centered}) {
    const JointLimitCost cost(robot, {shape, 0.15, 2.0});
    Eigen::VectorXd gradient(n), reference(n), hessian(n), plus_gradient(n), minus_gradient(n), unused(n);
    Eigen::VectorXd residual(n), derivative(n), plus_residual(n), minus_residual(n);
    int curved = 0;
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd q = rhomp::test::randomConfiguration(robot, rng, -0.05);
      const double value = cost.calcWithGradientAndHessian(q, gradient, hessian);
      EXPECT_DOUBLE_EQ(value, cost.calcWithGradient(q, reference));
      EXPECT_EQ(gradient, reference);
      cost.calcResiduals(q, residual, derivative);
      EXPECT_NEAR(0.5 * residual.squaredNorm(), value, 1e-12 * (1 + value));
      EXPECT_LT((residual.cwiseProduct(derivative) - gradient).cwiseAbs().maxCoeff(), 1e-10);
      for (int i = 0; i < n; ++i) {
        Eigen::VectorXd plus = q, minus = q;
        plus[i] += step;
        minus[i] -= step;
        cost.calcWithGradientAndHessian(plus, plus_gradient, unused);
        cost.calcWithGradientAndHessian(minus, minus_gradient, unused);
        const double numeric = (plus_gradient[i] - minus_gradient[i]) / (2 * step);
        EXPECT_NEAR(hessian[i], numeric, 1e-6 * (1 + std::abs(numeric))) << robot.jointNames()[i];
        curved += hessian[i] != 0.0;
        cost.calcResiduals(plus, plus_residual, unused);
        cost.calcResiduals(minus, minus_residual, unused);
        // Border: r = sqrt(w) u^(3/2) is only C1 (r'' ~ u^(-1/2)), so the differences are coarser near u = 0.
        EXPECT_NEAR(derivative[i], (plus_residual[i] - minus_residual[i]) / (2 * step), 1e-4 * (1 + std::abs(derivative[i])))
            << robot.jointNames()[i];
      }
    }
    EXPECT_GT(curved, 20);
  }
}

TEST(JointLimitCost, ContinuousJointsCostNothing) {
  const RobotModel robot(readUrdfString(
      "<robot name=\"c\"><link name=\"a\"/><link name=\"b\"/><joint name=\"spin\" type=\"continuous\"><parent link=\"a\"/>"
      "<child link=\"b\"/><axis xyz=\"0 0 1\"/></joint></robot>",
      "c.urdf"));
  const JointLimitCost cost(robot);
  Eigen::VectorXd gradient(1), hessian(1);
  EXPECT_EQ(cost.calcWithGradient(Eigen::VectorXd::Constant(1, 100.0), gradient), 0.0);
  EXPECT_EQ(gradient[0], 0.0);
  EXPECT_EQ(cost.calcWithGradientAndHessian(Eigen::VectorXd::Constant(1, 100.0), gradient, hessian), 0.0);
  EXPECT_EQ(hessian[0], 0.0);
}

TEST(JointLimitCost, RejectsBadParameters) {
  const RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  EXPECT_THROW(JointLimitCost(robot, {JointLimitCostParams::Shape::Border, 0.0, 1.0}), rhomp::InputError);
  EXPECT_THROW(JointLimitCost(robot, {JointLimitCostParams::Shape::Border, 0.1, -1.0}), rhomp::InputError);
}
