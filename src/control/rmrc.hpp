#pragma once
/// @file
/// Resolved motion rate control, eq. 2-3:
///   dq = J# de - alpha (I - J# J) dH/dq^T,   J# = (J^T W J + diag(lambda))^-1 J^T W
/// with the task rows of all MPs stacked (W = their activations). Since I - J# J =
/// (J^T W J + diag(lambda))^-1 diag(lambda), one Cholesky solve gives both terms:
///   dq = (J^T W J + diag(lambda))^-1 (J^T W de - alpha diag(lambda) dH/dq^T).
/// H is the joint-limit cost plus the collision cost. Two smooth limits follow (smooth so that
/// the transition q_{t+1} = f(q_t, a_t) of the horizon problem is differentiable):
///  - velocity: the step is scaled uniformly by s = (1 + sum_j (dq_j / (v_j dt))^8)^(-1/8), a
///    smooth max-norm saturation (s = 1 - O(ratio^8) far below the limits, |s dq_j| < v_j dt);
///  - position: each joint moves by room_j tanh(dq_j / room_j), room_j the distance to the limit
///    it moves towards, so q stays inside its limits (and the step is dq_j (1 - O((dq_j/room_j)^2)));
///    C1 where the direction changes (both sides have slope 1 and d/d room = 0 at dq = 0). A
///    continuous joint has no room limit: it moves by dq_j.
/// With the C2 collision and joint-limit costs the step is C1 in (q, a) wherever the pair
/// distances are differentiable; calcConfigurationJacobian and calcActivationJacobian are its
/// exact derivatives.

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "motion/hierarchy.hpp"
#include "robot/collision_model.hpp"
#include "robot/joint_limit_cost.hpp"

namespace rhomp::control {

struct RmrcParams {
  double lambda = 1e-3;          ///< regularization
  double alpha = 0.05;           ///< null-space gradient weight
  double collision_weight = 1.0;
  double joint_limit_weight = 1.0;
  /// Throws InputError unless lambda > 0 and the weights are non-negative.
  void validate() const;
};

struct RmrcData {
  explicit RmrcData(int dof)
      : normal_matrix(dof, dof), rhs(dof), raw_step(dof), step(dof), room(dof), cost_gradient(dof), limit_gradient(dof),
        task_error(dof), task_columns(dof), derivative_columns(dof), solver(dof), raw_derivative(dof, dof), task_hessian(dof, dof), task_derivative(dof, dof),
        cost_hessian(dof, dof), limit_hessian(dof), scale_gradient(dof), limited_v(dof), solved_v(dof) {}
  Eigen::MatrixXd normal_matrix;  ///< J^T W J + diag(lambda), lower triangle
  Eigen::VectorXd rhs;
  Eigen::VectorXd raw_step;  ///< eq. 2-3 before the limits
  Eigen::VectorXd step;      ///< after the velocity and position limits: q_{t+1} = q_t + step
  Eigen::VectorXd room;      ///< per joint: distance to the limit it moves towards
  Eigen::VectorXd cost_gradient, limit_gradient;
  Eigen::VectorXd task_error;  ///< scratch: de_i of one MP (its dimension is at most dof)
  Eigen::VectorXi task_columns;  ///< scratch: the joints one MP's Jacobian depends on
  Eigen::VectorXi derivative_columns;  ///< scratch: the non-zero columns of d(J raw)/dq of one MP
  Eigen::LLT<Eigen::MatrixXd> solver;
  double collision_cost = 0.0, joint_limit_cost = 0.0;
  double velocity_scale = 1.0;  ///< s of the velocity limit
  // Scratch of calcConfigurationJacobian.
  Eigen::MatrixXd raw_derivative;   ///< d raw_step / d q
  Eigen::MatrixXd task_hessian;     ///< d(J_i^T r_i)/dq of one MP
  Eigen::MatrixXd task_derivative;  ///< d(J_i raw)/dq of one MP (its first rows)
  Eigen::MatrixXd cost_hessian;     ///< of the collision cost
  Eigen::VectorXd limit_hessian;    ///< of the joint-limit cost (diagonal)
  Eigen::VectorXd scale_gradient;   ///< d s / d raw_step
  // Of calcActivationJacobian, kept for calcActivationSecondOrder.
  Eigen::MatrixXd raw_activation_derivative;  ///< d raw_step / d a (dof x MPs)
  Eigen::MatrixXd scaled_activation_derivative, task_times_derivative, pair_products;  ///< scratch
  Eigen::VectorXd limited_v, solved_v, mp_first, mp_second;                            ///< scratch
};

/// Computes the RMRC step of one control period dt: data.step, from the MPs' rows
/// (J_i, de_i = y_i - e_i, W = a_i) and the gradient of H at the current kinematics.
class Rmrc {
 public:
  Rmrc(const robot::RobotModel& robot, const robot::CollisionModel& collision, const RmrcParams& params,
       const robot::CollisionCostParams& collision_params, const robot::JointLimitCostParams& limit_params);

