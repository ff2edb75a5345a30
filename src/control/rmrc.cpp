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
                    robot::CollisionData& collision_data, double dt, RmrcData& data, bool distances_ready) const {
  data.normal_matrix.setZero();
  data.rhs.setZero();
  for (std::size_t i = 0; i < motion.mps().size(); ++i) {
    const double a = signals.mp_activation[i];
    if (a <= 0.0) continue;
    const Eigen::MatrixXd& J = signals.jacobian[i];
    const int m = motion.mpDimension(static_cast<int>(i));
    // J^T W_x J of eq. 3 (W_x = diag(a)) over the joints the task depends on (an arm's task: the torso and that arm).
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
  data.collision_cost = distances_ready
                            ? collision_.calcCostAndGradientAtDistances(kinematics, collision_data, collision_params_, data.cost_gradient)
                            : collision_.calcCostAndGradient(kinematics, collision_data, collision_params_, data.cost_gradient);
  data.joint_limit_cost = joint_limits_.calcWithGradient(kinematics.q, data.limit_gradient);
  data.cost_gradient *= params_.collision_weight;
  data.cost_gradient.noalias() += params_.joint_limit_weight * data.limit_gradient;
  // eq. 2-3: (J^T W_x J + diag(lambda)) dq = J^T W_x de - alpha lambda dH/dq^T (the null-space
  // projection of the damped least squares: I - J^# J = (J^T W_x J + diag(lambda))^-1 diag(lambda))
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
    if (std::isinf(data.room[j]))  // a continuous joint: no position limit
      data.step[j] = scaled;
    else
      data.step[j] = data.room[j] > 0.0 ? data.room[j] * std::tanh(scaled / data.room[j]) : 0.0;
  }
}

namespace {

/// d s / d raw of the velocity limit s = (1 + sum_j (raw_j / (v_j dt))^8)^(-1/8):
/// -s^9 raw_j^7 / (v_j dt)^8.
void velocityScaleGradient(const Eigen::VectorXd& velocity, double dt, const RmrcData& data, Eigen::VectorXd& gradient) {
  const double s9 = std::pow(data.velocity_scale, 9);
  for (Eigen::Index j = 0; j < data.raw_step.size(); ++j)
    gradient[j] = velocity[j] > 0.0 ? -s9 * std::pow(data.raw_step[j], 7) / std::pow(velocity[j] * dt, 8) : 0.0;
}

/// d step_j / d scaled_j of the position limit step = room tanh(scaled / room): 1 - tanh^2.
double positionLimitSlope(const RmrcData& data, Eigen::Index j) {
  if (std::isinf(data.room[j])) return 1.0;
  if (!(data.room[j] > 0.0)) return 0.0;
  const double th = std::tanh(data.velocity_scale * data.raw_step[j] / data.room[j]);
  return 1.0 - th * th;
}

}  // namespace

