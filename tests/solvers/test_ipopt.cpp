/// The Ipopt reference solver: exact on a linear-quadratic chain, its gradient and Hessian
/// against finite differences, the hard-constraint form against the dense KKT solution of its
/// active set, and EKS and Ipopt on a candy horizon problem.

#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "eks/extended_kalman_smoother.hpp"
#include "ipopt/chain_evaluation.hpp"
#include "ipopt/ipopt_solver.hpp"
#include "optimize/horizon_problem.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"
#include "solvers/linear_chain.hpp"

using namespace rhomp;
using test::LinearChain;
using test::Pendulum;

namespace {

/// dJ/dx (n x T) at `states`.
Eigen::MatrixXd stackedGradient(ipopt::ChainEvaluation& evaluation, const Eigen::MatrixXd& states) {
  evaluation.evaluate(states);
  Eigen::MatrixXd gradient(states.rows(), states.cols());
  evaluation.gradient(gradient);
  return gradient;
}

/// The stacked Hessian (nT x nT) from the evaluation's blocks.
Eigen::MatrixXd stackedHessian(const ipopt::ChainEvaluation& evaluation, int n, int T) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n * T, n * T), block(n, n);
  for (int t = 0; t < T; ++t) {
    evaluation.hessianDiagonalBlock(t, block);
    H.block(n * t, n * t, n, n) = block;
    if (t + 1 == T) continue;
    evaluation.hessianSubdiagonalBlock(t, block);
    H.block(n * (t + 1), n * t, n, n) = block;
    H.block(n * t, n * (t + 1), n, n) = block.transpose();
  }
  return H;
}

}  // namespace

