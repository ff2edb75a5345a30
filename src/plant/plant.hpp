#pragma once
/// @file
/// The robot that executes the commanded joint trajectory: a plant advanced once per control step.
///
/// Two kinds behind one interface:
/// - **kinematic**: the measured state is the command (q = q_command, qdot = its finite difference);
/// - **dynamic**: Simbody forward dynamics of the fixed-base robot (gravity 9.81 m/s^2 along -z,
///   no joint damping or friction, no joint-limit stops), driven by a computed-torque servo:
///
///       tau = M(q) (qdd_ref + Kd (qd_ref - qd) + Kp (q_ref - q)) + c(q, qd) + g(q),
///       Kp = w^2, Kd = 2 zeta w, w = 2 pi natural_frequency_hz,
///
///   evaluated by Simbody's inverse dynamics (O(n), M never formed) at servo_rate_hz and held
///   constant between updates (zero-order hold); each |tau_i| is then saturated at the joint's
///   URDF effort limit (joints with effort 0 are not saturated). Mimic joints are kept by the
///   coupler constraint and carry no actuator: their inverse-dynamics torque is mapped onto the
///   master (tau_master += multiplier * tau_mimic), and the master's effort limit applies.
///
/// Within one advance(q_command, dt) the reference moves linearly from the previous command to
/// q_command: q_ref(t) = q_prev + (t - t0) / dt (q_command - q_prev), qd_ref = (q_command -
/// q_prev) / dt, qdd_ref = 0. A piecewise-linear reference has velocity jumps at the control step
/// boundaries, so the dynamic plant lags it a little; with the defaults (10 Hz, zeta = 1, 1 kHz)
/// and the humanoid tracking 0.3 rad / 0.5 Hz sinusoids commanded every 25 ms the tracking error
/// stays below 1e-3 rad (tests/plant/test_plant.cpp holds it to that bound).
///
/// Cost: Simbody's Runge-Kutta-Merson takes one 1 ms step per servo interval (5 realizations of
/// about 26 us each with Debian's Simbody, built with its debug checks), so one 25 ms advance
/// costs about 3.7 ms at 1 kHz and half that at 500 Hz (validation/benchmarks/bench_plant).
///
/// The plant never clamps: when tracking error (or a command outside the limits) takes a joint
/// outside its position limits, q() reports it as it is and limitViolation() says by how much.
///
/// One run's plant, not thread-safe; the RobotModel must outlive it.

#include <memory>
#include <string>

#include <Eigen/Core>

#include "robot/robot_model.hpp"

namespace rhomp::plant {

enum class PlantKind { Kinematic, Dynamic };

/// "kinematic" | "dynamic"; anything else throws rhomp::InputError starting with "--plant: ",
/// naming the value and the choices.
PlantKind parsePlantKind(const std::string& name);
const char* toString(PlantKind kind);

/// When a plant has diverged (DivergenceMonitor, plant/divergence.hpp): at the end of a control
/// step a joint lies outside its position limits by more than `limit_violation`, or lags its
/// command by more than `tracking_error`, or a torque of more than `effort_ratio` times the URDF
/// effort was requested (before saturation), or q is not finite. A joint whose torque stays
/// saturated for `saturation_warning_steps` consecutive control steps gets a warning.
struct DivergenceLimits {
  double limit_violation = 0.2;  ///< [rad or m] beyond the URDF limits
  double tracking_error = 1.0;   ///< [rad or m]
  double effort_ratio = 1000.0;  ///< requested |tau_i| / effort_i
  int saturation_warning_steps = 8;
  /// Throws InputError naming the field unless all are positive and finite.
  void validate() const;
};

struct PlantSettings {
  /// Computed-torque update rate [Hz]; each control step of length dt is split into
  /// ceil(dt * servo_rate_hz) equal servo intervals with the torque held constant over each.
  double servo_rate_hz = 1000.0;
  /// Natural frequency of the error dynamics e'' + Kd e' + Kp e = 0 [Hz] (Kp = w^2 [1/s^2],
  /// Kd = 2 zeta w [1/s], w = 2 pi natural_frequency_hz). Must stay well below servo_rate_hz.
  double natural_frequency_hz = 10.0;
  double damping_ratio = 1.0;  ///< zeta [-]; 1 = critically damped
  /// Relative local accuracy of Simbody's Runge-Kutta-Merson integrator (error-controlled,
  /// weighted RMS norm over q and u) [-].
  double integrator_accuracy = 1e-6;
  /// false: no servo, zero joint torques (the passive robot falls under gravity; energy tests).
  bool control = true;
  DivergenceLimits divergence;

  /// Throws InputError naming the field, e.g. "plant.servo_rate_hz: must be > 0 (got -1)".
  void validate() const;
};

class Plant {
 public:
  virtual ~Plant() = default;

  /// At rest at q (dof() finite values, RobotModel order); the previous command becomes q.
  /// Throws std::invalid_argument on a wrong size or a non-finite value (naming the joint).
  virtual void reset(const Eigen::Ref<const Eigen::VectorXd>& q) = 0;
  /// Advances by dt [s] > 0, tracking the reference that moves linearly from the previous command
  /// to q_command (velocity (q_command - previous) / dt, acceleration 0 as feedforward); then the
  /// previous command := q_command. Throws std::invalid_argument, before integrating anything, on
  /// a wrong size, a NaN/inf entry (naming the joint) or a bad dt, and std::logic_error before
  /// reset(). A failed Simbody integration throws std::runtime_error.
  virtual void advance(const Eigen::Ref<const Eigen::VectorXd>& q_command, double dt) = 0;

  virtual const Eigen::VectorXd& q() const = 0;     ///< measured joint positions [rad or m], RobotModel order
  virtual const Eigen::VectorXd& qdot() const = 0;  ///< measured joint velocities [rad/s or m/s]
  /// Joint torques [N m] (forces [N] for prismatic joints) applied over the last servo interval,
  /// after saturation, RobotModel order; zero for the kinematic plant and with control = false.
  virtual const Eigen::VectorXd& torque() const = 0;
  /// Max over the servo updates of the last advance and over the joints with an effort limit of
  /// |tau_i| / effort_i before saturation (> 1 means the torque was saturated); 0 for kinematic.
  virtual double peakEffortRatio() const = 0;
  /// max_i |q_ref_i - q_i| at the end of the last advance (q_ref = q_command there) [rad or m].
  virtual double trackingError() const = 0;
  /// max_i of how far q_i lies outside [lower_i, upper_i] at the end of the last advance; 0 inside.
  virtual double limitViolation() const = 0;
};

/// The plant of `robot` (which must outlive it). Validates the settings (InputError). Call reset()
/// before the first advance().
std::unique_ptr<Plant> makePlant(PlantKind kind, const robot::RobotModel& robot, const PlantSettings& settings = {});

}  // namespace rhomp::plant
