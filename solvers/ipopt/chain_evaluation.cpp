#include "ipopt/chain_evaluation.hpp"

#include <algorithm>
#include <cmath>

#include "common/input_error.hpp"

namespace rhomp::ipopt {

ChainEvaluation::ChainEvaluation(const problem::ChainProblem& problem, int threads)
    : problem_(problem), n_(problem.stateDimension()), T_(problem.steps()), pool_(threads), lower_(n_), upper_(n_) {
  if (n_ <= 0 || T_ <= 0)
    throw InputError("chain problem: needs at least one state of positive dimension (got n = " + std::to_string(n_) +
                     ", T = " + std::to_string(T_) + ")");
  for (int w = 0; w < pool_.threads(); ++w) data_.push_back(problem.createData());
  cost_.assign(T_, 0.0);
  constraint_offset_.push_back(0);
  for (int t = 0; t < T_; ++t) {
    const int c = problem.constraintDimension(t);
    if (c < 0) throw InputError("chain problem: negative constraint dimension at t = " + std::to_string(t));
    cost_gradient_.emplace_back(n_);
    cost_hessian_.emplace_back(n_, n_);
    constraint_jacobian_.emplace_back(c, n_);
    constraint_offset_.push_back(constraint_offset_.back() + c);
    if (t + 1 < T_) {
      transition_error_.emplace_back(n_);
      transition_jacobian_.emplace_back(n_, n_);
      weight_.push_back(problem.transitionSqrtPrecision(t).array().square().matrix());
      if (weight_.back().size() != n_)
        throw InputError("chain problem: transitionSqrtPrecision(" + std::to_string(t) + ") has size " +
                         std::to_string(weight_.back().size()) + ", expected " + std::to_string(n_));
    }
  }
  constraint_values_.resize(constraint_offset_.back());
}

void ChainEvaluation::evaluateSteps(const Eigen::Ref<const Eigen::MatrixXd>& states, bool derivatives) {
  has_curvature_ = false;
  pool_.run(T_, [&](int worker, int t) {
    problem::ChainData& d = *data_[worker];
    const auto x = states.col(t);
    if (derivatives) {
      problem_.calcCostDiff(d, t, x);
      cost_gradient_[t].setZero();
      cost_hessian_[t].setZero();
      problem_.addCostGaussNewton(d, cost_gradient_[t], cost_hessian_[t]);
    } else {
      problem_.calcCost(d, t, x);
    }
    cost_[t] = problem_.costValue(d);
    if (t + 1 == T_) return;
    if (derivatives) {
      problem_.calcTransitionDiff(d, t, x);
      problem_.fullTransitionJacobian(d, transition_jacobian_[t]);
    } else {
      problem_.calcTransition(d, t, x);
    }
    transition_error_[t] = states.col(t + 1) - d.next;
  });
}

void ChainEvaluation::evaluateValues(const Eigen::Ref<const Eigen::MatrixXd>& states) { evaluateSteps(states, false); }
void ChainEvaluation::evaluate(const Eigen::Ref<const Eigen::MatrixXd>& states) { evaluateSteps(states, true); }

void ChainEvaluation::stepGradient(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                   const Eigen::VectorXd& v, Eigen::Ref<Eigen::VectorXd> gradient, Eigen::MatrixXd& hessian,
                                   Eigen::MatrixXd& jacobian) const {
  problem_.calcCostDiff(data, t, x);
  gradient.setZero();
  hessian.setZero();
  problem_.addCostGaussNewton(data, gradient, hessian);
  if (t + 1 == T_) return;
  problem_.calcTransitionDiff(data, t, x);
  problem_.fullTransitionJacobian(data, jacobian);
  gradient.noalias() -= jacobian.transpose() * v;
}

void ChainEvaluation::evaluateCurvature(const Eigen::Ref<const Eigen::MatrixXd>& states, bool convexify) {
  if (curvature_.empty()) {
    curvature_.assign(T_, Eigen::MatrixXd(n_, n_));
    curvature_scratch_.resize(pool_.threads());
    for (CurvatureScratch& s : curvature_scratch_) {
      for (Eigen::VectorXd* vector : {&s.x, &s.v, &s.base, &s.lower, &s.upper}) vector->resize(n_);
      s.hessian.resize(n_, n_);
      s.jacobian.resize(n_, n_);
      s.columns.resize(n_, n_);
      // Sized by one decomposition: the size constructor leaves the status uninitialized, and
      // assigning it from there reads that (undefined behaviour, found by UBSan).
      s.eigen.compute(Eigen::MatrixXd::Identity(n_, n_));
    }
  }
  pool_.run(T_, [&](int worker, int t) {
    CurvatureScratch& s = curvature_scratch_[worker];
    problem::ChainData& d = *data_[worker];
    s.x = states.col(t);
    if (t + 1 < T_) s.v = weight_[t].cwiseProduct(transition_error_[t]);
    else s.v.setZero();
    problem_.stateDomain(t, s.lower, s.upper);
    stepGradient(d, t, s.x, s.v, s.base, s.hessian, s.jacobian);
    for (int j = 0; j < n_; ++j) {
      const double x_j = s.x[j];
      double h = 1e-7 * std::max(1.0, std::abs(x_j));  // ~ sqrt(machine epsilon): forward differences
      if (x_j + h > s.upper[j]) h = -h;                // stay in the domain (f is flat beyond it)
      s.x[j] = x_j + h;
      stepGradient(d, t, s.x, s.v, s.columns.col(j), s.hessian, s.jacobian);
      s.columns.col(j) = (s.columns.col(j) - s.base) / h;
      s.x[j] = x_j;
    }
    curvature_[t] = 0.5 * (s.columns + s.columns.transpose());
    if (convexify) {  // D_t = J_t^T J_t + S_t  ->  J_t^T J_t + S_t^+ (S_t's negative eigenvalues set to 0)
      s.hessian = cost_hessian_[t].selfadjointView<Eigen::Lower>();
      s.columns = curvature_[t] - s.hessian;
      s.eigen.compute(s.columns);
      curvature_[t] = s.hessian;
      curvature_[t].noalias() += s.eigen.eigenvectors() * s.eigen.eigenvalues().cwiseMax(0.0).asDiagonal() * s.eigen.eigenvectors().transpose();
    }
  });
  has_curvature_ = true;
}

void ChainEvaluation::evaluateConstraints(const Eigen::Ref<const Eigen::MatrixXd>& states) {
  pool_.run(T_, [&](int worker, int t) {
    const int c = constraint_offset_[t + 1] - constraint_offset_[t];
    if (c > 0)
      problem_.calcConstraints(*data_[worker], t, states.col(t), constraint_values_.segment(constraint_offset_[t], c),
                               constraint_jacobian_[t]);
  });
}

double ChainEvaluation::objective() const {
  double cost = 0.0;
  for (int t = 0; t < T_; ++t) {
    cost += cost_[t];
    if (t + 1 < T_) cost += 0.5 * transition_error_[t].dot(weight_[t].cwiseProduct(transition_error_[t]));
  }
  return cost;
}

void ChainEvaluation::gradient(Eigen::Ref<Eigen::MatrixXd> gradient) const {
  for (int t = 0; t < T_; ++t) {
    auto g = gradient.col(t);
    g = cost_gradient_[t];
    if (t + 1 < T_) g.noalias() -= transition_jacobian_[t].transpose() * weight_[t].cwiseProduct(transition_error_[t]);
    if (t > 0) g += weight_[t - 1].cwiseProduct(transition_error_[t - 1]);
  }
}

void ChainEvaluation::hessianDiagonalBlock(int t, Eigen::Ref<Eigen::MatrixXd> block) const {
  if (has_curvature_) block = curvature_[t];
  else block = cost_hessian_[t].selfadjointView<Eigen::Lower>();
  if (t + 1 < T_) block.noalias() += transition_jacobian_[t].transpose() * weight_[t].asDiagonal() * transition_jacobian_[t];
  if (t > 0) block.diagonal() += weight_[t - 1];
}

void ChainEvaluation::hessianSubdiagonalBlock(int t, Eigen::Ref<Eigen::MatrixXd> block) const {
  block.noalias() = -(weight_[t].asDiagonal() * transition_jacobian_[t]);
}

double ChainEvaluation::maxViolation(const Eigen::Ref<const Eigen::MatrixXd>& states) {
  evaluateConstraints(states);
  double worst = 0.0;
  for (int t = 0; t < T_; ++t) {
    problem_.stateBounds(t, lower_, upper_);
    worst = std::max({worst, (lower_ - states.col(t)).maxCoeff(), (states.col(t) - upper_).maxCoeff()});
    problem_.stateDomain(t, lower_, upper_);
    worst = std::max({worst, (lower_ - states.col(t)).maxCoeff(), (states.col(t) - upper_).maxCoeff()});
  }
  if (constraintCount() > 0) worst = std::max(worst, -constraint_values_.minCoeff());
  return worst;
}

}  // namespace rhomp::ipopt
