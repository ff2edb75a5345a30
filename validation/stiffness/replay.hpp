#pragma once
/// @file
/// The CTRNN and MP ODE of a scenario under recorded kinematic inputs (validation/stiffness).
///
/// recordKinematicRun steps the scenario's reactive run on the kinematic plant (the loop of
/// run/closed_loop_run.cpp: the human hand's true path in the world, its noisy, drop-out samples
/// through the Kalman filter, the risk of eq. 12 from the tracked hand and the graspables) and
/// keeps, per control step, what the MP layer reads from the world: the kinematics at q_k, the
/// world state (object poses, grasps) and the risk. Replaying integrates only the ODE: per step the
/// signals (offsets, g, r, and p from the replayed ODE state itself) are computed from the record
/// and held over the step, as KinematicSimulator does, and one integrator advances the state over
/// dt. The robot's motion does not depend on the replayed ODE (open loop), so every integrator and
/// every neuron parameter sees the same inputs.

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "motion/hierarchy.hpp"
#include "ode/integrator.hpp"
#include "robot/robot_model.hpp"

namespace rhomp::scenario {
struct Scenario;
}

namespace rhomp::validation {

struct KinematicRecord {
  double dt = 0.025;
  std::vector<robot::KinematicsData> kinematics;  ///< per step k: at q_k (before the step)
  std::vector<motion::WorldState> world;          ///< per step k
  std::vector<double> risk;                       ///< per step k: rho held over the step
  Eigen::MatrixXd activation;                     ///< MPs x steps: the run's a after step k (its own integrator)
  int steps() const { return static_cast<int>(risk.size()); }
};

/// `steps` control steps of the scenario's reactive kinematic run.
KinematicRecord recordKinematicRun(const scenario::Scenario& scenario, int steps);

/// The model with other neuron parameters (same MPs, skills and weights).
std::unique_ptr<motion::MotionModel> withNeuronParams(const motion::MotionModel& model, const motion::NeuronParams& params);

/// The skill network under `skill` as a model of its own: that skill as the root (a = 1), the
/// skills it drives, their neurons and the MPs they drive. Throws InputError for an unknown skill,
/// the root skill, or a neuron whose goal distance refers to a node outside the network.
std::unique_ptr<motion::MotionModel> subNetwork(const motion::MotionModel& model, const std::string& skill);

/// The default network skill: among the non-root skills that drive only MPs, the one with the
/// most neurons (the first on a tie); empty if there is none.
std::string defaultNetworkSkill(const motion::MotionModel& model);

/// A replayed trajectory: ODE states and MP activations at t_k = k dt, k = 0..steps.
struct Replay {
  Eigen::MatrixXd state;       ///< n x (steps + 1)
  Eigen::MatrixXd activation;  ///< MPs x (steps + 1)
  int completed = 0;           ///< steps done (< steps after a failure)
  bool failed = false;
  bool non_finite = false;     ///< the failure was a non-finite state
  std::string message;
  ode::AdvanceStats stats;     ///< summed over the advances
  double time_ms = 0.0;        ///< the advances alone

  /// One timed advance of `integrator` from t by dt, its cost added to stats and time_ms; false
  /// (failed, message, non_finite set) if it threw an IntegrationError.
  bool advance(ode::Integrator& integrator, ode::OdeSystem& system, double t, double dt, Eigen::Ref<Eigen::VectorXd> y);
};

/// Called with the step index and the ODE Jacobian at the start of that step (its signals held).
using JacobianObserver = std::function<void(int, const Eigen::MatrixXd&)>;

/// Replays the record through `model` with `settings` from model.initialState at step 0; stops at
/// the first IntegrationError or when the state exceeds `bound` in max-norm (the rest of the
/// columns stay NaN). `observer`, if set, sees the Jacobian of every `jacobian_stride`-th step.
Replay replay(const KinematicRecord& record, const robot::RobotModel& robot, const motion::MotionModel& model,
              const ode::IntegratorSettings& settings, double bound = std::numeric_limits<double>::infinity(),
              const JacobianObserver& observer = {}, int jacobian_stride = 1);

}  // namespace rhomp::validation
