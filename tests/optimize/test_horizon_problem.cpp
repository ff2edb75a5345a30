/// The horizon problem of eq. 11 on the candy scenario, and the EKS on it.

#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "eks/extended_kalman_smoother.hpp"
#include "optimize/horizon_problem.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

struct Horizon {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  predict::Prediction prior;
  std::unique_ptr<optimize::HorizonProblem> problem;
  std::unique_ptr<problem::ChainData> data;

  /// The prior from `start_step` steps into the undisturbed run, over `steps`.
  Horizon(int start_step, int steps, optimize::TransitionDerivative derivative = optimize::TransitionDerivative::Exact) {
    predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
    predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
    for (int k = 0; k < start_step; ++k) s.simulator->step(state, 0.0, ws);
    prior = s.simulator->predict(state, steps, 0.0, ws);
    problem = std::make_unique<optimize::HorizonProblem>(*s.simulator, prior, s.optimizer.similarity, s.optimizer.precision,
                                                         s.rmrc->collisionParams(), s.optimizer.joint_limits, derivative);
    data = problem->createData();
  }
};

/// The residual Jacobian (all rows x n) from the term blocks of calcCostDiff.
Eigen::MatrixXd residualJacobian(const problem::ChainProblem& p, const problem::ChainData& d) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(p.residualDimension(), p.stateDimension());
  for (std::size_t k = 0; k < p.costTerms().size(); ++k) {
    const problem::CostTerm& term = p.costTerms()[k];
    auto block = J.block(term.offset, term.first, term.dimension, term.variables);
    if (term.shape == problem::TermShape::Dense)
      block = d.term_jacobian[k];
    else
      block.diagonal() = d.term_jacobian[k].col(0);
  }
  return J;
}

}  // namespace

TEST(HorizonProblem, TermsAreNamedAndTheirSumIsTheObjective) {
  Horizon h(150, 10);
  std::vector<std::string> names = h.problem->objectiveTermNames();
  const std::vector<std::string> expected = {"similarity r_hand_link", "similarity l_hand_link", "similarity r_finger_a",
                                             "similarity r_finger_b",  "similarity l_finger_a",  "similarity l_finger_b",
                                             "prior q",                "prior a",                "joint limit",
                                             "collision",              "transition"};
  EXPECT_EQ(names, expected);
  Eigen::MatrixXd x = h.problem->priorStates();
  x.rightCols(9).array() += 0.02;  // every term non-zero
  const Eigen::VectorXd terms = h.problem->calcObjectiveTerms(*h.data, x);
  ASSERT_EQ(terms.size(), static_cast<Eigen::Index>(expected.size()));
  EXPECT_NEAR(terms.sum(), h.problem->calcObjective(*h.data, x), 1e-9 * terms.sum());
  EXPECT_GT(terms.minCoeff(), 0.0) << terms.transpose();
  // The hard form has no cost terms for collisions and joint limits (they are its constraints).
  names = scenario::makeHorizonProblem(h.s, h.prior, true)->objectiveTermNames();
  EXPECT_EQ(std::count(names.begin(), names.end(), "collision") + std::count(names.begin(), names.end(), "joint limit"), 0);
}

TEST(HorizonProblem, ThePriorIsFeasibleForTheTransition) {
  // q_{t+1} = f(q_t, a_t) holds on the prior (a_{t+1} = a_t is the model's noise-free part only).
  Horizon h(40, 20);
  const Eigen::MatrixXd x = h.problem->priorStates();
  const int n = h.problem->stateDimension(), dof = h.s.robot->dof();
  for (int t = 0; t + 1 < h.problem->steps(); ++t) {
    h.problem->calcTransition(*h.data, t, x.col(t));
    EXPECT_LT((x.col(t + 1).head(dof) - h.data->next.head(dof)).cwiseAbs().maxCoeff(), 1e-12) << t;
    EXPECT_EQ(h.data->next.tail(n - dof), x.col(t).tail(n - dof));
  }
}

TEST(HorizonProblem, ValuesAreTheSameWithAndWithoutDerivatives) {
  Horizon h(230, 4);
  Eigen::VectorXd x = h.problem->priorStates().col(2);
  x.head(h.s.robot->dof()).array() += 0.01;
  h.problem->calcCost(*h.data, 2, x);
  const Eigen::VectorXd residual = h.data->residual;
  h.problem->calcTransition(*h.data, 2, x);
  const Eigen::VectorXd next = h.data->next;
  h.problem->calcCostDiff(*h.data, 2, x);
  EXPECT_LT((h.data->residual - residual).cwiseAbs().maxCoeff(), 1e-12);
  h.problem->calcTransitionDiff(*h.data, 2, x);
  EXPECT_EQ(h.data->next, next);
}

// A transition after the cost of the same x_t reuses the cost's kinematics and distances: the same
// values and derivatives as a transition alone, at a carrying step (the cup in the hand), and
// nothing reused at another x.
TEST(HorizonProblem, TransitionAfterTheCostIsTheTransitionAlone) {
  Horizon h(560, 6);
  const Eigen::MatrixXd x = h.problem->priorStates();
  Eigen::VectorXd other = x.col(3);
  other.head(h.s.robot->dof()).array() += 0.02;
  const std::unique_ptr<problem::ChainData> alone = h.problem->createData();
  for (const bool derivatives : {false, true})
    for (int t = 0; t + 1 < h.problem->steps(); ++t) {
      if (derivatives) {
        h.problem->calcTransitionDiff(*alone, t, x.col(t));
        h.problem->calcCostDiff(*h.data, t, t == 3 ? other : Eigen::VectorXd(x.col(t)));
        h.problem->calcTransitionDiff(*h.data, t, x.col(t));
        EXPECT_LT((h.data->transition_jacobian - alone->transition_jacobian).cwiseAbs().maxCoeff(), 1e-12) << t;
      } else {
        h.problem->calcTransition(*alone, t, x.col(t));
        h.problem->calcCost(*h.data, t, t == 3 ? other : Eigen::VectorXd(x.col(t)));
        h.problem->calcTransition(*h.data, t, x.col(t));
      }
      EXPECT_LT((h.data->next - alone->next).cwiseAbs().maxCoeff(), 1e-14) << t;
    }
}

