/// Linearized stability limits of the explicit integrators on eq. 4 (motion/neuron_stability.hpp),
/// checked against the integrators themselves, and the scenario's run-time warning.

#include <cmath>
#include <complex>

#include <gtest/gtest.h>

#include "motion/neuron_stability.hpp"
#include "ode/integrator.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using namespace rhomp;
using namespace rhomp::motion;

namespace {

/// One neuron of eq. 4 with a constant stimulus.
class Neuron1 : public ode::OdeSystem {
 public:
  Neuron1(const NeuronParams& params, double stimulus) : p_(params), s_(stimulus) {}
  int dimension() const override { return 1; }
  void calcRhs(double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> ydot) override {
    ydot[0] = neuronDrive(p_, y[0], s_) / p_.tau;
  }

 private:
  NeuronParams p_;
  double s_;
};

/// |u - u*| after 400 fixed steps of `step` from u* + 0.01.
double deviationAfter(const NeuronParams& p, double s, double u_star, ode::Method method, double step) {
  ode::IntegratorSettings settings;
  settings.method = method;
  auto integrator = ode::makeIntegrator(settings, 1);
  Neuron1 neuron(p, s);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(1, u_star + 0.01);
  try {
    for (int k = 0; k < 400; ++k) integrator->advance(neuron, k * step, step, u);
  } catch (const ode::IntegrationError&) {
    return std::numeric_limits<double>::infinity();
  }
  return std::abs(u[0] - u_star);
}

std::string iiwaScenario(const std::string& parameters) {
  return std::string("robot:\n  urdf: ") + RHOMP_SOURCE_DIR + "/models/robots/third_party/iiwa14_no_collision.urdf\n" +
         "objects:\n  - {name: target, shape: sphere, radius: 0.02, position: [0.5, 0.2, 0.5]}\n"
         "collision: {enabled: false}\nparameters:\n  dt: 0.025\n" + parameters +
         "mps:\n  - name: reach\n    task: {type: position, link: iiwa_link_ee, reference: target}\n"
         "    goal: [0, 0, 0]\n"
         "skills:\n  - name: main\n    children:\n      - {node: reach, excitation: 2.5}\n";
}

std::vector<std::string> warningsOf(const std::string& parameters) {
  const test::TempFile file("scenario.yaml", iiwaScenario(parameters));
  return scenario::loadScenario(file.path()).warnings;
}

}  // namespace

TEST(NeuronStability, StabilityIntervalsOfEulerAndRk4) {
  EXPECT_DOUBLE_EQ(realStabilityInterval(ode::Method::ExplicitEuler), 2.0);
  const double r = realStabilityInterval(ode::Method::Rk4);
  EXPECT_NEAR(r, 2.785293563, 1e-8);
  for (const ode::Method method : {ode::Method::ExplicitEuler, ode::Method::Rk4}) {
    const double interval = realStabilityInterval(method);
    EXPECT_TRUE(insideStabilityRegion(method, {-interval * (1 - 1e-6), 0.0})) << ode::toString(method);
    EXPECT_FALSE(insideStabilityRegion(method, {-interval * (1 + 1e-6), 0.0})) << ode::toString(method);
    EXPECT_FALSE(insideStabilityRegion(method, {0.1, 0.0})) << "growth is outside";
  }
  EXPECT_FALSE(insideStabilityRegion(ode::Method::ExplicitEuler, {0.0, 0.5})) << "Euler: no part of the imaginary axis";
  EXPECT_TRUE(insideStabilityRegion(ode::Method::Rk4, {0.0, 2.5})) << "RK4 holds the imaginary axis up to 2.83";
  EXPECT_TRUE(insideStabilityRegion(ode::Method::CvodeBdf, {-1e6, 0.0}));
  EXPECT_TRUE(std::isinf(realStabilityInterval(ode::Method::CvodeAdams)));
}

TEST(NeuronStability, FixedPointsAndEigenvalues) {
  NeuronParams p;
  p.tau = 0.1;
  const std::vector<NeuronFixedPoint> points = neuronFixedPoints(p, 0.0);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_NEAR(points[0].u, -1.797, 1e-3);
  EXPECT_NEAR(points[1].u, 0.0, 1e-9);
  EXPECT_NEAR(points[2].u, 1.797, 1e-3);
  for (const NeuronFixedPoint& point : points) {
    EXPECT_NEAR(neuronDrive(p, point.u, 0.0), 0.0, 1e-12);
    const double fd = (neuronDrive(p, point.u + 1e-6, 0.0) - neuronDrive(p, point.u - 1e-6, 0.0)) / 2e-6 / p.tau;
    EXPECT_NEAR(point.eigenvalue, fd, 1e-5 * std::abs(fd));
  }
  EXPECT_TRUE(points[0].stable());
  EXPECT_FALSE(points[1].stable());
  EXPECT_NEAR(points[0].eigenvalue, -1.0 / p.tau, 0.02 / p.tau) << "saturated sigmoid: lambda = -1 / tau";
  EXPECT_NEAR(neuronRestState(p), points[0].u, 1e-12);
  p.kappa = 1.0;
  EXPECT_NEAR(neuronRestState(p), -0.95, 0.05) << "the cubic term pulls the rest state towards 0";
  EXPECT_EQ(neuronFixedPoints(p, 5.0).size(), 1u) << "a strong stimulus leaves one fixed point";
}

