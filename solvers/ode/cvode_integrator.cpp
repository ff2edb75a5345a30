/// @file
/// CVODE BDF (Newton with a dense direct solver) and Adams (fixed-point iteration), SUNDIALS 6.

#include "ode/cvode_integrator.hpp"

#include <cstdlib>
#include <exception>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

namespace rhomp::ode {

struct CvodeIntegrator::Memory {
  SUNContext context = nullptr;
  void* cvode = nullptr;
  N_Vector y = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  SUNNonlinearSolver nonlinear_solver = nullptr;
  bool analytic_jacobian = false;
  OdeSystem* system = nullptr;  ///< the system of the running advance
  std::exception_ptr callback_error;
  std::string last_message;     ///< CVODE's own words on the last error
  int n = 0;

  ~Memory() {
    if (cvode) CVodeFree(&cvode);
    if (nonlinear_solver) SUNNonlinSolFree(nonlinear_solver);
    if (linear_solver) SUNLinSolFree(linear_solver);
    if (matrix) SUNMatDestroy(matrix);
    if (y) N_VDestroy(y);
    if (context) SUNContext_Free(&context);
  }
};

namespace {

std::string flagName(long flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string result = name ? name : "unknown";
  std::free(name);
  return result + " (" + std::to_string(flag) + ")";
}

void check(int flag, const char* call) {
  if (flag < 0) throw IntegrationError(std::string("CVODE: ") + call + " failed: " + flagName(flag));
}

int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto& m = *static_cast<CvodeIntegrator::Memory*>(user_data);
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
  auto& m = *static_cast<CvodeIntegrator::Memory*>(user_data);
  try {  // SUNDenseMatrix is column major, like Eigen's default
    m.system->calcJacobian(t, Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(y), m.n),
                           Eigen::Map<Eigen::MatrixXd>(SUNDenseMatrix_Data(J), m.n, m.n));
  } catch (...) {
    m.callback_error = std::current_exception();
    return -1;
  }
  return 0;
}

/// CVODE's messages go into the exception instead of stderr.
void keepMessage(int, const char* module, const char* function, char* message, void* user_data) {
  static_cast<CvodeIntegrator::Memory*>(user_data)->last_message =
      std::string(module ? module : "CVODE") + "/" + (function ? function : "?") + ": " + (message ? message : "");
}

template <typename T>
T* required(T* object, const char* what) {
  if (!object) throw IntegrationError(std::string("CVODE: could not create ") + what);
  return object;
}

}  // namespace

CvodeIntegrator::CvodeIntegrator(const IntegratorSettings& settings, int dimension)
    : Integrator(settings, dimension), memory_(std::make_unique<Memory>()) {
  Memory& m = *memory_;
  m.n = dimension;
  check(SUNContext_Create(nullptr, &m.context), "SUNContext_Create");
  m.y = required(N_VNew_Serial(dimension, m.context), "the state vector");
  N_VConst(0.0, m.y);
  const bool bdf = settings.method == Method::CvodeBdf;
  m.cvode = required(CVodeCreate(bdf ? CV_BDF : CV_ADAMS, m.context), "the CVODE memory");
  check(CVodeInit(m.cvode, rhs, 0.0, m.y), "CVodeInit");
  check(CVodeSetUserData(m.cvode, &m), "CVodeSetUserData");
  check(CVodeSetErrHandlerFn(m.cvode, keepMessage, &m), "CVodeSetErrHandlerFn");
  check(CVodeSStolerances(m.cvode, settings.relative_tolerance, settings.absolute_tolerance), "CVodeSStolerances");
  check(CVodeSetMaxNumSteps(m.cvode, settings.max_steps), "CVodeSetMaxNumSteps");
  if (bdf) {
    m.matrix = required(SUNDenseMatrix(dimension, dimension, m.context), "the dense matrix");
    m.linear_solver = required(SUNLinSol_Dense(m.y, m.matrix, m.context), "the dense linear solver");
    check(CVodeSetLinearSolver(m.cvode, m.linear_solver, m.matrix), "CVodeSetLinearSolver");
  } else {
    m.nonlinear_solver = required(SUNNonlinSol_FixedPoint(m.y, 0, m.context), "the fixed-point solver");
    check(CVodeSetNonlinearSolver(m.cvode, m.nonlinear_solver), "CVodeSetNonlinearSolver");
  }
}

CvodeIntegrator::~CvodeIntegrator() = default;

AdvanceStats CvodeIntegrator::advance(OdeSystem& system, double t, double dt, Eigen::Ref<Eigen::VectorXd> y) {
  Memory& m = *memory_;
  if (y.size() != m.n || system.dimension() != m.n)
    throw std::invalid_argument("CVODE: integrator of dimension " + std::to_string(m.n) + " given a system of " +
                                std::to_string(system.dimension()));
  m.system = &system;
  m.callback_error = nullptr;
  m.last_message.clear();
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(m.y), m.n) = y;
  check(CVodeReInit(m.cvode, t, m.y), "CVodeReInit");
  if (settings_.method == Method::CvodeBdf && system.providesJacobian() != m.analytic_jacobian) {
    m.analytic_jacobian = system.providesJacobian();
    check(CVodeSetJacFn(m.cvode, m.analytic_jacobian ? jacobian : nullptr), "CVodeSetJacFn");
  }
  check(CVodeSetStopTime(m.cvode, t + dt), "CVodeSetStopTime");

  sunrealtype reached = t;
  const int flag = CVode(m.cvode, t + dt, m.y, &reached, CV_NORMAL);
  if (m.callback_error) std::rethrow_exception(m.callback_error);
  if (flag < 0)
    throw IntegrationError(std::string("CVODE ") + toString(settings_.method) + " failed between t = " +
                           std::to_string(t) + " and " + std::to_string(t + dt) + ": " + flagName(flag) +
                           (m.last_message.empty() ? std::string() : " - " + m.last_message));
  y = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(m.y), m.n);

  // CVodeReInit restarts CVODE's counters and the first CVode call after it the linear solver's:
  // the counters read now are this advance's.
  AdvanceStats stats;
  long jacobians = 0, linear_rhs = 0;
  CVodeGetNumSteps(m.cvode, &stats.steps);
  CVodeGetNumRhsEvals(m.cvode, &stats.rhs_evaluations);
  if (m.linear_solver) {
    CVodeGetNumJacEvals(m.cvode, &jacobians);
    CVodeGetNumLinRhsEvals(m.cvode, &linear_rhs);
  }
  stats.rhs_evaluations += linear_rhs;
  stats.jacobian_evaluations = jacobians;
  CVodeGetNumErrTestFails(m.cvode, &stats.rejected_steps);
  if (m.linear_solver) CVodeGetNumLinSolvSetups(m.cvode, &stats.linear_solver_setups);
  return stats;
}

}  // namespace rhomp::ode
