#include "problem/chain_problem.hpp"

#include <limits>

namespace rhomp::problem {

void ChainProblem::stateBounds(int, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  lower.setConstant(-std::numeric_limits<double>::infinity());
  upper.setConstant(std::numeric_limits<double>::infinity());
}

double ChainProblem::calcObjective(const Eigen::Ref<const Eigen::MatrixXd>& states) const {
  const int n = stateDimension();
  double cost = 0.0;
  Eigen::VectorXd next(n);
  Eigen::MatrixXd unused_transition(n, n);
  for (int t = 0; t < steps(); ++t) {
    Eigen::VectorXd residual(residualDimension(t));
    Eigen::MatrixXd unused(residualDimension(t), n);
    calcResidual(t, states.col(t), residual, unused);
    cost += 0.5 * residual.squaredNorm();
    if (t + 1 < steps()) {
      calcTransition(t, states.col(t), next, unused_transition);
      cost += 0.5 * transitionSqrtPrecision(t).cwiseProduct(states.col(t + 1) - next).squaredNorm();
    }
  }
  return cost;
}

}  // namespace rhomp::problem
