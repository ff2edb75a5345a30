#pragma once
/// @file
/// The transition of eq. 11: q_{t+1} = f(q_t, a_t), exactly the RMRC step of the MP layer with
/// the activations a_t given (clipped to [0, 1], as the paper does when a_t is used as
/// activations) and everything else held from the prior at step t: the MPs' commanded offsets
/// y_t, the object poses and what is carried.

#include <Eigen/Core>

#include "predict/kinematic_simulator.hpp"

namespace rhomp::predict {

class Transition {
 public:
  explicit Transition(const KinematicSimulator& simulator) : simulator_(simulator), workspace_(simulator.createWorkspace()) {}

  /// f(q, a) with the world of step t and the ODE state RMRC used there (Prediction::states[t].world,
  /// Prediction::commands[t]); writes `next` (dof). Not thread-safe (one workspace).
  void calc(const motion::WorldState& world, const Eigen::Ref<const Eigen::VectorXd>& commands,
            const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& a, Eigen::Ref<Eigen::VectorXd> next);

 private:
  const KinematicSimulator& simulator_;
  SimulatorWorkspace workspace_;
};

}  // namespace rhomp::predict
