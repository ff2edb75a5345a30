#pragma once
/// @file
/// The risk of eq. 12: rho = max_{0 < t < T_rho} (1 - 1 / (1 + exp(-alpha (d_t - beta)))), d_t the
/// distance between the predicted object and the predicted hand at step t. With alpha = 20 and
/// beta = 0.3 m: 0.5 at 0.3 m, about 0.98 at 0.1 m, about 0.018 at 0.5 m.

#include <vector>

#include <Eigen/Core>

namespace rhomp::risk {

struct RiskParams {
  double alpha = 20.0;  ///< [1/m] sensitivity (paper)
  double beta = 0.3;    ///< [m] distance of risk 0.5 (paper)
};

/// 1 - 1 / (1 + exp(-alpha (d - beta))), written as a stable logistic of alpha (beta - d).
double riskAtDistance(double distance, const RiskParams& params = {});

/// Eq. 12 over the common length of the two trajectories (0 if either is empty).
double calcRisk(const std::vector<Eigen::Vector3d>& object_positions, const std::vector<Eigen::Vector3d>& hand_positions,
                const RiskParams& params = {});

}  // namespace rhomp::risk
