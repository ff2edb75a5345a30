#include "problem/chain_problem.hpp"

#include <limits>

namespace rhomp::problem {

void ChainProblem::stateBounds(int, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  lower.setConstant(-std::numeric_limits<double>::infinity());
  upper.setConstant(std::numeric_limits<double>::infinity());
}

void ChainProblem::stateDomain(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  ChainProblem::stateBounds(t, lower, upper);  // unbounded
}

void ChainProblem::calcTransitionValue(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next) const {
  Eigen::MatrixXd unused(stateDimension(), stateDimension());
  calcTransition(t, x, next, unused);
}

double ChainProblem::calcObjective(const Eigen::Ref<const Eigen::MatrixXd>& states) const {
  const int n = stateDimension();
  double cost = 0.0;
  Eigen::VectorXd next(n);
  for (int t = 0; t < steps(); ++t) {
    Eigen::VectorXd residual(residualDimension(t));
    Eigen::MatrixXd unused(residualDimension(t), n);
    calcResidual(t, states.col(t), residual, unused);
    cost += 0.5 * residual.squaredNorm();
    if (t + 1 < steps()) {
      calcTransitionValue(t, states.col(t), next);
      cost += 0.5 * transitionSqrtPrecision(t).cwiseProduct(states.col(t + 1) - next).squaredNorm();
    }
  }
  return cost;
}

}  // namespace rhomp::problem
