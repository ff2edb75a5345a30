#include "horizon/horizon_config.hpp"

namespace rhomp::horizon {

std::unique_ptr<optimize::HorizonProblem> makeHorizonProblem(const HorizonConfig& config, bool hard) {
  const OptimizerSettings& o = config.optimizer;
  return std::make_unique<optimize::HorizonProblem>(*config.simulator, o.similarity, hard ? o.precision.withoutCosts() : o.precision,
                                                    config.collision, o.joint_limits, o.transition_derivative);
}

}  // namespace rhomp::horizon
