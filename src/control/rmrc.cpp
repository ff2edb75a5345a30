#include "control/rmrc.hpp"

#include <cmath>

#include "common/input_error.hpp"

namespace rhomp::control {

void RmrcParams::validate() const {
  if (!(lambda > 0.0) || !(alpha >= 0.0) || !(collision_weight >= 0.0) || !(joint_limit_weight >= 0.0))
    throw InputError("RMRC: lambda must be positive, alpha and the cost weights non-negative (got lambda " +
                     std::to_string(lambda) + ", alpha " + std::to_string(alpha) + ")");
}

Rmrc::Rmrc(const robot::RobotModel& robot, const robot::CollisionModel& collision, const RmrcParams& params,
           const robot::CollisionCostParams& collision_params, const robot::JointLimitCostParams& limit_params)
    : robot_(robot), collision_(collision), params_(params), collision_params_(collision_params), joint_limits_(robot, limit_params) {
  params_.validate();
  collision_params_.validate();
}

void Rmrc::calcStep(const motion::MotionModel& motion, const motion::MotionData& signals,
                    const Eigen::Ref<const Eigen::VectorXd>& motion_state, const robot::KinematicsData& kinematics,
                    robot::CollisionData& collision_data, double dt, RmrcData& data) const {
  data.normal_matrix.setZero();
  data.rhs.setZero();
  for (std::size_t i = 0; i < motion.mps().size(); ++i) {
    const double a = signals.mp_activation[i];
    if (a < 1e-6) continue;
    const Eigen::MatrixXd& J = signals.jacobian[i];
    const int m = motion.mpDimension(static_cast<int>(i));
    data.normal_matrix.noalias() += a * (J.transpose() * J);
    auto de = data.task_error.head(m);
    de = motion_state.segment(motion.mpStateOffset(static_cast<int>(i)), m) - signals.offset[i];
    data.rhs.noalias() += a * (J.transpose() * de);
  }
  data.collision_cost = collision_.calcCostAndGradient(kinematics, collision_data, collision_params_, data.cost_gradient);
  data.joint_limit_cost = joint_limits_.calcWithGradient(kinematics.q, data.limit_gradient);
  data.cost_gradient *= params_.collision_weight;
  data.cost_gradient.noalias() += params_.joint_limit_weight * data.limit_gradient;
  data.normal_matrix.diagonal().array() += params_.lambda;
  data.rhs.noalias() -= (params_.alpha * params_.lambda) * data.cost_gradient;
  data.solver.compute(data.normal_matrix);
  data.step = data.solver.solve(data.rhs);

  data.velocity_scale = 1.0;
  const Eigen::VectorXd& limits = robot_.velocityLimits();
  for (Eigen::Index j = 0; j < data.step.size(); ++j)
    if (limits[j] > 0.0 && std::abs(data.step[j]) > limits[j] * dt)
      data.velocity_scale = std::min(data.velocity_scale, limits[j] * dt / std::abs(data.step[j]));
  data.step *= data.velocity_scale;
}

void Rmrc::applyStep(const Eigen::Ref<const Eigen::VectorXd>& q, const RmrcData& data, Eigen::Ref<Eigen::VectorXd> next) const {
  next = (q + data.step).cwiseMax(robot_.lowerLimits()).cwiseMin(robot_.upperLimits());
}

}  // namespace rhomp::control