TEST(Ipopt, SolvesALinearQuadraticChainToTheNormalEquations) {
  const LinearChain chain(8, 3, 2, 5);
  const Eigen::MatrixXd exact = chain.denseSolution();
  const Eigen::MatrixXd start = Eigen::MatrixXd::Random(3, 8);
  const ipopt::IpoptResult result = ipopt::IpoptSolver().solve(chain, start);
  EXPECT_TRUE(result.success) << result.status;
  EXPECT_EQ(result.status, "solved");
  EXPECT_LT((result.states - exact).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_NEAR(result.objective, chain.objective(exact), 1e-10 * chain.objective(exact));
  EXPECT_LE(result.iterations, 3) << "the Gauss-Newton Hessian is exact here";
  EXPECT_EQ(result.max_constraint_violation, 0.0);

  ipopt::IpoptSettings quasi_newton;
  quasi_newton.hessian = ipopt::HessianMode::LimitedMemory;
  const ipopt::IpoptResult lbfgs = ipopt::IpoptSolver(quasi_newton).solve(chain, start);
  EXPECT_TRUE(lbfgs.success) << lbfgs.status;
  EXPECT_LT((lbfgs.states - exact).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(Ipopt, GradientMatchesFiniteDifferences) {
  const Pendulum pendulum;
  ipopt::ChainEvaluation evaluation(pendulum);
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  const Eigen::MatrixXd x = Eigen::MatrixXd::NullaryExpr(3, 6, [&] { return N(rng); });
  const Eigen::MatrixXd gradient = stackedGradient(evaluation, x);
  EXPECT_DOUBLE_EQ(evaluation.objective(), pendulum.objective(x));
  const double h = test::kFiniteDifferenceStep;
  double worst = 0.0;
  for (int t = 0; t < 6; ++t)
    for (int i = 0; i < 3; ++i) {
      Eigen::MatrixXd xp = x, xm = x;
      xp(i, t) += h;
      xm(i, t) -= h;
      const double derivative = (pendulum.objective(xp) - pendulum.objective(xm)) / (2 * h);
      worst = std::max(worst, std::abs(derivative - gradient(i, t)) / (1.0 + std::abs(derivative)));
    }
  EXPECT_LT(worst, 1e-7);
}

TEST(Ipopt, GaussNewtonHessianIsTheExactHessianOfALinearChain) {
  // Linear residuals and transitions: J^T J is d(gradient)/dx; the blocks off the tridiagonal are 0.
  const LinearChain chain(4, 3, 2, 11);
  ipopt::ChainEvaluation evaluation(chain);
  const Eigen::MatrixXd x = Eigen::MatrixXd::Random(3, 4);
  evaluation.evaluate(x);
  const Eigen::MatrixXd H = stackedHessian(evaluation, 3, 4);
  Eigen::MatrixXd fd(12, 12);
  for (int k = 0; k < 12; ++k) {
    Eigen::MatrixXd xp = x, xm = x;
    xp(k % 3, k / 3) += 1e-3;
    xm(k % 3, k / 3) -= 1e-3;
    const Eigen::MatrixXd difference = (stackedGradient(evaluation, xp) - stackedGradient(evaluation, xm)) / 2e-3;
    fd.col(k) = Eigen::Map<const Eigen::VectorXd>(difference.data(), 12);
  }
  EXPECT_LT((H - fd).cwiseAbs().maxCoeff(), 1e-8 * (1.0 + H.cwiseAbs().maxCoeff()));
}

TEST(Ipopt, ExactHessianIsTheDerivativeOfTheGradient) {
  // Nonlinear residuals and transition, at a point with large residuals: the Gauss-Newton
  // Hessian is off there, the exact one is d(gradient)/dx.
  const Pendulum pendulum;
  ipopt::ChainEvaluation evaluation(pendulum, 2);
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);
  const Eigen::MatrixXd x = Eigen::MatrixXd::NullaryExpr(3, 6, [&] { return 2.0 * N(rng); });
  evaluation.evaluate(x);
  const Eigen::MatrixXd gauss_newton = stackedHessian(evaluation, 3, 6);
  evaluation.evaluateCurvature(x);
  const Eigen::MatrixXd exact = stackedHessian(evaluation, 3, 6);
  Eigen::MatrixXd fd(18, 18);
  for (int k = 0; k < 18; ++k) {
    Eigen::MatrixXd xp = x, xm = x;
    xp(k % 3, k / 3) += 1e-5;
    xm(k % 3, k / 3) -= 1e-5;
    const Eigen::MatrixXd difference = (stackedGradient(evaluation, xp) - stackedGradient(evaluation, xm)) / 2e-5;
    fd.col(k) = Eigen::Map<const Eigen::VectorXd>(difference.data(), 18);
  }
  const double scale = 1.0 + fd.cwiseAbs().maxCoeff();
  EXPECT_LT((exact - fd).cwiseAbs().maxCoeff(), 1e-5 * scale);
  EXPECT_GT((gauss_newton - fd).cwiseAbs().maxCoeff(), 1e-2 * scale) << "the point must test the second-order terms";
  evaluation.evaluate(x);  // a new evaluation drops the curvature
  EXPECT_EQ(stackedHessian(evaluation, 3, 6), gauss_newton);

  // Ipopt with it: the same optimum as with Gauss-Newton.
  ipopt::IpoptSettings settings;
  settings.hessian = ipopt::HessianMode::Exact;
  const ipopt::IpoptResult newton = ipopt::IpoptSolver(settings).solve(pendulum, x);
  const ipopt::IpoptResult gn = ipopt::IpoptSolver().solve(pendulum, x);
  ASSERT_TRUE(newton.success) << newton.status;
  ASSERT_TRUE(gn.success) << gn.status;
  EXPECT_NEAR(newton.objective, gn.objective, 1e-8 * (1.0 + gn.objective));
}

TEST(Ipopt, HardFormulationIsTheKktSolutionOfItsActiveSet) {
  LinearChain chain(6, 3, 2, 9);
  const Eigen::MatrixXd free = chain.denseSolution();
  // Floor and ceiling inside the unconstrained solution's range: some constraints must be active.
  chain.floor = free.row(0).rightCols(5).mean();
  chain.ceiling = free.row(1).rightCols(5).mean();
  ipopt::IpoptSettings settings;
  settings.formulation = ipopt::Formulation::Hard;
  const ipopt::IpoptResult result = ipopt::IpoptSolver(settings).solve(chain, Eigen::MatrixXd::Zero(3, 6));
  ASSERT_TRUE(result.success) << result.status;
  EXPECT_LT(result.max_constraint_violation, 1e-8);
  EXPECT_GT(result.objective, chain.objective(free));
  // Active set of Ipopt's solution, then the dense equality-constrained optimum on it.
  std::vector<int> fixed;
  std::vector<double> values, signs;
  for (int t = 1; t < 6; ++t) {
    if (result.states(0, t) - chain.floor < 1e-6) fixed.push_back(3 * t), values.push_back(chain.floor), signs.push_back(1.0);
    if (chain.ceiling - result.states(1, t) < 1e-6) fixed.push_back(3 * t + 1), values.push_back(chain.ceiling), signs.push_back(-1.0);
  }
  ASSERT_FALSE(fixed.empty());
  Eigen::VectorXd multipliers;
  const Eigen::MatrixXd kkt = chain.equalityConstrainedSolution(fixed, values, multipliers);
  EXPECT_LT((result.states - kkt).cwiseAbs().maxCoeff(), 1e-6);
  for (std::size_t i = 0; i < fixed.size(); ++i) EXPECT_GE(signs[i] * multipliers[static_cast<Eigen::Index>(i)], -1e-6) << i;
  for (int t = 1; t < 6; ++t) {  // and the other constraints hold
    EXPECT_GE(kkt(0, t), chain.floor - 1e-9);
    EXPECT_LE(kkt(1, t), chain.ceiling + 1e-9);
  }
}

TEST(Ipopt, ReportsFailuresAndBadInput) {
  const LinearChain chain(4, 3, 2, 1);
  ipopt::IpoptSettings settings;
  settings.max_iterations = 0;
  const ipopt::IpoptResult stopped = ipopt::IpoptSolver(settings).solve(chain, Eigen::MatrixXd::Ones(3, 4));
  EXPECT_FALSE(stopped.success);
  EXPECT_EQ(stopped.status, "maximum iterations exceeded");
  EXPECT_THROW(ipopt::IpoptSolver().solve(chain, Eigen::MatrixXd::Zero(3, 5)), InputError);
  EXPECT_THROW(ipopt::IpoptSolver().solve(chain, Eigen::MatrixXd::Constant(3, 4, NAN)), InputError);
  settings.tolerance = 0.0;
  EXPECT_THROW(ipopt::IpoptSolver{settings}, InputError);
}

namespace {

/// A horizon of the undisturbed candy run with the scenario's optimizer settings.
struct CandyHorizon {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  predict::Prediction prior;
  std::unique_ptr<optimize::HorizonProblem> soft, hard;

  CandyHorizon(int start_step, int steps, const Eigen::Vector3d& obstacle_shift = Eigen::Vector3d::Zero()) {
    predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
    predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
    for (int k = 0; k < start_step; ++k) s.simulator->step(state, 0.0, ws);
    state.world.object_pose[s.collision->objectIndex("obstacle")].translation() += obstacle_shift;
    prior = s.simulator->predict(state, steps, 0.0, ws);
    soft = scenario::makeHorizonProblem(s, prior);
    hard = scenario::makeHorizonProblem(s, prior, true);
  }

  /// min over t > 0 and pairs of the signed distance along a trajectory.
  double minDistance(const Eigen::MatrixXd& states) const {
    double lowest = INFINITY;
    const std::unique_ptr<problem::ChainData> data = hard->createData();
    for (int t = 1; t < hard->steps(); ++t) {
      Eigen::VectorXd d(hard->constraintDimension(t));
      Eigen::MatrixXd unused(d.size(), hard->stateDimension());
      hard->calcConstraints(*data, t, states.col(t), d, unused);
      lowest = std::min(lowest, d.minCoeff());
    }
    return lowest;
  }
};

}  // namespace

TEST(IpoptHorizon, HardConstraintHooks) {
  CandyHorizon h(150, 6);
  const optimize::HorizonProblem& p = *h.hard;
  const std::unique_ptr<problem::ChainData> data = p.createData();
  const int n = p.stateDimension(), dof = h.s.robot->dof();
  Eigen::VectorXd lower(n), upper(n);
  p.stateBounds(0, lower, upper);
  EXPECT_EQ(lower, upper);
  EXPECT_EQ(lower, p.priorStates().col(0));
  p.stateBounds(3, lower, upper);
  EXPECT_EQ(lower.head(dof), h.s.robot->lowerLimits());
  EXPECT_EQ(upper.head(dof), h.s.robot->upperLimits());
  EXPECT_EQ(lower.tail(n - dof), Eigen::VectorXd::Zero(n - dof));
  EXPECT_EQ(upper.tail(n - dof), Eigen::VectorXd::Ones(n - dof));
  EXPECT_EQ(p.constraintDimension(0), 0);
  ASSERT_EQ(p.constraintDimension(3), static_cast<int>(h.s.collision->pairs().size()));

  // The distance Jacobian against central differences, for the pairs within the cutoff.
  const int m = p.constraintDimension(3);
  Eigen::VectorXd x = p.priorStates().col(3), d(m), dp(m), dm(m);
  Eigen::MatrixXd J(m, n), unused(m, n);
  p.calcConstraints(*data, 3, x, d, J);
  EXPECT_EQ(J.rightCols(n - dof), Eigen::MatrixXd::Zero(m, n - dof));
  int checked = 0;
  double worst = 0.0;
  for (int i = 0; i < dof; ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += test::kFiniteDifferenceStep;
    xm[i] -= test::kFiniteDifferenceStep;
    p.calcConstraints(*data, 3, xp, dp, unused);
    p.calcConstraints(*data, 3, xm, dm, unused);
    for (int k = 0; k < m; ++k) {
      if (d[k] > 0.8 * optimize::HorizonProblem::kDistanceCutoff) continue;  // lower bounds only beyond the cutoff
      worst = std::max(worst, std::abs((dp[k] - dm[k]) / (2 * test::kFiniteDifferenceStep) - J(k, i)));
      checked += i == 0;
    }
  }
  EXPECT_GT(checked, 3);
  EXPECT_LT(worst, 1e-5);
  // The hard form has no collision or joint-limit cost: its objective is the soft one's minus them.
  EXPECT_LE(h.hard->calcObjective(*data, p.priorStates()), h.soft->calcObjective(*h.soft->createData(), p.priorStates()));
}

TEST(Ipopt, AgreesWithTheEksOnASmoothChain) {
  // No bounds, smooth J: both reach the same stationary point.
  const Pendulum pendulum;
  const Eigen::MatrixXd start = Eigen::MatrixXd::Zero(3, 6);
  eks::EksSettings settings;
  settings.max_sweeps = 100;
  settings.progress_tolerance = 0.0;  // to the stationary point
  const eks::EksResult eks = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start);
  const ipopt::IpoptResult reference = ipopt::IpoptSolver().solve(pendulum, start);
  ASSERT_TRUE(reference.success) << reference.status;
  EXPECT_NEAR(eks.objective, reference.objective, 1e-8 * reference.objective);
  EXPECT_LT((eks.states - reference.states).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(IpoptHorizon, ObjectiveGradientMatchesFiniteDifferences) {
  // dJ/dx of eq. 11 as both solvers assemble it (cost and transition Jacobians, exact) against
  // central differences of J, off the prior
  // (activations inside (0, 1)) and with the cup carried, so that every term is active.
  CandyHorizon h(230, 4);
  const optimize::HorizonProblem& problem = *h.soft;
  const std::unique_ptr<problem::ChainData> data = problem.createData();
  const int n = problem.stateDimension(), dof = h.s.robot->dof();
  std::mt19937 rng(6);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::uniform_real_distribution<double> activation(0.1, 0.9);
  Eigen::MatrixXd x = problem.priorStates();
  for (int t = 1; t < problem.steps(); ++t) {
    for (int i = 0; i < dof; ++i) x(i, t) += noise(rng);
    for (int i = dof; i < n; ++i) x(i, t) = activation(rng);
  }
  ipopt::ChainEvaluation evaluation(problem);
  const Eigen::MatrixXd gradient = stackedGradient(evaluation, x);
  const double h_step = 1e-5, scale = gradient.cwiseAbs().maxCoeff();
  double worst = 0.0;
  for (int t = 1; t < problem.steps(); ++t)
    for (int i = 0; i < n; ++i) {
      Eigen::MatrixXd xp = x, xm = x;
      xp(i, t) += h_step;
      xm(i, t) -= h_step;
      const double derivative = (problem.calcObjective(*data, xp) - problem.calcObjective(*data, xm)) / (2 * h_step);
      worst = std::max(worst, std::abs(derivative - gradient(i, t)));
    }
  std::cout << "max |dJ/dx - central difference| " << worst << " (largest |dJ/dx| " << scale << ")\n";
  EXPECT_LT(worst, 1e-3 * scale);
}

TEST(IpoptHorizon, EksAndIpoptAgreeOnACandyHorizon) {
  // 12 steps from 3.75 s: the right hand near the cup, the obstacle 2 cm closer to the path.
  CandyHorizon h(150, 12, Eigen::Vector3d(0.0, -0.02, 0.0));
  const Eigen::MatrixXd initial = h.soft->priorStates();
  const eks::EksResult eks = eks::ExtendedKalmanSmoother(h.s.optimizer.eks).solve(*h.soft, initial);
  const ipopt::IpoptResult reference = ipopt::IpoptSolver().solve(*h.soft, initial);
  ASSERT_TRUE(reference.success) << reference.status;
  const double gap = (eks.objective - reference.objective) / std::abs(reference.objective);
  std::cout << "J prior " << eks.initial_objective << ", EKS " << eks.objective << " (" << eks.sweeps << " sweeps), Ipopt "
            << reference.objective << " (" << reference.iterations << " iterations, " << reference.status << "), gap " << gap
            << ", max |x_EKS - x_Ipopt| " << (eks.states - reference.states).cwiseAbs().maxCoeff() << "\n";
  // The same J from the same start. Ipopt is the tight optimum: the EKS is not meaningfully
  // below it, and within 1e-3 above (measured 5e-5; an EKS that projected its steps onto the
  // domain without holding active faces stopped 5e-3 above).
  EXPECT_GT(gap, -1e-6);
  EXPECT_LT(gap, 1e-3);
  EXPECT_LT(reference.objective, 0.95 * eks.initial_objective);
}

TEST(IpoptHorizon, HardFormulationKeepsDistancesAndJointLimits) {
  CandyHorizon h(150, 12);
  // Move the obstacle, in the world the problem holds, 1 cm into the arm at the middle step:
  // the prior then penetrates it and the hard form has to move the arm away.
  const robot::CollisionModel& collision = *h.s.collision;
  const int obstacle = collision.objectIndex("obstacle");
  robot::KinematicsData kinematics = h.s.robot->createData();
  robot::CollisionData data = collision.createData();
  data.object_pose = h.prior.states[6].world.object_pose;
  h.s.robot->calcKinematics(kinematics, h.prior.q.col(6));
  collision.calcDistances(kinematics, data);
  int closest = -1;
  for (std::size_t p = 0; p < collision.pairs().size(); ++p)
    if (collision.shapes()[collision.pairs()[p].b].object == obstacle && (closest < 0 || data.pair[p].distance < data.pair[closest].distance))
      closest = static_cast<int>(p);
  ASSERT_GE(closest, 0);
  const Eigen::Vector3d shift = (data.pair[closest].distance + 0.01) * data.pair[closest].normal;  // normal: obstacle -> arm
  for (predict::SimulationState& state : h.prior.states) state.world.object_pose[obstacle].translation() += shift;
  const double prior_distance = h.minDistance(h.hard->priorStates());
  ASSERT_LT(prior_distance, -0.005);

  ipopt::IpoptSettings settings;
  settings.formulation = ipopt::Formulation::Hard;
  settings.max_iterations = 400;
  const ipopt::IpoptResult result = ipopt::IpoptSolver(settings).solve(*h.hard, h.hard->priorStates());
  std::cout << "hard: " << result.status << ", " << result.iterations << " iterations, J " << result.objective
            << ", min distance prior " << prior_distance << " -> " << h.minDistance(result.states) << ", violation "
            << result.max_constraint_violation << "\n";
  // The transition contains RMRC's collision gradient, which jumps where nearest features
  // switch: Ipopt may stop without convergence here; the point returned must be feasible.
  ASSERT_TRUE(result.success || result.returned_best_feasible) << result.status;
  EXPECT_GE(h.minDistance(result.states), -1e-6);
  const int dof = h.s.robot->dof();
  for (int t = 0; t < h.hard->steps(); ++t) {
    EXPECT_TRUE((result.states.col(t).head(dof).array() >= h.s.robot->lowerLimits().array()).all()) << t;
    EXPECT_TRUE((result.states.col(t).head(dof).array() <= h.s.robot->upperLimits().array()).all()) << t;
  }
  EXPECT_EQ(result.states.col(0), h.hard->priorStates().col(0)) << "x_0 is fixed to the current state";
  EXPECT_LT(result.max_constraint_violation, 1e-6);
}
