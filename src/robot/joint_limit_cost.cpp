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

double JointLimitCost::scaledDeviation(Eigen::Index i, double q, double& scale) const {
  scale = 0.0;
  if (!active_[i]) return 0.0;
  if (params_.shape == JointLimitCostParams::Shape::Centered) {
    scale = range_[i];
    return (q - middle_[i]) / range_[i];
  }
  if (q > upper_[i] - margin_[i]) {
    scale = margin_[i];
    return (q - (upper_[i] - margin_[i])) / margin_[i];
  }
  if (q < lower_[i] + margin_[i]) {
    scale = margin_[i];
    return (q - (lower_[i] + margin_[i])) / margin_[i];
  }
  return 0.0;
}

double JointLimitCost::calc(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  double cost = 0.0, scale = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double scaled = scaledDeviation(i, q[i], scale);
    cost += scaled * scaled;
  }
  return 0.5 * params_.weight * cost;
}

double JointLimitCost::calcWithGradient(const Eigen::Ref<const Eigen::VectorXd>& q,
                                        Eigen::Ref<Eigen::VectorXd> gradient) const {
  double cost = 0.0, scale = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double scaled = scaledDeviation(i, q[i], scale);
    cost += scaled * scaled;
    gradient[i] = scale > 0.0 ? params_.weight * scaled / scale : 0.0;
  }
  return 0.5 * params_.weight * cost;
}

void JointLimitCost::calcResiduals(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> residual,
                                   Eigen::Ref<Eigen::VectorXd> derivative) const {
  const double root_weight = std::sqrt(params_.weight);
  double scale = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    residual[i] = root_weight * scaledDeviation(i, q[i], scale);
    derivative[i] = scale > 0.0 ? root_weight / scale : 0.0;
  }
}

}  // namespace rhomp::robot
