/// @file
/// ARKODE ERK and DIRK (SUNDIALS 6, ARKODE 5).

#include "ode/arkode_integrator.hpp"

#include <cstdlib>
#include <exception>

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

namespace rhomp::ode {

struct ArkodeIntegrator::Memory {
  SUNContext context = nullptr;
  void* arkode = nullptr;
  bool implicit = false;  ///< ARKStep (DIRK) rather than ERKStep
  N_Vector y = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  bool analytic_jacobian = false;
  OdeSystem* system = nullptr;  ///< the system of the running advance
  std::exception_ptr callback_error;
  std::string last_message;     ///< ARKODE's own words on the last error
  int n = 0;

  ~Memory() {
    if (arkode) implicit ? ARKStepFree(&arkode) : ERKStepFree(&arkode);
    if (linear_solver) SUNLinSolFree(linear_solver);
    if (matrix) SUNMatDestroy(matrix);
    if (y) N_VDestroy(y);
    if (context) SUNContext_Free(&context);
  }
};

namespace {

std::string flagName(bool implicit, long flag) {
  char* name = implicit ? ARKStepGetReturnFlagName(flag) : ERKStepGetReturnFlagName(flag);
  std::string result = name ? name : "unknown";
  std::free(name);
  return result + " (" + std::to_string(flag) + ")";
}

void check(const ArkodeIntegrator::Memory& m, int flag, const char* call) {
  if (flag < 0) throw IntegrationError(std::string("ARKODE: ") + call + " failed: " + flagName(m.implicit, flag));
}

int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto& m = *static_cast<ArkodeIntegrator::Memory*>(user_data);
  try {
    m.system->calcRhs(t, Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(y), m.n),
                      Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(ydot), m.n));
  } catch (...) {
    m.callback_error = std::current_exception();
    return -1;
  }
  return 0;
}

int jacobian(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* user_data, N_Vector, N_Vector, N_Vector) {
  auto& m = *static_cast<ArkodeIntegrator::Memory*>(user_data);
  try {  // SUNDenseMatrix is column major, like Eigen's default
    m.system->calcJacobian(t, Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(y), m.n),
                           Eigen::Map<Eigen::MatrixXd>(SUNDenseMatrix_Data(J), m.n, m.n));
  } catch (...) {
    m.callback_error = std::current_exception();
    return -1;
  }
  return 0;
}

/// ARKODE's messages go into the exception instead of stderr.
void keepMessage(int, const char* module, const char* function, char* message, void* user_data) {
  static_cast<ArkodeIntegrator::Memory*>(user_data)->last_message =
      std::string(module ? module : "ARKODE") + "/" + (function ? function : "?") + ": " + (message ? message : "");
}

template <typename T>
T* required(T* object, const char* what) {
  if (!object) throw IntegrationError(std::string("ARKODE: could not create ") + what);
  return object;
}

/// The stepper's counters so far (steps, right-hand sides, error test failures; an advance
/// reports their difference) and the linear solver's, which the first step after ReInit restarts
/// (so that after an advance they are that advance's).
AdvanceStats counters(const ArkodeIntegrator::Memory& m) {
  AdvanceStats s;
  if (m.implicit) {
    long explicit_rhs = 0, implicit_rhs = 0;
    ARKStepGetNumSteps(m.arkode, &s.steps);
    ARKStepGetNumRhsEvals(m.arkode, &explicit_rhs, &implicit_rhs);
    ARKStepGetNumErrTestFails(m.arkode, &s.rejected_steps);
    ARKStepGetNumJacEvals(m.arkode, &s.jacobian_evaluations);
    ARKStepGetNumLinSolvSetups(m.arkode, &s.linear_solver_setups);
    s.rhs_evaluations = explicit_rhs + implicit_rhs;
  } else {
    ERKStepGetNumSteps(m.arkode, &s.steps);
    ERKStepGetNumRhsEvals(m.arkode, &s.rhs_evaluations);
    ERKStepGetNumErrTestFails(m.arkode, &s.rejected_steps);
  }
  return s;
}

}  // namespace