void Rmrc::calcConfigurationJacobian(const motion::MotionModel& motion, const motion::TaskContext& context,
                                     const motion::MotionData& signals, const Eigen::Ref<const Eigen::VectorXd>& motion_state,
                                     const robot::KinematicsData& kinematics, robot::CollisionData& collision_data, double dt,
                                     RmrcData& data, Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  // N raw = b with N = sum_i a_i J_i^T J_i + diag(lambda), b = sum_i a_i J_i^T de_i - alpha lambda dH/dq^T,
  // de_i = y_i - e_i(q). Differentiating, with r_i = de_i - J_i raw:
  //   N d raw/dq = sum_i a_i [d(J_i^T r)/dq|_r - J_i^T (J_i + d(J_i raw)/dq|_raw)] - alpha lambda d^2 H/dq^2,
  // and sum_i a_i J_i^T J_i = N - diag(lambda).
  const int dof = robot_.dof();
  Eigen::MatrixXd& M = data.raw_derivative;
  M = data.normal_matrix.selfadjointView<Eigen::Lower>();
  M *= -1.0;
  M.diagonal().array() += params_.lambda;
  for (std::size_t i = 0; i < motion.mps().size(); ++i) {
    const double a = signals.mp_activation[i];
    const motion::TaskMap& task = *motion.mps()[i].task;
    if (a <= 0.0 || task.hasConstantJacobian()) continue;
    const Eigen::MatrixXd& J = signals.jacobian[i];
    const int m = motion.mpDimension(static_cast<int>(i));
    auto r = data.task_error.head(m);
    r = motion_state.segment(motion.mpStateOffset(static_cast<int>(i)), m) - signals.offset[i];
    r.noalias() -= J * data.raw_step;
    auto K = data.task_derivative.topRows(m);
    task.calcSecondOrder(context, const_cast<motion::TaskScratch&>(signals.scratch), r, data.raw_step, data.task_hessian, K);
    M += a * data.task_hessian;
    // M -= a J^T K over the columns where J and K are not zero (the joints that move the task).
    int rows = 0, columns = 0;
    for (int c = 0; c < dof; ++c) {
      if (!J.col(c).isZero(0.0)) data.task_columns[rows++] = c;
      if (!K.col(c).isZero(0.0)) data.derivative_columns[columns++] = c;
    }
    for (int y = 0; y < columns; ++y) {
      const int k = data.derivative_columns[y];
      for (int x = 0; x < rows; ++x) {
        const int j = data.task_columns[x];
        M(j, k) -= a * J.col(j).dot(K.col(k));
      }
    }
  }
  collision_.calcCostGradientAndHessianAtDistances(kinematics, collision_data, collision_params_, data.cost_gradient,
                                                   data.cost_hessian);
  joint_limits_.calcWithGradientAndHessian(kinematics.q, data.limit_gradient, data.limit_hessian);
  const double nullspace = params_.alpha * params_.lambda;
  M -= (nullspace * params_.collision_weight) * data.cost_hessian;
  M.diagonal() -= (nullspace * params_.joint_limit_weight) * data.limit_hessian;
  data.solver.solveInPlace(M);  // d raw / dq
  // Through the limits: scaled = s raw, d scaled = (s I + raw (ds/draw)^T) d raw; step_j = room_j
  // tanh(scaled_j / room_j) with room_j = upper_j - q_j (moving up) or q_j - lower_j.
  velocityScaleGradient(robot_.velocityLimits(), dt, data, data.scale_gradient);
  jacobian.noalias() = data.velocity_scale * M;
  data.limit_hessian.noalias() = M.transpose() * data.scale_gradient;  // reused: (ds/draw)^T d raw/dq, as a column
  jacobian.noalias() += data.raw_step * data.limit_hessian.transpose();
  for (int j = 0; j < dof; ++j) {
    jacobian.row(j) *= positionLimitSlope(data, j);
    if (std::isinf(data.room[j]) || !(data.room[j] > 0.0)) continue;
    const double scaled = data.velocity_scale * data.raw_step[j], u = scaled / data.room[j], th = std::tanh(u);
    const double room_slope = th - u * (1.0 - th * th);  // d step / d room
    jacobian(j, j) += (scaled >= 0.0 ? -1.0 : 1.0) * room_slope;
  }
  jacobian.diagonal().array() += 1.0;  // q_{t+1} = q + step
}

void Rmrc::applyStep(const Eigen::Ref<const Eigen::VectorXd>& q, const RmrcData& data, Eigen::Ref<Eigen::VectorXd> next) const {
  next = q + data.step;
}

void Rmrc::calcActivationJacobian(const motion::MotionModel& motion, const motion::MotionData& signals,
                                  const Eigen::Ref<const Eigen::VectorXd>& motion_state, double dt, RmrcData& data,
                                  Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  // d scaled / d raw = s I + raw (ds/draw)^T.
  velocityScaleGradient(robot_.velocityLimits(), dt, data, data.scale_gradient);
  const double s = data.velocity_scale;
  const int mps = static_cast<int>(motion.mps().size());
  if (data.raw_activation_derivative.cols() != mps) {  // sized once per motion model
    data.raw_activation_derivative.resize(robot_.dof(), mps);
    data.scaled_activation_derivative.resize(robot_.dof(), mps);
    data.task_times_derivative.resize(robot_.dof(), mps);
    data.pair_products.resize(mps, mps);
    data.mp_first.resize(mps);
    data.mp_second.resize(mps);
  }
  Eigen::MatrixXd& D = data.raw_activation_derivative;
  for (int i = 0; i < mps; ++i) {  // d raw / d a_i = N^-1 J_i^T r_i, all columns in one solve
    const Eigen::MatrixXd& J = signals.jacobian[i];
    const int m = motion.mpDimension(i);
    auto residual = data.task_error.head(m);
    residual = motion_state.segment(motion.mpStateOffset(i), m) - signals.offset[i];
    residual.noalias() -= J * data.raw_step;
    D.col(i).noalias() = J.transpose() * residual;
  }
  data.solver.solveInPlace(D);
  jacobian = s * D;
  data.mp_first.noalias() = D.transpose() * data.scale_gradient;  // (ds/draw)^T d raw/da
  jacobian.noalias() += data.raw_step * data.mp_first.transpose();
  for (Eigen::Index j = 0; j < jacobian.rows(); ++j) jacobian.row(j) *= positionLimitSlope(data, j);
}

