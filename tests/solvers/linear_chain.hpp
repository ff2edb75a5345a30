#pragma once
/// @file
/// ChainProblems for the solver tests (EKS, Ipopt): a linear-quadratic one with random data, its
/// minimizer known from the dense normal equations, and a small nonlinear one (a pendulum).

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

#include "problem/chain_problem.hpp"

namespace rhomp::test {

/// A ChainProblem from two functions of the state: a residual r_t(x) of m rows over all n
/// variables (one dense cost term) and a transition f_t(x) with its full Jacobian.
class DenseChain : public problem::ChainProblem {
 public:
  DenseChain(int steps, int n, int m) : T_(steps), n_(n), m_(m) {
    setCostTerms({{"residual", m, 0, n, problem::TermShape::Dense, problem::TermActivation::Quadratic, 0}});
  }
  int steps() const override { return T_; }
  int stateDimension() const override { return n_; }
  int carriedDimension() const override { return carried_; }
  std::unique_ptr<problem::ChainData> createData() const override {
    auto data = std::make_unique<problem::ChainData>();
    initData(*data);
    return data;
  }
  void calcCost(problem::ChainData& d, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    residual(t, x, d.residual, nullptr);
  }
  void calcCostDiff(problem::ChainData& d, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    residual(t, x, d.residual, &d.term_jacobian[0]);
  }
  void calcTransition(problem::ChainData& d, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    transition(t, x, d.next, nullptr);
  }
  void calcTransitionDiff(problem::ChainData& d, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    Eigen::MatrixXd full(n_, n_);
    transition(t, x, d.next, &full);
    d.transition_jacobian = full.topRows(n_ - carried_);  // the carried rows are the identity's
  }
  const Eigen::VectorXd& transitionSqrtPrecision(int t) const override { return L[t]; }
  /// J(states) with a data object of its own.
  double objective(const Eigen::Ref<const Eigen::MatrixXd>& states) const { return calcObjective(*createData(), states); }

  /// r_t(x), and dr/dx into `jacobian` unless it is null.
  virtual void residual(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> r,
                        Eigen::MatrixXd* jacobian) const = 0;
  /// f_t(x), and df/dx into `jacobian` unless it is null.
  virtual void transition(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next,
                          Eigen::MatrixXd* jacobian) const = 0;

  std::vector<Eigen::VectorXd> L;  ///< transition square-root precisions, per t

