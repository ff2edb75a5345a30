#include "ipopt/chain_evaluation.hpp"

#include <algorithm>

#include "common/input_error.hpp"

namespace rhomp::ipopt {

ChainEvaluation::ChainEvaluation(const problem::ChainProblem& problem)
    : problem_(problem), n_(problem.stateDimension()), T_(problem.steps()), next_(n_), lower_(n_), upper_(n_) {
  if (n_ <= 0 || T_ <= 0)
    throw InputError("chain problem: needs at least one state of positive dimension (got n = " + std::to_string(n_) +
                     ", T = " + std::to_string(T_) + ")");
  constraint_offset_.push_back(0);
  for (int t = 0; t < T_; ++t) {
    const int m = problem.residualDimension(t), c = problem.constraintDimension(t);
    if (m < 0 || c < 0)
      throw InputError("chain problem: negative residual or constraint dimension at t = " + std::to_string(t));
    residual_.emplace_back(m);
    residual_jacobian_.emplace_back(m, n_);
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

void ChainEvaluation::evaluate(const Eigen::Ref<const Eigen::MatrixXd>& states) {
  for (int t = 0; t < T_; ++t) {
    problem_.calcResidual(t, states.col(t), residual_[t], residual_jacobian_[t]);
    if (t + 1 == T_) continue;
    problem_.calcTransition(t, states.col(t), next_, transition_jacobian_[t]);
    transition_error_[t] = states.col(t + 1) - next_;
  }
}

void ChainEvaluation::evaluateConstraints(const Eigen::Ref<const Eigen::MatrixXd>& states) {
  for (int t = 0; t < T_; ++t) {
    const int c = constraint_offset_[t + 1] - constraint_offset_[t];
    if (c > 0) problem_.calcConstraints(t, states.col(t), constraint_values_.segment(constraint_offset_[t], c), constraint_jacobian_[t]);
  }
}

double ChainEvaluation::objective() const {
  double cost = 0.0;
  for (int t = 0; t < T_; ++t) {
    cost += 0.5 * residual_[t].squaredNorm();
    if (t + 1 < T_) cost += 0.5 * transition_error_[t].dot(weight_[t].cwiseProduct(transition_error_[t]));
  }
  return cost;
}

void ChainEvaluation::gradient(Eigen::Ref<Eigen::MatrixXd> gradient) const {
  for (int t = 0; t < T_; ++t) {
    auto g = gradient.col(t);
    g.noalias() = residual_jacobian_[t].transpose() * residual_[t];
    if (t + 1 < T_) g.noalias() -= transition_jacobian_[t].transpose() * weight_[t].cwiseProduct(transition_error_[t]);
    if (t > 0) g += weight_[t - 1].cwiseProduct(transition_error_[t - 1]);
  }
}

void ChainEvaluation::hessianDiagonalBlock(int t, Eigen::Ref<Eigen::MatrixXd> block) const {
  block.noalias() = residual_jacobian_[t].transpose() * residual_jacobian_[t];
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
