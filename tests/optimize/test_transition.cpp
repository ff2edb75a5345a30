/// The transition f(q_t, a_t) of eq. 11 is exactly the step of the MP layer.

#include <algorithm>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "optimize/transition.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

/// The kinematic prediction of `horizon` steps from step `start` of the scenario's run (risk 0).
predict::Prediction predictFrom(const scenario::Scenario& s, int start, int horizon) {
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  for (int k = 0; k < start; ++k) s.simulator->step(state, 0.0, ws);
  return s.simulator->predict(state, horizon, 0.0, ws);
}

}  // namespace

TEST(Transition, ReproducesThePredictionStepByStep) {
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  const predict::Prediction prior = predictFrom(s, 160, 80);  // through the grasp, with a carried cup later
  const optimize::Transition f(*s.simulator);
  optimize::TransitionData data = f.createData();
  Eigen::VectorXd next(s.robot->dof());
  double worst = 0.0;
  for (int t = 0; t + 1 < 80; ++t) {
    f.calc(data, prior.states[t], prior.commands[t], prior.q.col(t), prior.activation.col(t), next);
    worst = std::max(worst, (next - prior.q.col(t + 1)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_TRUE(prior.final_state.world.grasped[s.collision->objectIndex("cup")]) << "the horizon should include the grasp";
}

TEST(Transition, ActivationsAreUsedAsGivenWithoutAKinkAtOne) {
  // The paper clips a to [0, 1]; here the horizon problem's domain keeps it there and f has no
  // kink at the face a_i = 1: the exact df/da there is the central difference across it.
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  const predict::Prediction prior = predictFrom(s, 20, 2);
  const optimize::Transition f(*s.simulator);
  optimize::TransitionData data = f.createData();
  const int dof = s.robot->dof(), mps = static_cast<int>(s.motion->mps().size());
  Eigen::VectorXd a = prior.activation.col(0), at_one(dof), plus(dof), minus(dof), off(dof);
  Eigen::MatrixXd jacobian_q(dof, dof), jacobian_a(dof, mps);
  const int pregrasp = s.motion->findMp("r_pregrasp");
  a[pregrasp] = 1.0;
  f.calcDiff(data, prior.states[0], prior.commands[0], prior.q.col(0), a, at_one, jacobian_q, jacobian_a);
  const double h = 1e-6;
  a[pregrasp] = 1.0 + h;
  f.calc(data, prior.states[0], prior.commands[0], prior.q.col(0), a, plus);
  a[pregrasp] = 1.0 - h;
  f.calc(data, prior.states[0], prior.commands[0], prior.q.col(0), a, minus);
  const Eigen::VectorXd central = (plus - minus) / (2 * h);
  EXPECT_GT(central.norm(), 1e-3) << "the activation should move the joints";
  EXPECT_LT((jacobian_a.col(pregrasp) - central).cwiseAbs().maxCoeff(), 1e-6 * central.cwiseAbs().maxCoeff());
  a[pregrasp] = 0.0;
  f.calc(data, prior.states[0], prior.commands[0], prior.q.col(0), a, off);
  EXPECT_GT((at_one - off).norm(), 1e-6);
}

namespace {

/// Central differences of f in (q, a): dof x (dof + MPs).
Eigen::MatrixXd centralDifferences(const optimize::Transition& f, optimize::TransitionData& data, const predict::SimulationState& held,
                                   const Eigen::VectorXd& commands, const Eigen::VectorXd& q, const Eigen::VectorXd& a) {
  const int dof = static_cast<int>(q.size()), n = dof + static_cast<int>(a.size());
  const double h = 1e-6;
  Eigen::MatrixXd jacobian(dof, n);
  Eigen::VectorXd x(n), plus(dof), minus(dof);
  x << q, a;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    f.calc(data, held, commands, xp.head(dof), xp.tail(n - dof), plus);
    f.calc(data, held, commands, xm.head(dof), xm.tail(n - dof), minus);
    jacobian.col(i) = (plus - minus) / (2 * h);
  }
  return jacobian;
}

/// max |exact - central| / max |central| over [df/dq, df/da].
double relativeError(const optimize::Transition& f, optimize::TransitionData& data, const predict::SimulationState& held,
                     const Eigen::VectorXd& commands, const Eigen::VectorXd& q, const Eigen::VectorXd& a) {
  const int dof = static_cast<int>(q.size()), mps = static_cast<int>(a.size());
  Eigen::VectorXd next(dof);
  Eigen::MatrixXd exact(dof, dof + mps);
  f.calcDiff(data, held, commands, q, a, next, exact.leftCols(dof), exact.rightCols(mps));
  const Eigen::MatrixXd central = centralDifferences(f, data, held, commands, q, a);
  return (exact - central).cwiseAbs().maxCoeff() / central.cwiseAbs().maxCoeff();
}

}  // namespace

TEST(Transition, ExactJacobianMatchesCentralDifferences) {
  // At candy states where every part of f is active: the cup carried (its pairs move with the
  // hand), a joint inside its limit margin, and a capsule pair in penetration.
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  const predict::Prediction prior = predictFrom(s, 230, 3);
  ASSERT_TRUE(prior.states[0].world.grasped[s.collision->objectIndex("cup")]);
  const optimize::Transition f(*s.simulator);
  optimize::TransitionData data = f.createData();
  const int dof = s.robot->dof(), mps = static_cast<int>(s.motion->mps().size());
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::uniform_real_distribution<double> activation(0.05, 0.95);
  Eigen::VectorXd q = prior.q.col(1), a(mps);
  for (int i = 0; i < dof; ++i) q[i] += noise(rng);
  for (int i = 0; i < mps; ++i) a[i] = activation(rng);
  const predict::SimulationState& held = prior.states[1];
  const Eigen::VectorXd& commands = prior.commands[1];

  const double carried = relativeError(f, data, held, commands, q, a);
  EXPECT_LT(carried, 1e-6) << "cup carried";

  // A joint inside the margin of its upper limit (the C2 border cost).
  Eigen::VectorXd near_limit = q;
  const int elbow = s.robot->jointIndex("r_elbow");
  const double range = s.robot->upperLimits()[elbow] - s.robot->lowerLimits()[elbow];
  near_limit[elbow] = s.robot->upperLimits()[elbow] - 0.3 * s.optimizer.joint_limits.margin_fraction * range;
  const double limit = relativeError(f, data, held, commands, near_limit, a);
  EXPECT_LT(limit, 1e-6) << "joint near its limit";

  // A capsule or sphere pair of the robot 1 .. 5 mm in penetration, and every other pair within
  // the margin with an exact distance Hessian (not a penetrating box or cylinder: FCL's contact
  // query is approximate there, see robot/collision_model.hpp).
  const robot::CollisionModel& collision = *s.collision;
  robot::KinematicsData kinematics = s.robot->createData();
  robot::CollisionData distances = collision.createData();
  Eigen::VectorXd gradient(dof);
  Eigen::MatrixXd hessian(dof, dof);
  auto capsuleLike = [&](int shape) {
    const robot::Shape::Kind kind = collision.shapes()[shape].shape.kind;
    return kind == robot::Shape::Kind::Capsule || kind == robot::Shape::Kind::Sphere;
  };
  Eigen::VectorXd penetrating;
  std::normal_distribution<double> wide(0.0, 0.4);
  for (int trial = 0; trial < 20000 && penetrating.size() == 0; ++trial) {
    Eigen::VectorXd candidate = q;
    for (int i = 0; i < dof; ++i) candidate[i] = std::clamp(q[i] + wide(rng), s.robot->lowerLimits()[i], s.robot->upperLimits()[i]);
    s.robot->calcKinematics(kinematics, candidate);
    collision.calcDistances(kinematics, distances, 0.0);
    bool found = false;
    for (int p = 0; p < collision.numSelfPairs() && !found; ++p) {
      const robot::PairDistance& pair = distances.pair[p];
      found = pair.exact && pair.distance < -1e-3 && pair.distance > -5e-3 && capsuleLike(collision.pairs()[p].a) &&
              capsuleLike(collision.pairs()[p].b);
    }
    if (!found) continue;
    for (std::size_t o = 0; o < held.world.object_pose.size(); ++o) {  // the world of the transition
      distances.object_pose[o] = held.world.object_pose[o];
      distances.object_carrier[o] = held.world.carried_by[o];
    }
    optimize::Transition::placeCarriedObjects(kinematics, held, distances.object_pose);
    collision.calcCostGradientAndHessian(kinematics, distances, s.rmrc->collisionParams(), gradient, hessian);
    if (distances.approximate_hessians == 0) penetrating = candidate;
  }
  ASSERT_GT(penetrating.size(), 0) << "no penetrating capsule pair found";
  const double penetration = relativeError(f, data, held, commands, penetrating, a);
  EXPECT_LT(penetration, 1e-6) << "a capsule pair in penetration";
  std::cout << "relative error of the exact df/dx: cup carried " << carried << ", joint near its limit " << limit
            << ", pair in penetration " << penetration << "\n";
}

TEST(Transition, ActivationCurvatureMatchesFiniteDifferences) {
  // sum_k v_k d^2 f_k / da^2 against central differences of v^T df/da, the cup carried.
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  const predict::Prediction prior = predictFrom(s, 230, 3);
  const optimize::Transition f(*s.simulator);
  optimize::TransitionData data = f.createData();
  const int dof = s.robot->dof(), mps = static_cast<int>(s.motion->mps().size());
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> activation(0.05, 0.95);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd a(mps), v(dof), next(dof);
  for (int i = 0; i < mps; ++i) a[i] = activation(rng);
  for (int i = 0; i < dof; ++i) v[i] = normal(rng);
  const predict::SimulationState& held = prior.states[1];
  const Eigen::VectorXd& commands = prior.commands[1];
  const Eigen::VectorXd q = prior.q.col(1);
  Eigen::MatrixXd jacobian_q(dof, dof), jacobian_a(dof, mps), exact = Eigen::MatrixXd::Zero(mps, mps), central(mps, mps);
  f.calcDiff(data, held, commands, q, a, next, jacobian_q, jacobian_a);
  f.addActivationCurvature(data, v, exact);
  const double h = 1e-6;
  for (int j = 0; j < mps; ++j) {
    Eigen::VectorXd plus = a, minus = a;
    plus[j] += h;
    minus[j] -= h;
    f.calcDiff(data, held, commands, q, plus, next, jacobian_q, jacobian_a);
    const Eigen::VectorXd gradient_plus = jacobian_a.transpose() * v;
    f.calcDiff(data, held, commands, q, minus, next, jacobian_q, jacobian_a);
    central.col(j) = (gradient_plus - jacobian_a.transpose() * v) / (2 * h);
  }
  const double error = (exact - central).cwiseAbs().maxCoeff() / central.cwiseAbs().maxCoeff();
  std::cout << "relative error of the activation curvature " << error << " (largest entry " << central.cwiseAbs().maxCoeff() << ")\n";
  EXPECT_LT(error, 1e-6);
}
