#pragma once
/// @file
/// Joint-limit cost of the paper's reference [19] (HRI-EU Rcs lineage), in two shapes:
///  - Centered: c = w/2 sum_i ((q_i - q_mid,i) / (q_max,i - q_min,i))^2
///  - Border:   zero in the middle; within a margin m_i = f (q_max,i - q_min,i) of a limit
///              c_i = w/2 u_i^3, u_i = (q_i - (q_max,i - m_i)) / m_i >= 0 above q_max,i - m_i,
///              mirrored below q_min,i + m_i (u_i = (q_min,i + m_i - q_i) / m_i). w/2 at the limit;
///              value, slope and curvature vanish at the border, so it is C2: the RMRC step that
///              carries its gradient (eq. 2) is then C1 and has an exact derivative. It disturbs
///              the task less than Centered.
/// Continuous joints (no limits) and joints with an empty range cost nothing.

#include <Eigen/Core>

#include "robot/robot_model.hpp"

namespace rhomp::robot {

struct JointLimitCostParams {
  enum class Shape { Centered, Border };
  Shape shape = Shape::Border;
  double margin_fraction = 0.1;  ///< f, Border only, in (0, 0.5]
  double weight = 1.0;           ///< w
};

class JointLimitCost {
 public:
  /// Throws InputError for a margin fraction outside (0, 0.5] or a negative weight.
  JointLimitCost(const RobotModel& robot, const JointLimitCostParams& params = {});

  double calc(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// Cost and its gradient (overwritten, size dof).
  double calcWithGradient(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> gradient) const;
  /// Cost, gradient and the diagonal of its Hessian d^2 c / dq_i^2 (the Hessian is diagonal;
  /// both overwritten, size dof): Centered w / range_i^2, Border 3 w u_i / m_i^2.
  double calcWithGradientAndHessian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> gradient,
                                    Eigen::Ref<Eigen::VectorXd> hessian_diagonal) const;
  /// The cost as residuals, c = 1/2 sum r_i^2, and their (diagonal) derivatives dr_i/dq_i, both 0
  /// where the cost is flat: Centered r_i = sqrt(w) (q_i - q_mid,i) / range_i; Border
  /// r_i = sqrt(w) u_i^(3/2), dr_i/dq_i = +-1.5 sqrt(w) u_i^(1/2) / m_i (- at the lower limit).
  void calcResiduals(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> residual,
                     Eigen::Ref<Eigen::VectorXd> derivative) const;
  const JointLimitCostParams& params() const { return params_; }

 private:
  /// Joint i's normalized coordinate: Centered (q - q_mid) / range with du/dq = 1 / range;
  /// Border u >= 0 of the header with du/dq = +-1 / m; 0 and du/dq = 0 where the cost is flat.
  double normalized(Eigen::Index i, double q, double& du_dq) const;

  JointLimitCostParams params_;
  Eigen::VectorXd lower_, upper_, middle_, range_, margin_;
  Eigen::Array<bool, Eigen::Dynamic, 1> active_;
};

}  // namespace rhomp::robot
