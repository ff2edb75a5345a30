#include "risk/risk.hpp"

#include <algorithm>
#include <cmath>

#include "common/logistic.hpp"

namespace rhomp::risk {

// eq. 12's term: 1 - 1 / (1 + exp(-alpha (d - beta))) = logistic(alpha (beta - d)).
double riskAtDistance(double distance, const RiskParams& params) { return logistic(params.alpha * (params.beta - distance)); }

double calcRisk(const std::vector<Eigen::Vector3d>& object_positions, const std::vector<Eigen::Vector3d>& hand_positions,
                const RiskParams& params) {
  const std::size_t steps = std::min(object_positions.size(), hand_positions.size());
  double closest = std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; t < steps; ++t) closest = std::min(closest, (object_positions[t] - hand_positions[t]).norm());
  return steps == 0 ? 0.0 : riskAtDistance(closest, params);  // eq. 12: the max over t is at the smallest d_t
}

}  // namespace rhomp::risk
