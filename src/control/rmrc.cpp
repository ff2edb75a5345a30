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
    if (a <= 0.0) continue;
    const Eigen::MatrixXd& J = signals.jacobian[i];
    const int m = motion.mpDimension(static_cast<int>(i));
    // a J^T J over the joints the task depends on (an arm's task: the torso and that arm).
    int columns = 0;
    for (int c = 0; c < J.cols(); ++c)
      if (!J.col(c).isZero(0.0)) data.task_columns[columns++] = c;
    for (int x = 0; x < columns; ++x)
      for (int y = 0; y <= x; ++y)
        data.normal_matrix(data.task_columns[x], data.task_columns[y]) += a * J.col(data.task_columns[x]).dot(J.col(data.task_columns[y]));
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
  data.raw_step = data.solver.solve(data.rhs);

  const Eigen::VectorXd& velocity = robot_.velocityLimits();
  double sum = 0.0;  // sum_j (dq_j / (v_j dt))^8
  for (Eigen::Index j = 0; j < data.raw_step.size(); ++j)
    if (velocity[j] > 0.0) sum += std::pow(data.raw_step[j] / (velocity[j] * dt), 8);
  data.velocity_scale = std::pow(1.0 + sum, -0.125);
  const Eigen::VectorXd& lower = robot_.lowerLimits();
  const Eigen::VectorXd& upper = robot_.upperLimits();
  for (Eigen::Index j = 0; j < data.raw_step.size(); ++j) {
    const double scaled = data.velocity_scale * data.raw_step[j];
    data.room[j] = std::max(scaled >= 0.0 ? upper[j] - kinematics.q[j] : kinematics.q[j] - lower[j], 0.0);
    data.step[j] = data.room[j] > 0.0 ? data.room[j] * std::tanh(scaled / data.room[j]) : 0.0;
  }
}

void Rmrc::applyStep(const Eigen::Ref<const Eigen::VectorXd>& q, const RmrcData& data, Eigen::Ref<Eigen::VectorXd> next) const {
  next = q + data.step;
}

void Rmrc::calcActivationJacobian(const motion::MotionModel& motion, const motion::MotionData& signals,
                                  const Eigen::Ref<const Eigen::VectorXd>& motion_state, double dt, RmrcData& data,
                                  Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  const Eigen::VectorXd& velocity = robot_.velocityLimits();
  // d scaled / d raw = s I + raw (ds/draw)^T, ds/draw_j = -s^9 raw_j^7 / (v_j dt)^8.
  const double s = data.velocity_scale, s9 = std::pow(s, 9);
  Eigen::VectorXd& scale_gradient = data.task_error;  // scratch of size dof
  for (Eigen::Index j = 0; j < data.raw_step.size(); ++j)
    scale_gradient[j] = velocity[j] > 0.0 ? -s9 * std::pow(data.raw_step[j], 7) / std::pow(velocity[j] * dt, 8) : 0.0;
  for (std::size_t i = 0; i < motion.mps().size(); ++i) {
    auto column = jacobian.col(static_cast<Eigen::Index>(i));
    const double a = signals.mp_activation[i];
    if (a >= 1.0) {
      column.setZero();
      continue;
    }
    const Eigen::MatrixXd& J = signals.jacobian[i];
    const int m = motion.mpDimension(static_cast<int>(i));
    const Eigen::VectorXd residual = motion_state.segment(motion.mpStateOffset(static_cast<int>(i)), m) - signals.offset[i] - J * data.raw_step;
    column = data.solver.solve(J.transpose() * residual);  // d raw / d a_i
    column = s * column + data.raw_step * scale_gradient.dot(column);
    for (Eigen::Index j = 0; j < column.size(); ++j)
      if (data.room[j] > 0.0) {
        const double th = std::tanh(s * data.raw_step[j] / data.room[j]);
        column[j] *= 1.0 - th * th;
      } else {
        column[j] = 0.0;
      }
  }
}

}  // namespace rhomp::control