ArkodeIntegrator::ArkodeIntegrator(const IntegratorSettings& settings, int dimension)
    : Integrator(settings, dimension), memory_(std::make_unique<Memory>()) {
  Memory& m = *memory_;
  m.n = dimension;
  m.implicit = settings.method == Method::ArkodeDirk;
  check(m, SUNContext_Create(nullptr, &m.context), "SUNContext_Create");
  m.y = required(N_VNew_Serial(dimension, m.context), "the state vector");
  N_VConst(0.0, m.y);
  if (m.implicit) {
    m.arkode = required(ARKStepCreate(nullptr, rhs, 0.0, m.y, m.context), "the ARKStep memory");
    check(m, ARKStepSetUserData(m.arkode, &m), "ARKStepSetUserData");
    check(m, ARKStepSetErrHandlerFn(m.arkode, keepMessage, &m), "ARKStepSetErrHandlerFn");
    check(m, ARKStepSStolerances(m.arkode, settings.relative_tolerance, settings.absolute_tolerance), "ARKStepSStolerances");
    check(m, ARKStepSetMaxNumSteps(m.arkode, settings.max_steps), "ARKStepSetMaxNumSteps");
    if (settings.order > 0) check(m, ARKStepSetOrder(m.arkode, settings.order), "ARKStepSetOrder");
    m.matrix = required(SUNDenseMatrix(dimension, dimension, m.context), "the dense matrix");
    m.linear_solver = required(SUNLinSol_Dense(m.y, m.matrix, m.context), "the dense linear solver");
    check(m, ARKStepSetLinearSolver(m.arkode, m.linear_solver, m.matrix), "ARKStepSetLinearSolver");
    // A Newton matrix I - gamma J formed at every step. With ARKODE's default reuse (every 20
    // steps) the Newton iteration's convergence test passed on unconverged stages after a step
    // size change: on the linear test problem of tests/solvers/test_integrators.cpp, errors of up
    // to 4.8e-4 at rtol 1e-8; 16 of ARKODE 5.4's 23 DIRK tableaux missed their tolerance there.
    // Formed every step, every tableau's error follows its tolerance.
    check(m, ARKStepSetLSetupFrequency(m.arkode, 1), "ARKStepSetLSetupFrequency");
  } else {
    m.arkode = required(ERKStepCreate(rhs, 0.0, m.y, m.context), "the ERKStep memory");
    check(m, ERKStepSetUserData(m.arkode, &m), "ERKStepSetUserData");
    check(m, ERKStepSetErrHandlerFn(m.arkode, keepMessage, &m), "ERKStepSetErrHandlerFn");
    check(m, ERKStepSStolerances(m.arkode, settings.relative_tolerance, settings.absolute_tolerance), "ERKStepSStolerances");
    check(m, ERKStepSetMaxNumSteps(m.arkode, settings.max_steps), "ERKStepSetMaxNumSteps");
    if (settings.order > 0) check(m, ERKStepSetOrder(m.arkode, settings.order), "ERKStepSetOrder");
  }
}

ArkodeIntegrator::~ArkodeIntegrator() = default;

AdvanceStats ArkodeIntegrator::advance(OdeSystem& system, double t, double dt, Eigen::Ref<Eigen::VectorXd> y) {
  Memory& m = *memory_;
  if (y.size() != m.n || system.dimension() != m.n)
    throw std::invalid_argument("ARKODE: integrator of dimension " + std::to_string(m.n) + " given a system of " +
                                std::to_string(system.dimension()));
  m.system = &system;
  m.callback_error = nullptr;
  m.last_message.clear();
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(m.y), m.n) = y;
  if (m.implicit) {
    check(m, ARKStepReInit(m.arkode, nullptr, rhs, t, m.y), "ARKStepReInit");
    if (system.providesJacobian() != m.analytic_jacobian) {
      m.analytic_jacobian = system.providesJacobian();
      check(m, ARKStepSetJacFn(m.arkode, m.analytic_jacobian ? jacobian : nullptr), "ARKStepSetJacFn");
    }
    check(m, ARKStepSetStopTime(m.arkode, t + dt), "ARKStepSetStopTime");
  } else {
    check(m, ERKStepReInit(m.arkode, rhs, t, m.y), "ERKStepReInit");
    check(m, ERKStepSetStopTime(m.arkode, t + dt), "ERKStepSetStopTime");
  }
  const AdvanceStats before = counters(m);

  sunrealtype reached = t;
  const int flag = m.implicit ? ARKStepEvolve(m.arkode, t + dt, m.y, &reached, ARK_NORMAL)
                              : ERKStepEvolve(m.arkode, t + dt, m.y, &reached, ARK_NORMAL);
  if (m.callback_error) std::rethrow_exception(m.callback_error);
  if (flag < 0)
    throw IntegrationError(std::string("ARKODE ") + toString(settings_.method) + " failed between t = " + std::to_string(t) +
                           " and " + std::to_string(t + dt) + ": " + flagName(m.implicit, flag) +
                           (m.last_message.empty() ? std::string() : " - " + m.last_message));
  y = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(m.y), m.n);
  AdvanceStats stats = counters(m);
  stats.steps -= before.steps;
  stats.rhs_evaluations -= before.rhs_evaluations;
  stats.rejected_steps -= before.rejected_steps;
  if (m.implicit) {  // the difference-quotient Jacobians' right-hand sides, this advance's
    long linear_rhs = 0;
    ARKStepGetNumLinRhsEvals(m.arkode, &linear_rhs);
    stats.rhs_evaluations += linear_rhs;
  }
  return stats;
}

}  // namespace rhomp::ode
