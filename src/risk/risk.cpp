#include "risk/risk.hpp"

#include <algorithm>
#include <cmath>

namespace rhomp::risk {

double riskAtDistance(double distance, const RiskParams& params) {
  const double x = params.alpha * (params.beta - distance);
  return x >= 0.0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x));
}

double calcRisk(const std::vector<Eigen::Vector3d>& object_positions, const std::vector<Eigen::Vector3d>& hand_positions,
                const RiskParams& params) {
  const std::size_t steps = std::min(object_positions.size(), hand_positions.size());
  double closest = std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; t < steps; ++t) closest = std::min(closest, (object_positions[t] - hand_positions[t]).norm());
  return steps == 0 ? 0.0 : riskAtDistance(closest, params);  // the risk falls monotonically with d
}

}  // namespace rhomp::risk
