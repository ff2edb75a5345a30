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

  /// Carried objects follow the carrying link at q: pose = link pose * the held grasp offset.
  static void placeCarriedObjects(const robot::KinematicsData& kinematics, const SimulationState& held,
                                  std::vector<Eigen::Isometry3d>& poses);

  /// f(q, a) with the world of step t and the ODE state RMRC used there (Prediction::states[t],
  /// Prediction::commands[t]); writes `next` (dof). Not thread-safe (one workspace).
  /// Objects carried in `held` move with their link at q.
  void calc(const SimulationState& held, const Eigen::Ref<const Eigen::VectorXd>& commands,
            const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& a, Eigen::Ref<Eigen::VectorXd> next);
  /// df/da (dof x MPs) at the arguments of the last calc() (control::Rmrc::calcActivationJacobian),
  /// zero where a_i < 0 or a_i >= 1 (the clip).
  void calcActivationJacobian(const Eigen::Ref<const Eigen::VectorXd>& a, Eigen::Ref<Eigen::MatrixXd> jacobian);

 private:
  const KinematicSimulator& simulator_;
  SimulatorWorkspace workspace_;
  motion::WorldState world_;
  Eigen::VectorXd commands_;  ///< of the last calc()
};

}  // namespace rhomp::predict