void Rmrc::calcActivationSecondOrder(const motion::MotionModel& motion, const motion::MotionData& signals, double dt, RmrcData& data,
                                     const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::MatrixXd> hessian) const {
  // step_k = sigma_k(x_k), x = s(raw) raw, sigma_k(x) = room_k tanh(x / room_k). With D = d raw/da,
  // M = dx/da = s D + raw (grad s)^T D and v~ = v o sigma':
  //   sum_k v_k d^2 step_k = M^T diag(v o sigma'') M + sum_k v~_k d^2 x_k,
  //   sum_k v~_k d^2 x_k / da_i da_j = -(u^ . J_i^T J_i d_j + u^ . J_j^T J_j d_i) + (v~ . d_i)(grad s . d_j)
  //       + (v~ . d_j)(grad s . d_i) + (v~ . raw) d_i^T (d^2 s) d_j,   u^ = N^-1 (s v~ + (v~ . raw) grad s).
  const Eigen::VectorXd& velocity = robot_.velocityLimits();
  const int dof = robot_.dof(), mps = static_cast<int>(motion.mps().size());
  const double s = data.velocity_scale;
  const Eigen::MatrixXd& D = data.raw_activation_derivative;
  Eigen::MatrixXd& M = data.scaled_activation_derivative;
  Eigen::VectorXd& curvature = data.limit_hessian;  // scratch: v_k sigma''_k
  for (int k = 0; k < dof; ++k) {
    const double slope = positionLimitSlope(data, k);
    data.limited_v[k] = v[k] * slope;
    curvature[k] = 0.0;
    if (!std::isinf(data.room[k]) && data.room[k] > 0.0) {
      const double th = std::tanh(s * data.raw_step[k] / data.room[k]);
      curvature[k] = v[k] * (-2.0 / data.room[k]) * th * (1.0 - th * th);
    }
  }
  const Eigen::VectorXd& grad_s = data.scale_gradient;  // from calcActivationJacobian
  M = s * D;
  M.noalias() += data.raw_step * (grad_s.transpose() * D);
  data.task_times_derivative.noalias() = curvature.asDiagonal() * M;  // scratch, reused below
  hessian.noalias() += M.transpose() * data.task_times_derivative;
  const double v_raw = data.limited_v.dot(data.raw_step);
  data.solved_v = s * data.limited_v + v_raw * grad_s;
  data.solver.solveInPlace(data.solved_v);  // u^
  // P_ij = (J_i u^) . (J_i d_j), over the joints: task_times_derivative holds J_i D row by row.
  for (int i = 0; i < mps; ++i) {
    const Eigen::MatrixXd& J = signals.jacobian[i];
    const int m = motion.mpDimension(i);
    auto JD = data.task_times_derivative.topRows(m);
    JD.noalias() = J * D;
    data.task_error.head(m).noalias() = J * data.solved_v;
    data.pair_products.row(i).noalias() = data.task_error.head(m).transpose() * JD;
  }
  hessian -= data.pair_products + data.pair_products.transpose();
  // The velocity scale: s = (1 + S)^(-1/8), S = sum_j (raw_j / c_j)^8, c_j = v_j dt.
  double sum = 0.0;
  for (int j = 0; j < dof; ++j)
    if (velocity[j] > 0.0) sum += std::pow(data.raw_step[j] / (velocity[j] * dt), 8);
  if (sum <= 0.0) return;
  data.mp_first.noalias() = D.transpose() * data.limited_v;  // v~ . d_i
  data.mp_second.noalias() = D.transpose() * grad_s;         // grad s . d_i
  hessian.noalias() += data.mp_first * data.mp_second.transpose() + data.mp_second * data.mp_first.transpose();
  // d^2 s = (9/64)(1+S)^(-17/8) grad S grad S^T - 7 (1+S)^(-9/8) diag(raw^6 / c^8), grad S_j = 8 raw_j^7 / c_j^8.
  const double outer = 9.0 / 64.0 * std::pow(1.0 + sum, -17.0 / 8.0), inner = 7.0 * std::pow(1.0 + sum, -9.0 / 8.0);
  Eigen::VectorXd& grad_S = data.limited_v;  // v~ is used up
  for (int j = 0; j < dof; ++j) {
    grad_S[j] = 0.0;
    if (!(velocity[j] > 0.0)) continue;
    const double c8 = std::pow(velocity[j] * dt, 8);
    grad_S[j] = 8.0 * std::pow(data.raw_step[j], 7) / c8;
    hessian.noalias() -= (v_raw * inner * std::pow(data.raw_step[j], 6) / c8) * D.row(j).transpose() * D.row(j);
  }
  data.mp_first.noalias() = D.transpose() * grad_S;
  hessian.noalias() += (v_raw * outer) * data.mp_first * data.mp_first.transpose();
}

}  // namespace rhomp::control