TEST(HorizonProblem, CostJacobianMatchesFiniteDifferences) {
  Horizon h(230, 12);  // the cup is carried (grasped at 5.1 s): its pairs move with the hand
  ASSERT_TRUE(h.prior.states.front().world.grasped[h.s.collision->objectIndex("cup")]);
  const int n = h.problem->stateDimension();
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0.0, 0.03);
  for (const int t : {0, 11}) {
    Eigen::VectorXd x = h.problem->priorStates().col(t);
    for (int i = 0; i < n; ++i) x[i] += noise(rng);  // off the prior: every residual non-zero
    h.problem->calcCostDiff(*h.data, t, x);
    const Eigen::MatrixXd J = residualJacobian(*h.problem, *h.data);
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd xp = x, xm = x;
      xp[i] += test::kFiniteDifferenceStep;
      xm[i] -= test::kFiniteDifferenceStep;
      h.problem->calcCost(*h.data, t, xp);
      const Eigen::VectorXd rp = h.data->residual;
      h.problem->calcCost(*h.data, t, xm);
      worst = std::max(worst, ((rp - h.data->residual) / (2 * test::kFiniteDifferenceStep) - J.col(i)).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-4) << "t = " << t;
  }
}

TEST(HorizonProblem, CostCurvatureCompletesTheCollisionHessian) {
  // Hess of the collision term sum_p a_p(d_p) = J^T diag(a'') J (Gauss-Newton, elementwise) plus
  // addCostCurvature's sum_p a_p' Hess d_p: against central differences of its gradient J^T a'.
  Horizon h(230, 12);  // the cup is carried
  const int n = h.problem->stateDimension(), dof = h.s.robot->dof();
  int k = -1;
  for (std::size_t i = 0; i < h.problem->costTerms().size(); ++i)
    if (h.problem->costTerms()[i].name == "collision") k = static_cast<int>(i);
  ASSERT_GE(k, 0);
  auto collisionGradient = [&](const Eigen::VectorXd& x) {
    h.problem->calcCostDiff(*h.data, 6, x);
    return Eigen::VectorXd(h.data->term_jacobian[k].transpose() * h.data->activation_gradient[k]);
  };
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  int checked = 0;
  for (int trial = 0; trial < 6; ++trial) {
    Eigen::VectorXd x = h.problem->priorStates().col(6);
    for (int i = 0; i < dof; ++i) x[i] += noise(rng);
    collisionGradient(x);
    const Eigen::MatrixXd& J = h.data->term_jacobian[k];
    const Eigen::VectorXd second = h.data->activation_hessian[k];
    if (h.data->activation_gradient[k].isZero(0.0)) continue;  // no pair within the margin
    Eigen::MatrixXd analytic = J.transpose() * second.asDiagonal() * J, curvature = Eigen::MatrixXd::Zero(n, n);
    h.problem->addCostCurvature(*h.data, 6, curvature);
    analytic += curvature.topLeftCorner(dof, dof);
    Eigen::MatrixXd numeric(dof, dof);
    for (int i = 0; i < dof; ++i) {
      Eigen::VectorXd xp = x, xm = x;
      xp[i] += 1e-6, xm[i] -= 1e-6;
      numeric.col(i) = (collisionGradient(xp) - collisionGradient(xm)) / 2e-6;
    }
    EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + numeric.cwiseAbs().maxCoeff())) << "trial " << trial;
    EXPECT_GT((curvature.topLeftCorner(dof, dof)).cwiseAbs().maxCoeff(), 1e-3 * numeric.cwiseAbs().maxCoeff());  // it matters
    ++checked;
  }
  EXPECT_GE(checked, 3);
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
  for (const bool curvature : {false, true}) {  // Gauss-Newton, and with the cost's and the transition's curvature
    eks::EksSettings settings;
    settings.max_sweeps = 20;
    settings.cost_curvature = settings.transition_curvature = curvature;
    const eks::EksResult result = eks::ExtendedKalmanSmoother(settings).solve(*h.problem, initial);
    std::cout << (curvature ? "with curvature: " : "Gauss-Newton: ");
    std::cout << "EKS on a 40-step candy horizon: J " << result.initial_objective << " -> " << result.objective << " in "
              << result.sweeps << " sweeps (" << result.accepted << " accepted)\n";
    const std::vector<std::string> names = h.problem->objectiveTermNames();
    for (const Eigen::MatrixXd* x : {&initial, &result.states}) {
      const Eigen::VectorXd terms = h.problem->calcObjectiveTerms(*h.data, *x);
      for (Eigen::Index k = 0; k < terms.size(); ++k) std::cout << names[k] << " " << terms[k] << (k + 1 < terms.size() ? ", " : "\n");
    }
    EXPECT_NEAR(result.objective, h.problem->calcObjective(*h.data, result.states), 1e-9 * result.objective);
    EXPECT_LT(result.objective, result.initial_objective);
    const int dof = h.s.robot->dof();
    EXPECT_LT((result.states.col(0).head(dof) - initial.col(0).head(dof)).cwiseAbs().maxCoeff(), 1e-2)
        << "q_0 is the current state";
    EXPECT_TRUE(result.states.allFinite());
  }
}
