#pragma once
/// @file
/// One integrator interface for the CTRNN and MP dynamics: advance y' = f(t, y) from t to t + dt.
/// Implementations: CVODE BDF (dense Newton, the system's analytic Jacobian when it has one),
/// CVODE Adams (fixed-point iteration), ARKODE's adaptive explicit Runge-Kutta (ERK, orders 2-6, 8)
/// and diagonally implicit Runge-Kutta (DIRK, orders 2-5; dense Newton as BDF's), explicit Euler
/// and classical RK4 at a fixed step.
///
/// This header includes no SUNDIALS header: CVODE and ARKODE live inside librhomp_ode.so with its symbols
/// hidden, because Simbody's libSimTKmath exports an old copy of SUNDIALS' N_Vector functions
/// (../shared/notes/dependencies.md).

#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#define RHOMP_ODE_API __attribute__((visibility("default")))

namespace rhomp::ode {

/// y' = f(t, y), optionally with its Jacobian df/dy.
class RHOMP_ODE_API OdeSystem {
 public:
  virtual ~OdeSystem();
  virtual int dimension() const = 0;
  virtual void calcRhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> ydot) = 0;
  virtual bool providesJacobian() const { return false; }
  /// df/dy, dimension x dimension. Called only when providesJacobian().
  virtual void calcJacobian(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::MatrixXd> jacobian);
};

enum class Method { CvodeBdf, CvodeAdams, ExplicitEuler, Rk4, ArkodeErk, ArkodeDirk };

/// "cvode_bdf", "cvode_adams", "euler", "rk4", "arkode_erk", "arkode_dirk".
RHOMP_ODE_API const char* toString(Method method);
/// Inverse of toString; throws std::invalid_argument listing the valid names.
RHOMP_ODE_API Method parseMethod(const std::string& name);

struct IntegratorSettings {
  Method method = Method::CvodeBdf;
  double relative_tolerance = 1e-6;  ///< CVODE, ARKODE
  double absolute_tolerance = 1e-8;  ///< CVODE, ARKODE
  long max_steps = 20000;            ///< CVODE, ARKODE: internal steps per advance
  /// ARKODE: the order of the method's tableau (ERK 2-6 or 8, DIRK 2-5; 0: ARKODE's default, 4).
  int order = 0;
  /// Euler and RK4: the largest step; each advance takes ceil(dt / fixed_step) equal steps.
  /// 0 means one step per advance (the control step).
  double fixed_step = 0.0;
};

/// What one advance cost.
struct AdvanceStats {
  long steps = 0;                 ///< accepted internal steps
  long rhs_evaluations = 0;       ///< including those spent on difference-quotient Jacobians
  long jacobian_evaluations = 0;  ///< analytic or difference-quotient Jacobians (BDF, DIRK)
  long rejected_steps = 0;        ///< steps the error test rejected (CVODE, ARKODE)
  long linear_solver_setups = 0;  ///< factorizations of the Newton matrix (BDF, DIRK)
};

/// A failure of the integrator: a CVODE or ARKODE flag (named in the message) or a non-finite state.
class RHOMP_ODE_API IntegrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RHOMP_ODE_API Integrator {
 public:
  virtual ~Integrator();
  /// Advances y (in place) from t to t + dt. The right-hand side is treated as smooth over the
  /// interval: CVODE is re-initialized at t, so inputs may jump between advances.
  virtual AdvanceStats advance(OdeSystem& system, double t, double dt, Eigen::Ref<Eigen::VectorXd> y) = 0;
  const IntegratorSettings& settings() const { return settings_; }
  int dimension() const { return dimension_; }

 protected:
  Integrator(const IntegratorSettings& settings, int dimension) : settings_(settings), dimension_(dimension) {}
  IntegratorSettings settings_;
  int dimension_;
};

/// Whether `method` has a tableau of `order` (0, the default, always).
RHOMP_ODE_API bool validOrder(Method method, int order);
/// The orders `method` takes, in words (for messages).
RHOMP_ODE_API const char* ordersOf(Method method);

/// Creates the integrator for systems of the given dimension (work memory allocated here, once).
/// Throws std::invalid_argument for non-positive dimension, tolerances, a negative step or an
/// order outside the method's.
RHOMP_ODE_API std::unique_ptr<Integrator> makeIntegrator(const IntegratorSettings& settings, int dimension);

}  // namespace rhomp::ode
