#include "ode/integrator.hpp"

#include "ode/arkode_integrator.hpp"
#include "ode/cvode_integrator.hpp"
#include "ode/explicit_integrators.hpp"

namespace rhomp::ode {

OdeSystem::~OdeSystem() = default;

void OdeSystem::calcJacobian(double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::MatrixXd>) {
  throw std::logic_error("OdeSystem::calcJacobian called on a system that provides no Jacobian");
}

Integrator::~Integrator() = default;

const char* toString(Method method) {
  switch (method) {
    case Method::CvodeBdf: return "cvode_bdf";
    case Method::CvodeAdams: return "cvode_adams";
    case Method::ExplicitEuler: return "euler";
    case Method::Rk4: return "rk4";
    case Method::ArkodeErk: return "arkode_erk";
    case Method::ArkodeDirk: return "arkode_dirk";
  }
  return "?";
}

Method parseMethod(const std::string& name) {
  for (const Method method :
       {Method::CvodeBdf, Method::CvodeAdams, Method::ExplicitEuler, Method::Rk4, Method::ArkodeErk, Method::ArkodeDirk})
    if (name == toString(method)) return method;
  throw std::invalid_argument("unknown integrator '" + name + "' (cvode_bdf, cvode_adams, euler, rk4, arkode_erk or arkode_dirk)");
}

bool validOrder(Method method, int order) {
  if (order == 0) return true;
  // ARKODE 5.4's tableaux: ERK 2-6 and 8 (asked for 7, ERKStep takes its 8th-order table), DIRK 2-5.
  if (method == Method::ArkodeErk) return (order >= 2 && order <= 6) || order == 8;
  if (method == Method::ArkodeDirk) return order >= 2 && order <= 5;
  return false;
}

const char* ordersOf(Method method) {
  switch (method) {
    case Method::ArkodeErk: return "2 .. 6 or 8 (0: the default, 4)";
    case Method::ArkodeDirk: return "2 .. 5 (0: the default, 4)";
    default: return "0 (it has one order)";
  }
}

std::unique_ptr<Integrator> makeIntegrator(const IntegratorSettings& settings, int dimension) {
  if (dimension <= 0) throw std::invalid_argument("integrator: dimension must be positive");
  if (!(settings.relative_tolerance > 0.0) || !(settings.absolute_tolerance > 0.0))
    throw std::invalid_argument("integrator: tolerances must be positive");
  if (!(settings.fixed_step >= 0.0)) throw std::invalid_argument("integrator: the fixed step must be non-negative");
  if (settings.max_steps <= 0) throw std::invalid_argument("integrator: max_steps must be positive");
  if (settings.order != 0 && !validOrder(settings.method, settings.order))
    throw std::invalid_argument(std::string("integrator: ") + toString(settings.method) + " takes an order of " +
                                ordersOf(settings.method) + ", got " + std::to_string(settings.order));
  switch (settings.method) {
    case Method::CvodeBdf:
    case Method::CvodeAdams: return std::make_unique<CvodeIntegrator>(settings, dimension);
    case Method::ExplicitEuler:
    case Method::Rk4: return std::make_unique<FixedStepIntegrator>(settings, dimension);
    case Method::ArkodeErk:
    case Method::ArkodeDirk: return std::make_unique<ArkodeIntegrator>(settings, dimension);
  }
  throw std::invalid_argument("integrator: unknown method");
}

}  // namespace rhomp::ode
