#include "eks/extended_kalman_smoother.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>

namespace rhomp::eks {

Eigen::MatrixXd ExtendedKalmanSmoother::calcStep(const problem::ChainProblem& problem,
                                                 const Eigen::Ref<const Eigen::MatrixXd>& states, double damping,
                                                 double* predicted_decrease, LinearizationCache* cache) {
  const int T = problem.steps(), n = problem.stateDimension();
  // Blocks of H: diagonal D_t, upper B_t = H(t, t+1); gradient g_t.
  std::vector<Eigen::MatrixXd> D(T, Eigen::MatrixXd::Zero(n, n)), B(std::max(T - 1, 0), Eigen::MatrixXd::Zero(n, n));
  std::vector<Eigen::VectorXd> g(T, Eigen::VectorXd::Zero(n));
  Eigen::VectorXd next(n);
  Eigen::MatrixXd A(n, n);
  int max_rows = 0;
  for (int t = 0; t < T; ++t) max_rows = std::max(max_rows, problem.residualDimension(t));
  Eigen::VectorXd r(max_rows), r_rows(max_rows);
  Eigen::MatrixXd J(max_rows, n), J_rows(max_rows, n);
  for (int t = 0; t < T; ++t) {
    const int m = problem.residualDimension(t);
    problem.calcResidual(t, states.col(t), r.head(m), J.topRows(m));
    // J^T J and J^T r over the rows that depend on x_t (most collision and joint-limit rows are
    // zero away from contact and limits); the lower triangle of D_t is what the factorization reads.
    int rows = 0;
    for (int i = 0; i < m; ++i)
      if (!J.row(i).isZero(0.0)) {
        J_rows.row(rows) = J.row(i);
        r_rows[rows++] = r[i];
      }
    D[t].selfadjointView<Eigen::Lower>().rankUpdate(J_rows.topRows(rows).transpose());
    g[t].noalias() += J_rows.topRows(rows).transpose() * r_rows.head(rows);
    if (t + 1 == T) continue;
    // e = x_{t+1} - f(x_t): de/dx_t = -A, de/dx_{t+1} = I, weighted by L^2.
    if (!cache) {
      problem.calcTransition(t, states.col(t), next, A);
    } else if (cache->point[t].size() == n && (states.col(t) - cache->point[t]).cwiseAbs().maxCoeff() <= cache->tolerance) {
      problem.calcTransitionValue(t, states.col(t), next);
      A = cache->jacobian[t];
    } else {
      problem.calcTransition(t, states.col(t), next, A);
      cache->jacobian[t] = A;
      cache->point[t] = states.col(t);
      ++cache->evaluations;
    }
    const Eigen::VectorXd w = problem.transitionSqrtPrecision(t).array().square();
    const Eigen::VectorXd e = states.col(t + 1) - next;
    D[t].noalias() += A.transpose() * w.asDiagonal() * A;
    D[t + 1].diagonal() += w;
    B[t].noalias() = -A.transpose() * w.asDiagonal();
    g[t].noalias() -= A.transpose() * w.cwiseProduct(e);
    g[t + 1] += w.cwiseProduct(e);
  }
  // Variables on a face of the domain whose descent direction leaves it are held (delta = 0):
  // the projection would undo their step, and the model would promise a decrease the flat
  // outside cannot give (a projected Gauss-Newton step on the free variables).
  Eigen::VectorXd lower(n), upper(n);
  for (int t = 0; t < T; ++t) {
    problem.stateDomain(t, lower, upper);
    for (int i = 0; i < n; ++i) {
      const double x = states(i, t);
      if (!((x <= lower[i] && g[t][i] > 0.0) || (x >= upper[i] && g[t][i] < 0.0))) continue;
      g[t][i] = 0.0;
      D[t].row(i).setZero();
      D[t].col(i).setZero();
      D[t](i, i) = 1.0;
      if (t > 0) B[t - 1].col(i).setZero();
      if (t + 1 < T) B[t].row(i).setZero();
    }
  }
  // Marquardt's damping mu diag(H) (a floor keeps it positive definite where diag(H) vanishes).
  std::vector<Eigen::VectorXd> scaling(T);
  for (int t = 0; t < T; ++t) {
    scaling[t] = D[t].diagonal().cwiseMax(1e-12);
    D[t].diagonal() += damping * scaling[t];
  }
  // Forward pass (block Cholesky): S_t = D_t - B_{t-1}^T S_{t-1}^-1 B_{t-1}; z_t likewise.
  std::vector<Eigen::LLT<Eigen::MatrixXd>> S(T);
  std::vector<Eigen::VectorXd> z(T);
  for (int t = 0; t < T; ++t) {
    Eigen::MatrixXd St = D[t];
    Eigen::VectorXd zt = -g[t];
    if (t > 0) {
      St.noalias() -= B[t - 1].transpose() * S[t - 1].solve(B[t - 1]);
      zt.noalias() -= B[t - 1].transpose() * S[t - 1].solve(z[t - 1]);
    }
    S[t].compute(St);
    z[t] = zt;
  }
  // Backward pass: delta_t = S_t^-1 (z_t - B_t delta_{t+1}).
  Eigen::MatrixXd delta(n, T);
  for (int t = T - 1; t >= 0; --t) {
    Eigen::VectorXd rhs = z[t];
    if (t + 1 < T) rhs.noalias() -= B[t] * delta.col(t + 1);
    delta.col(t) = S[t].solve(rhs);
  }
  if (predicted_decrease) {
    double decrease = 0.0;
    for (int t = 0; t < T; ++t)
      decrease += 0.5 * (damping * delta.col(t).dot(scaling[t].cwiseProduct(delta.col(t))) - g[t].dot(delta.col(t)));
    *predicted_decrease = decrease;
  }
  return delta;
}

EksResult ExtendedKalmanSmoother::solve(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& initial,
                                        const std::atomic<bool>* interrupt) const {
  EksResult result;
  result.states = initial;
  result.initial_objective = result.objective = problem.calcObjective(initial);
  result.objective_history.push_back(result.objective);
  double damping = settings_.initial_damping, nu = 2.0;
  Eigen::VectorXd lower(problem.stateDimension()), upper(problem.stateDimension());
  LinearizationCache cache;
  cache.tolerance = settings_.relinearization_tolerance;
  cache.jacobian.resize(problem.steps());
  cache.point.resize(problem.steps());
  for (int sweep = 0; sweep < settings_.max_sweeps; ++sweep) {
    if (interrupt && interrupt->load()) {
      result.interrupted = true;
      break;
    }
    double predicted = 0.0;
    const Eigen::MatrixXd delta = calcStep(problem, result.states, damping, &predicted, &cache);
    ++result.sweeps;
    Eigen::MatrixXd candidate = result.states + delta;
    for (int t = 0; t < problem.steps(); ++t) {  // x_t in the problem's domain (activations in [0, 1])
      problem.stateDomain(t, lower, upper);
      candidate.col(t) = candidate.col(t).cwiseMax(lower).cwiseMin(upper);
    }
    const double objective = problem.calcObjective(candidate);
    const double decrease = result.objective - objective;
    if (std::isfinite(objective) && decrease >= 0.0) {  // accept
      const double gain_ratio = predicted > 0.0 ? decrease / predicted : 1.0;
      result.states = candidate;
      result.objective = objective;
      result.objective_history.push_back(objective);
      ++result.accepted;
      damping *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * gain_ratio - 1.0, 3));
      nu = 2.0;
      if (delta.cwiseAbs().maxCoeff() < settings_.step_tolerance ||
          decrease <= settings_.relative_decrease_tolerance * std::max(1.0, std::abs(objective))) {
        result.converged = true;
        break;
      }
    } else {  // reject: the linearization promised too much
      damping = std::max(damping, 1e-9) * nu;
      nu *= 2.0;
    }
  }
  result.final_damping = damping;
  result.transition_linearizations = cache.evaluations;
  return result;
}

Eigen::MatrixXd ExtendedKalmanSmoother::shifted(const Eigen::Ref<const Eigen::MatrixXd>& states, int steps) {
  const int T = static_cast<int>(states.cols());
  Eigen::MatrixXd result(states.rows(), T);
  for (int t = 0; t < T; ++t) result.col(t) = states.col(std::min(t + steps, T - 1));
  return result;
}

}  // namespace rhomp::eks
