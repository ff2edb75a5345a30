#include "risk/hand_risk.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rhomp::risk {

HandRisk::HandRisk(const HandRiskParams& params)
    : params_(params), tracker_(params.tracker), object_future_(static_cast<std::size_t>(std::max(params.horizon_steps, 0))) {}

double HandRisk::update(const Eigen::Vector3d& sample, const std::vector<Eigen::Isometry3d>& object_pose) {
  receding_speed_ = 0.0;
  if (!params_.hand_present) return 0.0;
  tracker_.step(params_.dt, plausibleHandSample(sample) ? sample : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  if (!tracker_.initialized()) return 0.0;
  tracker_.predictTrajectory(params_.horizon_steps, params_.dt, hand_future_);
  double rho = 0.0;
  double receding = std::numeric_limits<double>::infinity();
  if (last_position_.size() != object_pose.size())
    last_position_.assign(object_pose.size(), Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  for (const int object : params_.protected_objects) {  // eq. 12 against each object's predicted path
    const Eigen::Vector3d position = object_pose[object].translation();
    const Eigen::Vector3d step = last_position_[object].allFinite() ? Eigen::Vector3d(position - last_position_[object]) : Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < object_future_.size(); ++k) object_future_[k] = position + static_cast<double>(k + 1) * step;
    rho = std::max(rho, calcRisk(object_future_, hand_future_, params_.risk));
    const Eigen::Vector3d away = tracker_.position() - position;
    if (away.norm() > 0.0) receding = std::min(receding, away.normalized().dot(tracker_.velocity()));
  }
  receding_speed_ = std::isfinite(receding) ? receding : 0.0;
  for (std::size_t o = 0; o < object_pose.size(); ++o) last_position_[o] = object_pose[o].translation();
  return rho;
}

}  // namespace rhomp::risk
