/// CVODE (librhomp_ode) and Simbody's own integrators, CPodes (its internal CVODE copy) among
/// them, in one process: the symbol trap of ../shared/notes/dependencies.md.

#include <cmath>

#include <gtest/gtest.h>
#include <Simbody.h>

#include "ode/integrator.hpp"

namespace {

/// Small-angle-free pendulum of length 1 m in Simbody; returns the angle after `duration`.
double simbodyPendulumAngle(SimTK::Integrator* (*make)(const SimTK::System&), double duration) {
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter(system);
  SimTK::GeneralForceSubsystem forces(system);
  SimTK::Force::Gravity gravity(forces, matter, SimTK::UnitVec3(0, -1, 0), 9.81);
  SimTK::Body::Rigid body(SimTK::MassProperties(1.0, SimTK::Vec3(0), SimTK::Inertia(1e-9)));
  SimTK::MobilizedBody::Pin pendulum(matter.Ground(), SimTK::Transform(), body, SimTK::Transform(SimTK::Vec3(0, 1, 0)));
  SimTK::State state = system.realizeTopology();
  pendulum.setOneQ(state, 0, 0.3);
  std::unique_ptr<SimTK::Integrator> integrator(make(system));
  integrator->setAccuracy(1e-8);
  SimTK::TimeStepper stepper(system, *integrator);
  stepper.initialize(state);
  stepper.stepTo(duration);
  return pendulum.getOneQ(integrator->getState(), 0);
}

/// The same pendulum as an ODE for CVODE: theta'' = -g/L sin(theta).
struct Pendulum : rhomp::ode::OdeSystem {
  int dimension() const override { return 2; }
  void calcRhs(double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> ydot) override {
    ydot[0] = y[1];
    ydot[1] = -9.81 * std::sin(y[0]);
  }
};

double cvodePendulumAngle(rhomp::ode::Method method, double duration) {
  rhomp::ode::IntegratorSettings settings;
  settings.method = method;
  settings.relative_tolerance = 1e-10;
  settings.absolute_tolerance = 1e-12;
  auto integrator = rhomp::ode::makeIntegrator(settings, 2);
  Pendulum pendulum;
  Eigen::VectorXd y(2);
  y << 0.3, 0.0;
  for (double t = 0.0; t < duration - 1e-12; t += 0.025) integrator->advance(pendulum, t, 0.025, y);
  return y[0];
}

}  // namespace

TEST(CvodeWithSimbody, BothIntegratorsAgreeInOneProcess) {
  const double duration = 1.3;  // about 2/3 of the 2.0 s period
  const double bdf = cvodePendulumAngle(rhomp::ode::Method::CvodeBdf, duration);
  const double cpodes = simbodyPendulumAngle([](const SimTK::System& s) -> SimTK::Integrator* {
    return new SimTK::CPodesIntegrator(s, SimTK::CPodes::BDF, SimTK::CPodes::Newton);
  }, duration);
  const double adams = cvodePendulumAngle(rhomp::ode::Method::CvodeAdams, duration);
  const double merson = simbodyPendulumAngle([](const SimTK::System& s) -> SimTK::Integrator* {
    return new SimTK::RungeKuttaMersonIntegrator(s);
  }, duration);
  // ARKODE lives in the same library, behind the same hidden symbols.
  const double erk = cvodePendulumAngle(rhomp::ode::Method::ArkodeErk, duration);
  const double dirk = cvodePendulumAngle(rhomp::ode::Method::ArkodeDirk, duration);
  EXPECT_NEAR(bdf, adams, 1e-6);
  EXPECT_NEAR(bdf, erk, 1e-6);
  EXPECT_NEAR(bdf, dirk, 1e-6);
  EXPECT_NEAR(bdf, cpodes, 1e-5);
  EXPECT_NEAR(bdf, merson, 1e-5);
  EXPECT_GT(std::abs(bdf - 0.3), 1e-3) << "the pendulum should have moved";
}
