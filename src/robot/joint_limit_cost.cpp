#include "robot/joint_limit_cost.hpp"

#include <cmath>
#include <string>

#include "common/input_error.hpp"

namespace rhomp::robot {

JointLimitCost::JointLimitCost(const RobotModel& robot, const JointLimitCostParams& params)
    : params_(params), lower_(robot.lowerLimits()), upper_(robot.upperLimits()) {
  if (!(params.margin_fraction > 0.0 && params.margin_fraction <= 0.5))
    throw InputError("joint-limit cost: margin fraction must be in (0, 0.5], got " + std::to_string(params.margin_fraction));
  if (!(params.weight >= 0.0))
    throw InputError("joint-limit cost: weight must be non-negative, got " + std::to_string(params.weight));
  const int n = robot.dof();
  active_.resize(n);
  range_.resize(n);
  middle_.resize(n);
  margin_.resize(n);
  for (int i = 0; i < n; ++i) {
    active_[i] = std::isfinite(lower_[i]) && std::isfinite(upper_[i]) && upper_[i] > lower_[i];
    range_[i] = active_[i] ? upper_[i] - lower_[i] : 1.0;
    middle_[i] = active_[i] ? 0.5 * (lower_[i] + upper_[i]) : 0.0;
    margin_[i] = params.margin_fraction * range_[i];
  }
}

double JointLimitCost::normalized(Eigen::Index i, double q, double& du_dq) const {
  du_dq = 0.0;
  if (!active_[i]) return 0.0;
  if (params_.shape == JointLimitCostParams::Shape::Centered) {
    du_dq = 1.0 / range_[i];
    return (q - middle_[i]) / range_[i];
  }
  if (q > upper_[i] - margin_[i]) {
    du_dq = 1.0 / margin_[i];
    return (q - (upper_[i] - margin_[i])) / margin_[i];
  }
  if (q < lower_[i] + margin_[i]) {
    du_dq = -1.0 / margin_[i];
    return (lower_[i] + margin_[i] - q) / margin_[i];
  }
  return 0.0;
}

double JointLimitCost::calc(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  const bool border = params_.shape == JointLimitCostParams::Shape::Border;
  double cost = 0.0, du_dq = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double u = normalized(i, q[i], du_dq);
    cost += border ? u * u * u : u * u;  // c_i = w/2 u^3 or w/2 u^2
  }
  return 0.5 * params_.weight * cost;
}

double JointLimitCost::calcWithGradient(const Eigen::Ref<const Eigen::VectorXd>& q,
                                        Eigen::Ref<Eigen::VectorXd> gradient) const {
  const bool border = params_.shape == JointLimitCostParams::Shape::Border;
  const double w = params_.weight;
  double cost = 0.0, du_dq = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double u = normalized(i, q[i], du_dq);
    cost += border ? u * u * u : u * u;
    gradient[i] = border ? 1.5 * w * u * u * du_dq : w * u * du_dq;
  }
  return 0.5 * w * cost;
}

double JointLimitCost::calcWithGradientAndHessian(const Eigen::Ref<const Eigen::VectorXd>& q,
                                                  Eigen::Ref<Eigen::VectorXd> gradient,
                                                  Eigen::Ref<Eigen::VectorXd> hessian_diagonal) const {
  const bool border = params_.shape == JointLimitCostParams::Shape::Border;
  const double w = params_.weight;
  double cost = 0.0, du_dq = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double u = normalized(i, q[i], du_dq);
    cost += border ? u * u * u : u * u;
    gradient[i] = border ? 1.5 * w * u * u * du_dq : w * u * du_dq;
    hessian_diagonal[i] = border ? 3.0 * w * u * du_dq * du_dq : w * du_dq * du_dq;
  }
  return 0.5 * w * cost;
}

void JointLimitCost::calcResiduals(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> residual,
                                   Eigen::Ref<Eigen::VectorXd> derivative) const {
  const bool border = params_.shape == JointLimitCostParams::Shape::Border;
  const double root_weight = std::sqrt(params_.weight);
  double du_dq = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double u = normalized(i, q[i], du_dq);
    const double root_u = border ? std::sqrt(u) : 0.0;  // Border: u >= 0
    residual[i] = border ? root_weight * u * root_u : root_weight * u;
    derivative[i] = border ? 1.5 * root_weight * root_u * du_dq : root_weight * du_dq;
  }
}

}  // namespace rhomp::robot