  RmrcData createData() const { return RmrcData(robot_.dof()); }
  /// `motion_state` is the ODE state (for the MPs' commanded offsets y_i); q is kinematics.q.
  /// `distances_ready`: collision_data already holds the distances at these kinematics (a
  /// calcDistances with a cutoff of at least collisionParams().margin).
  void calcStep(const motion::MotionModel& motion, const motion::MotionData& signals,
                const Eigen::Ref<const Eigen::VectorXd>& motion_state, const robot::KinematicsData& kinematics,
                robot::CollisionData& collision_data, double dt, RmrcData& data, bool distances_ready = false) const;
  /// q + step.
  void applyStep(const Eigen::Ref<const Eigen::VectorXd>& q, const RmrcData& data, Eigen::Ref<Eigen::VectorXd> next) const;
  /// d step / d a_i (dof x MPs) after calcStep, with the signals' activations a_i: the raw step
  /// moves by N^-1 J_i^T (de_i - J_i dq) (N the normal matrix), then through both limits. At
  /// a_i = 0 the right derivative (an MP with a_i <= 0 is left out of the step).
  void calcActivationJacobian(const motion::MotionModel& motion, const motion::MotionData& signals,
                              const Eigen::Ref<const Eigen::VectorXd>& motion_state, double dt, RmrcData& data,
                              Eigen::Ref<Eigen::MatrixXd> jacobian) const;

  /// d step / d q (dof x dof) after calcStep, exact (see rmrc.cpp): the derivative of the damped
  /// least-squares solve N dq = b through the task maps' second derivatives
  /// (motion::TaskMap::calcSecondOrder) and the Hessians of the costs H, then through both limits.
  /// `context` is the one calcStep's signals were computed with.
  void calcConfigurationJacobian(const motion::MotionModel& motion, const motion::TaskContext& context,
                                 const motion::MotionData& signals, const Eigen::Ref<const Eigen::VectorXd>& motion_state,
                                 const robot::KinematicsData& kinematics, robot::CollisionData& collision_data, double dt,
                                 RmrcData& data, Eigen::Ref<Eigen::MatrixXd> jacobian) const;

  /// Adds sum_k v_k d^2 step_k / da^2 (MPs x MPs) to `hessian` after calcActivationJacobian: the
  /// curvature of the step in the activations (W = diag(a) inside N^-1), exact, for Newton-type
  /// models of a cost of the step. With d_i = d raw/d a_i = N^-1 J_i^T r_i:
  ///   d^2 raw / da_i da_j = -N^-1 (J_i^T J_i d_j + J_j^T J_j d_i),
  /// then through the velocity scale s(raw) and the position limit room tanh(x / room).
  void calcActivationSecondOrder(const motion::MotionModel& motion, const motion::MotionData& signals, double dt, RmrcData& data,
                                 const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::MatrixXd> hessian) const;

  const RmrcParams& params() const { return params_; }
  const robot::CollisionCostParams& collisionParams() const { return collision_params_; }

 private:
  const robot::RobotModel& robot_;
  const robot::CollisionModel& collision_;
  RmrcParams params_;
  robot::CollisionCostParams collision_params_;
  robot::JointLimitCost joint_limits_;
};

}  // namespace rhomp::control
