#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "motion/hierarchy.hpp"
#include "ode/integrator.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using namespace rhomp::motion;

namespace {

/// Fixed points of tau du/dt = -u - kappa u^3 + h + w0 f(u) + s by bisection on a fine grid.
std::vector<double> fixedPoints(const NeuronParams& p, double s) {
  auto rhs = [&](double u) { return -u - p.kappa * u * u * u + p.h + p.w0 * sigmoid(u, p.slope) + s; };
  std::vector<double> roots;
  for (double u = -6.0; u < 6.0; u += 1e-3) {
    double a = u, b = u + 1e-3;
    if (rhs(a) * rhs(b) > 0.0) continue;
    for (int i = 0; i < 60; ++i) {
      const double m = 0.5 * (a + b);
      (rhs(a) * rhs(m) <= 0.0 ? b : a) = m;
    }
    roots.push_back(0.5 * (a + b));
  }
  return roots;
}

double slopeAt(const NeuronParams& p, double u) {
  return -1.0 - 3.0 * p.kappa * u * u + p.w0 * sigmoidDerivative(u, p.slope);
}

}  // namespace

TEST(Ctrnn, FixedPointsWithoutStimulusAreHAndHPlusW0) {
  // Paper (eq. 4): with w0 = -2h and h = -1.8 there are two symmetric stable fixed points at h
  // and h + w0. Checked for our sigmoid (slope 4) with kappa = 0, and how kappa moves them.
  NeuronParams p;
  const std::vector<double> roots = fixedPoints(p, 0.0);
  ASSERT_EQ(roots.size(), 3u);
  EXPECT_NEAR(roots[0], p.h, 0.005);           // -1.797: f(h) = 7.5e-4 lifts it a little
  EXPECT_NEAR(roots[2], p.h + p.w0, 0.005);    // +1.797
  EXPECT_NEAR(roots[1], 0.0, 1e-9);            // the unstable one between
  EXPECT_NEAR(roots[0], -roots[2], 1e-9);      // symmetric
  EXPECT_LT(slopeAt(p, roots[0]), 0.0);
  EXPECT_LT(slopeAt(p, roots[2]), 0.0);
  EXPECT_GT(slopeAt(p, roots[1]), 0.0);
  // kappa > 0 pulls both stable points towards 0, still symmetric and stable.
  p.kappa = 0.1;
  const std::vector<double> cubic = fixedPoints(p, 0.0);
  ASSERT_EQ(cubic.size(), 3u);
  EXPECT_GT(cubic[0], -1.797);
  EXPECT_LT(cubic[2], 1.797);
  EXPECT_NEAR(cubic[0], -cubic[2], 1e-9);
  EXPECT_LT(slopeAt(p, cubic[2]), 0.0);
  // The bistable range of the stimulus used to design the scenarios: about (-0.9, 0.9).
  p.kappa = 0.0;
  EXPECT_EQ(fixedPoints(p, 0.85).size(), 3u);
  EXPECT_EQ(fixedPoints(p, 0.95).size(), 1u);
  EXPECT_EQ(fixedPoints(p, -0.95).size(), 1u);
}

namespace {

/// Loads a scenario and its first simulation state.
struct Fixture {
  rhomp::scenario::Scenario scenario;
  rhomp::predict::SimulatorWorkspace workspace;
  rhomp::predict::SimulationState state;
  explicit Fixture(const std::string& file)
      : scenario(rhomp::scenario::loadScenario(rhomp::test::sourcePath(file))),
        workspace(scenario.simulator->createWorkspace()),
        state(scenario.simulator->initialState(scenario.initial_q, workspace)) {}
};

}  // namespace

