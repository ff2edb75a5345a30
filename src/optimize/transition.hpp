#pragma once
/// @file
/// The transition of eq. 11: q_{t+1} = f(q_t, a_t), exactly the RMRC step of the MP layer with
/// the activations a_t given and everything else held from the prior at step t: the MPs'
/// commanded offsets y_t, the object poses and what is carried. The activations are used as
/// given (the paper clips them to [0, 1]; here the horizon problem's domain keeps them there, so
/// f has no kink inside it).
///
/// Derivatives: df/da semi-analytically (control::Rmrc::calcActivationJacobian: one back
/// substitution per MP), df/dq exactly through the derivative of the damped least-squares solve
/// (control::Rmrc::calcConfigurationJacobian: task-map and cost Hessians); or both by forward
/// differences (the paper's choice), kept for checking.

#include <Eigen/Core>

#include "predict/kinematic_simulator.hpp"

namespace rhomp::optimize {

enum class TransitionDerivative {
  Exact,              ///< analytic df/dq and df/da
  FiniteDifferences,  ///< forward differences of f in q and a (step kFiniteDifferenceStep)
};

/// Work memory of one evaluator of the transition (a solver thread).
struct TransitionData {
  explicit TransitionData(const predict::KinematicSimulator& simulator);
  predict::SimulatorWorkspace workspace;
  motion::WorldState world;
  Eigen::VectorXd point, value;  ///< finite differences
  /// Set by a caller that has already put workspace.kinematics at q and the objects into
  /// workspace.collision (and their distances, cutoff >= the RMRC's margin): the next calc uses
  /// them and clears both.
  bool kinematics_ready = false, distances_ready = false;
};

class Transition {
 public:
  /// Keeps a reference to the simulator (it must outlive the transition).
  explicit Transition(const predict::KinematicSimulator& simulator, TransitionDerivative derivative = TransitionDerivative::Exact)
      : simulator_(simulator), derivative_(derivative) {}
  static constexpr double kFiniteDifferenceStep = 1e-6;

  TransitionData createData() const { return TransitionData(simulator_); }
  TransitionDerivative derivative() const { return derivative_; }
  const predict::KinematicSimulator& simulator() const { return simulator_; }

  /// Carried objects follow the carrying link at q: pose = link pose * the held grasp offset.
  static void placeCarriedObjects(const robot::KinematicsData& kinematics, const predict::SimulationState& held,
                                  std::vector<Eigen::Isometry3d>& poses);

  /// f(q, a) with the world of step t and the ODE state RMRC used there (Prediction::states[t],
  /// Prediction::commands[t]); writes `next` (dof). Objects carried in `held` move with their
  /// link at q.
  void calc(TransitionData& data, const predict::SimulationState& held, const Eigen::Ref<const Eigen::VectorXd>& commands,
            const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& a,
            Eigen::Ref<Eigen::VectorXd> next) const;
  /// Adds sum_k v_k d^2 f_k / da^2 (MPs x MPs) to `hessian` after an exact calcDiff at the same
  /// point (control::Rmrc::calcActivationSecondOrder).
  void addActivationCurvature(TransitionData& data, const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::MatrixXd> hessian) const;
  /// f and its Jacobians df/dq (dof x dof) and df/da (dof x MPs).
  void calcDiff(TransitionData& data, const predict::SimulationState& held, const Eigen::Ref<const Eigen::VectorXd>& commands,
                const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& a,
                Eigen::Ref<Eigen::VectorXd> next, Eigen::Ref<Eigen::MatrixXd> jacobian_q,
                Eigen::Ref<Eigen::MatrixXd> jacobian_a) const;

 private:
  const predict::KinematicSimulator& simulator_;
  TransitionDerivative derivative_;
};

}  // namespace rhomp::optimize
