/// The horizon problem of eq. 11 on the candy scenario, and the EKS on it.

#include <chrono>
#include <iostream>

#include <gtest/gtest.h>

#include "eks/extended_kalman_smoother.hpp"
#include "problem/horizon_problem.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

struct Horizon {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  predict::Prediction prior;
  std::unique_ptr<problem::HorizonProblem> problem;

  /// The prior from `start_step` steps into the undisturbed run, over `steps`.
  Horizon(int start_step, int steps,
          problem::TransitionDerivative derivative = problem::TransitionDerivative::SemiAnalytic) {
    predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
    predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
    for (int k = 0; k < start_step; ++k) s.simulator->step(state, 0.0, ws);
    prior = s.simulator->predict(state, steps, 0.0, ws);
    problem = std::make_unique<problem::HorizonProblem>(*s.simulator, prior, s.optimizer.similarity, s.optimizer.precision,
                                                        s.rmrc->collisionParams(), s.optimizer.joint_limits, derivative);
  }
};

}  // namespace

TEST(HorizonProblem, ThePriorIsFeasibleForTheTransition) {
  // q_{t+1} = f(q_t, a_t) holds on the prior (a_{t+1} = a_t is the model's noise-free part only).
  Horizon h(40, 20);
  const Eigen::MatrixXd x = h.problem->priorStates();
  const int n = h.problem->stateDimension();
  Eigen::VectorXd next(n);
  Eigen::MatrixXd A(n, n);
  for (int t = 0; t + 1 < h.problem->steps(); ++t) {
    h.problem->calcTransition(t, x.col(t), next, A);
    const int dof = h.s.robot->dof();
    EXPECT_LT((x.col(t + 1).head(dof) - next.head(dof)).cwiseAbs().maxCoeff(), 1e-12) << t;
    EXPECT_EQ(next.tail(n - dof), x.col(t).tail(n - dof));
  }
}

TEST(HorizonProblem, ResidualJacobianMatchesFiniteDifferences) {
  Horizon h(230, 12);  // the cup is carried (grasped at 5.1 s): its pairs move with the hand
  ASSERT_TRUE(h.prior.states.front().world.grasped[h.s.collision->objectIndex("cup")]);
  const int n = h.problem->stateDimension(), m = h.problem->residualDimension(0);
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0.0, 0.03);
  for (const int t : {0, 11}) {
    Eigen::VectorXd x = h.problem->priorStates().col(t);
    for (int i = 0; i < n; ++i) x[i] += noise(rng);  // off the prior: every residual non-zero
    Eigen::VectorXd r(m), rp(m), rm(m);
    Eigen::MatrixXd J(m, n), unused(m, n);
    h.problem->calcResidual(t, x, r, J);
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd xp = x, xm = x;
      xp[i] += test::kFiniteDifferenceStep;
      xm[i] -= test::kFiniteDifferenceStep;
      h.problem->calcResidual(t, xp, rp, unused);
      h.problem->calcResidual(t, xm, rm, unused);
      worst = std::max(worst, ((rp - rm) / (2 * test::kFiniteDifferenceStep) - J.col(i)).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-4) << "t = " << t;
  }
}

TEST(HorizonProblem, SemiAnalyticTransitionJacobianMatchesFiniteDifferences) {
  // df/da from one back substitution per MP against forward differences of the whole RMRC step,
  // off the prior (activations strictly inside (0, 1), joints off their limits).
  Horizon analytic(230, 3), differenced(230, 3, problem::TransitionDerivative::FiniteDifferences);
  const int n = analytic.problem->stateDimension(), dof = analytic.s.robot->dof();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> activation(0.05, 0.95);
  std::normal_distribution<double> noise(0.0, 0.01);
  Eigen::VectorXd x = analytic.problem->priorStates().col(1), next(n);
  for (int i = 0; i < dof; ++i) x[i] += noise(rng);
  for (int i = dof; i < n; ++i) x[i] = activation(rng);
  Eigen::MatrixXd A(n, n), B(n, n);
  analytic.problem->calcTransition(1, x, next, A);
  differenced.problem->calcTransition(1, x, next, B);
  const double scale = B.topRightCorner(dof, n - dof).cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 1e-4) << "the activations should move the joints";
  EXPECT_LT((A - B).cwiseAbs().maxCoeff(), 1e-4 * scale);
}

TEST(HorizonProblem, CollisionResidualsAreTheCost) {
  Horizon h(230, 2);
  const robot::RobotModel& robot = *h.s.robot;
  const robot::CollisionModel& collision = *h.s.collision;
  robot::KinematicsData kinematics = robot.createData();
  robot::CollisionData data = collision.createData();
  std::mt19937 rng(4);
  const robot::CollisionCostParams params{0.08, 1.0, 2.0};
  Eigen::VectorXd r(collision.pairs().size()), gradient(robot.dof());
  Eigen::MatrixXd J(collision.pairs().size(), robot.dof());
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    robot.calcKinematics(kinematics, test::randomConfiguration(robot, rng, 0.1));
    collision.calcResiduals(kinematics, data, params, r, J);
    const double cost = collision.calcCostAndGradient(kinematics, data, params, gradient);
    EXPECT_NEAR(0.5 * r.squaredNorm(), cost, 1e-9 * (1 + cost));
    EXPECT_LT((J.transpose() * r - gradient).norm(), 1e-8 * (1 + gradient.norm()));
    checked += cost > 0.0;
  }
  EXPECT_GT(checked, 5);
}

TEST(HorizonProblem, EksImprovesThePriorAndKeepsTheStart) {
  Horizon h(150, 40);  // a 1 s block around the lift
  const Eigen::MatrixXd initial = h.problem->priorStates();
  eks::EksSettings settings;
  settings.max_sweeps = 20;
  const auto started = std::chrono::steady_clock::now();
  const eks::EksResult result = eks::ExtendedKalmanSmoother(settings).solve(*h.problem, initial);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::cout << "EKS on a 40-step candy horizon: J " << result.initial_objective << " -> " << result.objective << " in "
            << result.sweeps << " sweeps (" << result.accepted << " accepted), " << seconds << " s\n";
  for (double j : result.objective_history) std::cout << j << " ";
  std::cout << "\n";
  for (const Eigen::MatrixXd* x : {&initial, &result.states}) {
    const problem::ObjectiveTerms terms = h.problem->calcObjectiveTerms(*x);
    std::cout << "transition " << terms.transition << " similarity " << terms.similarity << " prior " << terms.prior
              << " joint limits " << terms.joint_limit << " collision " << terms.collision << "\n";
    EXPECT_NEAR(terms.total(), h.problem->calcObjective(*x), 1e-9 * terms.total());
  }
  EXPECT_LT(result.objective, result.initial_objective);
  const int dof = h.s.robot->dof();
  EXPECT_LT((result.states.col(0).head(dof) - initial.col(0).head(dof)).cwiseAbs().maxCoeff(), 1e-2)
      << "q_0 is the current state";
  EXPECT_TRUE(result.states.allFinite());
}