TEST(Hierarchy, OdeJacobianMatchesFiniteDifferences) {
  Fixture f("models/scenarios/candy.yaml");
  const MotionModel& model = *f.scenario.motion;
  f.scenario.simulator->evaluate(f.state, 0.4, f.workspace);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  Eigen::VectorXd x = f.state.motion;
  for (int e = 0; e < model.numNeurons(); ++e) x[e] = 2.5 * noise(rng);  // neurons anywhere, not only at rest
  const int n = model.stateDimension();
  Eigen::MatrixXd analytic(n, n);
  model.calcJacobian(x, f.workspace.motion, analytic);
  Eigen::VectorXd plus(n), minus(n);
  double worst = 0.0;
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd xp = x, xm = x;
    xp[j] += 1e-6, xm[j] -= 1e-6;
    model.calcRhs(xp, f.workspace.motion, plus);
    model.calcRhs(xm, f.workspace.motion, minus);
    worst = std::max(worst, ((plus - minus) / 2e-6 - analytic.col(j)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(Hierarchy, CvodeAgreesWithRk4AtASmallStep) {
  Fixture f("models/scenarios/candy.yaml");
  const MotionModel& model = *f.scenario.motion;
  f.scenario.simulator->evaluate(f.state, 0.7, f.workspace);  // risk held at 0.7: reactions switch
  HierarchyDynamics dynamics(model, f.workspace.motion);
  rhomp::ode::IntegratorSettings bdf;
  bdf.relative_tolerance = 1e-10;
  bdf.absolute_tolerance = 1e-12;
  rhomp::ode::IntegratorSettings rk4;
  rk4.method = rhomp::ode::Method::Rk4;
  rk4.fixed_step = 1e-3;
  Eigen::VectorXd a = f.state.motion, b = f.state.motion;
  auto implicit = rhomp::ode::makeIntegrator(bdf, model.stateDimension());
  auto explicit_rk4 = rhomp::ode::makeIntegrator(rk4, model.stateDimension());
  for (int k = 0; k < 40; ++k) {  // one second
    implicit->advance(dynamics, k * 0.025, 0.025, a);
    explicit_rk4->advance(dynamics, k * 0.025, 0.025, b);
  }
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT((a - f.state.motion).norm(), 1.0) << "the neurons should have moved";
}

TEST(Hierarchy, AttractorConvergesExponentially) {
  // One MP under a root skill whose neuron is saturated (a = 1): its command follows
  // dy/dt = -K y, so y(t) = y0 exp(-K t).
  Fixture f("models/scenarios/reach-iiwa.yaml");
  MovementPrimitive mp;
  mp.name = "reach";
  mp.gain = 2.0;
  mp.task = std::make_shared<PositionTaskMap>(f.scenario.robot->linkIndex("iiwa_link_ee"), Eigen::Vector3d::Zero(),
                                              FrameRef{}, Eigen::Vector3d(0.5, 0.2, 0.6));
  Neuron drive;
  drive.parent = 0;
  drive.child = {NodeRef::Kind::Mp, 0};
  drive.excitation = 10.0;
  const MotionModel model({mp}, {Skill{"root", {}, -1}}, {drive}, 0, NeuronParams{}, f.scenario.robot->dof());
  MotionData data = model.createData();
  const TaskContext context{*f.scenario.robot, f.workspace.kinematics, f.state.world.object_pose, f.state.world.carried_by};
  Eigen::VectorXd x = model.initialState(context, f.state.world, data);
  x[0] = 11.8;  // the neuron at its fixed point h + w0 + 10: f(u) = 1 to 1e-20
  const Eigen::VectorXd y0 = x.tail(3);
  HierarchyDynamics dynamics(model, data);
  rhomp::ode::IntegratorSettings bdf;
  bdf.relative_tolerance = 1e-10;
  bdf.absolute_tolerance = 1e-12;
  auto integrator = rhomp::ode::makeIntegrator(bdf, model.stateDimension());
  for (int k = 0; k < 20; ++k) integrator->advance(dynamics, k * 0.025, 0.025, x);
  EXPECT_GT(y0.norm(), 0.1);
  EXPECT_LT((x.tail(3) - y0 * std::exp(-2.0 * 0.5)).norm(), 1e-7);
}

TEST(Hierarchy, SequenceBlendsSmoothly) {
  // reach-iiwa: reach_a hands over to reach_b. The activations blend over several control steps
  // (no jump of 0.5 or more in one 25 ms step, b takes at least 4 steps from 0.1 to 0.9) and the
  // two overlap during the hand-over.
  Fixture f("models/scenarios/reach-iiwa.yaml");
  const MotionModel& model = *f.scenario.motion;
  const int a = model.findMp("reach_a"), b = model.findMp("reach_b");
  double previous_a = 0.0, previous_b = 0.0, largest_jump = 0.0;
  int both = 0, rising = 0;
  bool switched = false;
  for (int k = 0; k < 320; ++k) {
    f.scenario.simulator->step(f.state, 0.0, f.workspace);
    const double now_a = f.workspace.motion.mp_activation[a], now_b = f.workspace.motion.mp_activation[b];
    largest_jump = std::max({largest_jump, std::abs(now_a - previous_a), std::abs(now_b - previous_b)});
    both += now_a > 0.1 && now_b > 0.1;
    rising += now_b > 0.1 && now_b < 0.9 && !switched;
    switched |= now_b > 0.9 && now_a < 0.1;
    previous_a = now_a, previous_b = now_b;
  }
  EXPECT_TRUE(switched);
  EXPECT_LT(largest_jump, 0.5);
  EXPECT_GE(rising, 4);
  EXPECT_GE(both, 2) << "the two MPs should overlap for a few steps";
}

TEST(Hierarchy, InvalidHierarchiesAreRejected) {
  const NeuronParams p;
  auto mp = [] {
    MovementPrimitive m;
    m.name = "m";
    m.task = std::make_shared<JointTaskMap>(std::vector<int>{0}, Eigen::VectorXd::Zero(1));
    return m;
  };
  std::vector<Skill> skills = {{"a", {}, -1}, {"b", {}, -1}};
  Neuron ab;
  ab.parent = 0, ab.child = {NodeRef::Kind::Skill, 1};
  Neuron ba;
  ba.parent = 1, ba.child = {NodeRef::Kind::Skill, 0};
  EXPECT_THROW(MotionModel({mp()}, skills, {ab, ba}, 0, p, 1), rhomp::InputError);  // root driven / cycle
  Neuron bb;
  bb.parent = 1, bb.child = {NodeRef::Kind::Skill, 1};
  EXPECT_THROW(MotionModel({mp()}, skills, {ab, bb}, 0, p, 1), rhomp::InputError);  // b drives itself
  // a -> b -> c -> b: a cycle below the root.
  std::vector<Skill> three = {{"a", {}, -1}, {"b", {}, -1}, {"c", {}, -1}};
  Neuron bc, cb;
  bc.parent = 1, bc.child = {NodeRef::Kind::Skill, 2};
  cb.parent = 2, cb.child = {NodeRef::Kind::Skill, 1};
  try {
    MotionModel({mp()}, three, {ab, bc, cb}, 0, p, 1);
    FAIL() << "no error for a cycle";
  } catch (const rhomp::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("through a cycle"), std::string::npos) << error.what();
  }
  Neuron bad;
  bad.parent = 0, bad.child = {NodeRef::Kind::Mp, 5};
  EXPECT_THROW(MotionModel({mp()}, skills, {bad}, 0, p, 1), rhomp::InputError);
  NeuronParams negative;
  negative.tau = -1;
  EXPECT_THROW(MotionModel({mp()}, skills, {}, 0, negative, 1), rhomp::InputError);
}