TEST(NeuronStability, StepLimitIsWhereTheIntegratorsStopConverging) {
  // Near the limit h* the explicit iteration contracts for h < h* and grows for h > h*.
  for (const double kappa : {0.0, 1.0}) {
    NeuronParams p;
    p.tau = 0.02;
    p.kappa = kappa;
    const double s = 1.5;
    for (const ode::Method method : {ode::Method::ExplicitEuler, ode::Method::Rk4}) {
      const StepLimit limit = neuronStepLimit(p, method, s, s);
      ASSERT_TRUE(std::isfinite(limit.step));
      const std::vector<NeuronFixedPoint> points = neuronFixedPoints(p, s);
      ASSERT_EQ(points.size(), 1u);
      EXPECT_NEAR(limit.step * std::abs(points[0].eigenvalue), realStabilityInterval(method), 1e-9);
      EXPECT_LT(deviationAfter(p, s, points[0].u, method, 0.95 * limit.step), 1e-4) << ode::toString(method) << " kappa " << kappa;
      EXPECT_GT(deviationAfter(p, s, points[0].u, method, 1.05 * limit.step), 1e-2) << ode::toString(method) << " kappa " << kappa;
    }
    EXPECT_TRUE(std::isinf(neuronStepLimit(p, ode::Method::CvodeBdf, s, s).step));
  }
  // kappa = 0, saturated: 2 tau (Euler), 2.785 tau (RK4); the cubic term shrinks it.
  NeuronParams p;
  p.tau = 0.15;
  EXPECT_NEAR(neuronStepLimit(p, ode::Method::ExplicitEuler, -3, 3).step, 2 * p.tau, 0.02 * p.tau);
  EXPECT_NEAR(neuronStepLimit(p, ode::Method::Rk4, -3, 3).step, 2.785 * p.tau, 0.03 * p.tau);
  p.kappa = 1.0;
  EXPECT_LT(neuronStepLimit(p, ode::Method::Rk4, -3, 3).step, 0.5 * 2.785 * p.tau);
}

TEST(NeuronStability, HierarchyLimitOfTheCandy) {
  const scenario::Scenario candy = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  const MotionModel& model = *candy.motion;
  // main -> pick_and_place: w^e 2.5 under the root, risk 5 and four inhibitions of 5.
  int e = -1;
  for (int i = 0; i < model.numNeurons(); ++i)
    if (model.neurons()[i].parent == model.root() && model.neurons()[i].child.kind == NodeRef::Kind::Skill &&
        model.skills()[model.neurons()[i].child.index].name == "pick_and_place")
      e = i;
  ASSERT_GE(e, 0);
  const auto [lo, hi] = stimulusRange(model, e);
  EXPECT_DOUBLE_EQ(hi, 2.5);
  EXPECT_DOUBLE_EQ(lo, 2.5 - 5.0 - 4 * 5.0);
  // tau = 0.15, kappa = 0: neurons at about 1 / tau = 6.7 1/s; the MPs' tracking gain 10 1/s sets the limit.
  const StepLimit rk4 = hierarchyStepLimit(model, ode::Method::Rk4);
  EXPECT_NEAR(rk4.rate, 10.0, 1e-12);
  EXPECT_NE(rk4.limited_by.find("tracking gain"), std::string::npos) << rk4.limited_by;
  EXPECT_NEAR(rk4.step, realStabilityInterval(ode::Method::Rk4) / 10.0, 1e-12);
  EXPECT_TRUE(candy.warnings.empty()) << candy.warnings.front();
  EXPECT_EQ(explicitStabilityWarning(model, candy.integrator, candy.dt), "");
}

TEST(NeuronStability, ScenarioWarnsPastTheLimit) {
  // tau = 5 ms: RK4's limit is 2.785 tau = 13.9 ms < dt = 25 ms.
  const std::vector<std::string> warnings = warningsOf("  integrator: {method: rk4}\n  neuron: {tau: 0.005}\n");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("rk4 at a step of 25 ms is past its linearized stability limit of 13.9"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("tau 0.005"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("use cvode_adams with relative_tolerance 1e-6"), std::string::npos) << warnings[0];
  EXPECT_EQ(warningsOf("  integrator: {method: euler}\n  neuron: {tau: 0.011}\n").size(), 1u) << "Euler: 2 tau = 22 ms";
  EXPECT_TRUE(warningsOf("  integrator: {method: rk4}\n  neuron: {tau: 0.011}\n").empty()) << "RK4: 30.6 ms";
  EXPECT_TRUE(warningsOf("  integrator: {method: rk4, step: 0.005}\n  neuron: {tau: 0.005}\n").empty()) << "5 ms sub-steps";
  EXPECT_TRUE(warningsOf("  integrator: {method: cvode_bdf}\n  neuron: {tau: 0.001}\n").empty());
  EXPECT_EQ(warningsOf("  integrator: {method: rk4}\n  neuron: {tau: 0.05, kappa: 3.0}\n").size(), 1u) << "the cubic term";
}

TEST(NeuronStability, NeuronsStartAtTheirRestState) {
  // kappa = 1: u = h = -1.8 is far from rest (F(h) = 5.8 + w0 f(h)); initialState starts at the fixed point.
  const test::TempFile file("scenario.yaml", iiwaScenario("  integrator: {method: cvode_bdf}\n  neuron: {tau: 0.1, kappa: 1.0}\n"));
  const scenario::Scenario s = scenario::loadScenario(file.path());
  predict::SimulatorWorkspace workspace = s.simulator->createWorkspace();
  const predict::SimulationState state = s.simulator->initialState(s.initial_q, workspace);
  const double rest = neuronRestState(s.motion->params());
  EXPECT_NEAR(rest, -0.95, 0.05);
  for (int e = 0; e < s.motion->numNeurons(); ++e) {
    EXPECT_DOUBLE_EQ(state.motion[e], rest);
    EXPECT_NEAR(neuronDrive(s.motion->params(), state.motion[e], 0.0), 0.0, 1e-12);
  }
}
