#pragma once
/// @file
/// Joint-limit cost of the paper's reference [19] (HRI-EU Rcs lineage), in two shapes:
///  - Centered: c = w/2 sum_i ((q_i - q_mid,i) / (q_max,i - q_min,i))^2
///  - Border:   zero in the middle; within a margin m_i = f (q_max,i - q_min,i) of a limit
///              c_i = w/2 ((q_i - (q_max,i - m_i)) / m_i)^2 above q_max,i - m_i, mirrored below
///              q_min,i + m_i. It disturbs the task less and is C1.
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
  /// The cost as residuals, c = 1/2 sum r_i^2: r_i = sqrt(w) (q_i - reference) / scale and
  /// its (diagonal) derivative dr_i/dq_i; both 0 where the cost is flat.
  void calcResiduals(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> residual,
                     Eigen::Ref<Eigen::VectorXd> derivative) const;
  const JointLimitCostParams& params() const { return params_; }

 private:
  /// (q_i - reference) / scale for joint i, 0 where the cost is flat; `scale` is 0 there too.
  double scaledDeviation(Eigen::Index i, double q, double& scale) const;

  JointLimitCostParams params_;
  Eigen::VectorXd lower_, upper_, middle_, range_, margin_;
  Eigen::Array<bool, Eigen::Dynamic, 1> active_;
};

}  // namespace rhomp::robot