 protected:
  int T_, n_, m_;
  int carried_ = 0;  ///< the last carried_ states are carried unchanged by the transition
};

/// r_t = C_t x - d_t, f_t(x) = A_t x + b_t with random data; for the hard form x_t[0] >= floor
/// (as the constraint c_t = x_t[0] - floor) and x_t[1] <= ceiling (as a bound), t > 0. With
/// `carried` > 0 the last states are carried: their rows of A_t are the identity's, of b_t zero.
class LinearChain : public DenseChain {
 public:
  LinearChain(int steps, int n, int m, unsigned seed, int carried = 0) : DenseChain(steps, n, m) {
    carried_ = carried;
    std::mt19937 rng(seed);
    std::normal_distribution<double> N(0.0, 1.0);
    auto random = [&](int rows, int cols) { return Eigen::MatrixXd(Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return N(rng); })); };
    for (int t = 0; t < T_; ++t) {
      C.push_back(random(m, n));
      d.push_back(random(m, 1).col(0));
      A.push_back(Eigen::MatrixXd::Identity(n, n) + 0.3 * random(n, n));
      b.push_back(random(n, 1).col(0));
      A.back().bottomRows(carried).setZero();
      A.back().bottomRightCorner(carried, carried).setIdentity();
      b.back().tail(carried).setZero();
      L.push_back((random(n, 1).array().abs() + 0.5).matrix().col(0));
    }
  }
  void residual(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::MatrixXd* J) const override {
    r = C[t] * x - d[t];
    if (J) *J = C[t];
  }
  void transition(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next,
                  Eigen::MatrixXd* J) const override {
    next = A[t] * x + b[t];
    if (J) *J = A[t];
  }
  void stateBounds(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const override {
    ChainProblem::stateBounds(t, lower, upper);
    if (t > 0) upper[1] = ceiling;
  }
  int constraintDimension(int t) const override { return t > 0 ? 1 : 0; }
  void calcConstraints(problem::ChainData&, int, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> values,
                       Eigen::Ref<Eigen::MatrixXd> jacobian) const override {
    values[0] = x[0] - floor;
    jacobian.setZero();
    jacobian(0, 0) = 1.0;
  }

  /// The stacked least squares |M x - c|^2 of J (x = the trajectory, column-major).
  void stacked(Eigen::MatrixXd& M, Eigen::VectorXd& c) const {
    M = Eigen::MatrixXd::Zero(T_ * m_ + (T_ - 1) * n_, T_ * n_);
    c = Eigen::VectorXd::Zero(M.rows());
    int row = 0;
    for (int t = 0; t < T_; ++t, row += m_) {
      M.block(row, t * n_, m_, n_) = C[t];
      c.segment(row, m_) = d[t];
    }
    for (int t = 0; t + 1 < T_; ++t, row += n_) {  // L (x_{t+1} - A x_t - b)
      M.block(row, t * n_, n_, n_) = -(L[t].asDiagonal() * A[t]);
      M.block(row, (t + 1) * n_, n_, n_) = L[t].asDiagonal();
      c.segment(row, n_) = L[t].cwiseProduct(b[t]);
    }
  }
  /// The unconstrained minimizer from the dense normal equations.
  Eigen::MatrixXd denseSolution() const {
    Eigen::MatrixXd M;
    Eigen::VectorXd c;
    stacked(M, c);
    const Eigen::VectorXd x = (M.transpose() * M).ldlt().solve(M.transpose() * c);
    return Eigen::Map<const Eigen::MatrixXd>(x.data(), n_, T_);
  }
  /// The minimizer with the variables in `fixed` (indices into the stacked x) held at `values`:
  /// the KKT system [H E^T; E 0] [x; nu] = [M^T c; values]; `multipliers` gets -nu, the
  /// gradient of J along each fixed variable (>= 0 for an active lower constraint, <= 0 for an
  /// active upper one at a minimum).
  Eigen::MatrixXd equalityConstrainedSolution(const std::vector<int>& fixed, const std::vector<double>& values,
                                              Eigen::VectorXd& multipliers) const {
    Eigen::MatrixXd M;
    Eigen::VectorXd c;
    stacked(M, c);
    const int N = T_ * n_, k = static_cast<int>(fixed.size());
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(N + k, N + k);
    Eigen::VectorXd rhs(N + k);
    K.topLeftCorner(N, N) = M.transpose() * M;
    rhs.head(N) = M.transpose() * c;
    for (int i = 0; i < k; ++i) {
      K(N + i, fixed[i]) = K(fixed[i], N + i) = 1.0;
      rhs[N + i] = values[i];
    }
    const Eigen::VectorXd solution = K.partialPivLu().solve(rhs);
    multipliers = -solution.tail(k);
    return Eigen::Map<const Eigen::MatrixXd>(solution.data(), n_, T_);
  }

  std::vector<Eigen::MatrixXd> C, A;
  std::vector<Eigen::VectorXd> d, b;
  double floor = 0.0, ceiling = 0.0;
};

/// A pendulum swung up, with a nonlinear transition and a nonlinear residual.
class Pendulum : public DenseChain {
 public:
  Pendulum() : DenseChain(6, 3, 4) { L.assign(6, Eigen::Vector3d(10.0, 5.0, 1.0)); }  // angle, velocity, torque
  void residual(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> r, Eigen::MatrixXd* J) const override {
    const double w = t == steps() - 1 ? 30.0 : 0.1, target = t == 0 ? 0.0 : M_PI;  // from hanging to upright
    r << w * (x[0] - target), w * x[1], 0.3 * x[2], std::sin(x[0]) * x[1];
    if (!J) return;
    J->setZero();
    (*J)(0, 0) = w;
    (*J)(1, 1) = w;
    (*J)(2, 2) = 0.3;
    (*J)(3, 0) = std::cos(x[0]) * x[1];
    (*J)(3, 1) = std::sin(x[0]);
  }
  void transition(int, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next, Eigen::MatrixXd* J) const override {
    const double dt = 0.05;
    next << x[0] + dt * x[1], x[1] + dt * (-9.81 * std::sin(x[0]) + x[2]), x[2];
    if (J) *J << 1, dt, 0, -dt * 9.81 * std::cos(x[0]), 1, dt, 0, 0, 1;
  }
};

}  // namespace rhomp::test
