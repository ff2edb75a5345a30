/// @file
/// The dynamic plant: Simbody forward dynamics under a computed-torque servo (see plant.hpp).
/// Includes Simbody.h, so the target links rhomp_simbody (compiled without NDEBUG).

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "plant/plant_internal.hpp"
#include "robot/simbody_access.hpp"

namespace rhomp::plant::internal {

namespace {

/// One movable joint of the Simbody system (mimic ones included): its speed index and the
/// independent coordinate that drives it, u_k = multiplier * qdot_owner.
struct Coupling {
  SimTK::UIndex u;
  int owner = -1;
  double multiplier = 1.0;
};

class DynamicPlant final : public Plant {
 public:
  DynamicPlant(const robot::RobotModel& robot, const PlantSettings& settings)
      : robot_(robot), sb_(robot::simbodySystem(robot)), settings_(settings), integrator_(sb_.system) {
    const int n = robot.dof();
    const robot::RobotDescription& d = robot.description();
    // Movable joints in description order, as SimbodySystem::movable_q / movable_u list them.
    int k = 0;
    for (std::size_t j = 0; j < d.joints.size(); ++j) {
      if (d.joints[j].type == robot::JointType::Fixed) continue;
      const robot::RobotDescription::MimicMaster master = d.resolveMimic(static_cast<int>(j));
      couplings_.push_back({sb_.movable_u[static_cast<std::size_t>(k)], robot.jointIndex(d.joints[static_cast<std::size_t>(master.joint)].name),
                            master.multiplier});
      ++k;
    }
    q_index_.resize(static_cast<std::size_t>(n));
    u_index_.resize(static_cast<std::size_t>(n));
    k = 0;
    for (std::size_t j = 0; j < d.joints.size(); ++j) {
      if (d.joints[j].type == robot::JointType::Fixed) continue;
      if (!d.joints[j].mimic) {
        const int i = robot.jointIndex(d.joints[j].name);
        q_index_[static_cast<std::size_t>(i)] = sb_.movable_q[static_cast<std::size_t>(k)];
        u_index_[static_cast<std::size_t>(i)] = sb_.movable_u[static_cast<std::size_t>(k)];
      }
      ++k;
    }
    const double w = 2.0 * M_PI * settings.natural_frequency_hz;
    kp_ = w * w;
    kd_ = 2.0 * settings.damping_ratio * w;

    const int nu = sb_.default_state.getNU();
    udot_.resize(nu);
    residual_.resize(nu);
    force_.resize(nu);
    force_ = 0.0;
    q_ = Eigen::VectorXd::Zero(n);
    qdot_ = q_;
    torque_ = q_;
    previous_ = q_;
    command_velocity_ = q_;
    desired_ = q_;
    integrator_.setAccuracy(settings.integrator_accuracy);
  }

  void reset(const Eigen::Ref<const Eigen::VectorXd>& q) override {
    checkJointVector(robot_, q, "Plant::reset");
    SimTK::State state = robot::simbodyStateAt(robot_, q);  // u = 0, mimic joints set
    state.setTime(0.0);
    sb_.joint_forces.clearAllMobilityForces(state);
    integrator_.initialize(state);
    previous_ = q;
    torque_.setZero();
    peak_ratio_ = 0.0;
    readState();
    tracking_error_ = (previous_ - q_).cwiseAbs().maxCoeff();
    violation_ = calcLimitViolation(robot_, q_);
    initialized_ = true;
  }

  void advance(const Eigen::Ref<const Eigen::VectorXd>& q_command, double dt) override {
    if (!initialized_) throw std::logic_error("Plant::advance: call reset() first");
    checkJointVector(robot_, q_command, "Plant::advance: q_command");
    checkStep(dt);
    command_velocity_ = (q_command - previous_) / dt;
    peak_ratio_ = 0.0;
    const double t0 = integrator_.getTime();
    try {
      if (!settings_.control) {
        stepTo(t0 + dt);
      } else {
        const int ticks = std::max(1, static_cast<int>(std::ceil(dt * settings_.servo_rate_hz - 1e-9)));
        for (int tick = 0; tick < ticks; ++tick) {
          const double s = static_cast<double>(tick) / ticks;  // fraction of the step done
          applyServoTorque(s, dt);
          stepTo(tick + 1 == ticks ? t0 + dt : t0 + dt * (tick + 1) / ticks);
        }
      }
    } catch (const std::exception& error) {
      std::string message = error.what();
      throw std::runtime_error("Plant::advance: Simbody integration failed: " + message.substr(0, message.find('\n')));
    }
    previous_ = q_command;
    readState();
    if (!q_.allFinite() || !qdot_.allFinite())
      throw std::runtime_error("Plant::advance: the dynamic plant produced a non-finite state");
    tracking_error_ = (previous_ - q_).cwiseAbs().maxCoeff();
    violation_ = calcLimitViolation(robot_, q_);
  }

  const Eigen::VectorXd& q() const override { return q_; }
  const Eigen::VectorXd& qdot() const override { return qdot_; }
  const Eigen::VectorXd& torque() const override { return torque_; }
  double peakEffortRatio() const override { return peak_ratio_; }
  double trackingError() const override { return tracking_error_; }
  double limitViolation() const override { return violation_; }

 private:
  /// Computed torque at the integrator's current state, `s` of the way through the control step;
  /// stored in the advanced state's DiscreteForces and held until the next update.
  void applyServoTorque(double s, double dt) {
    SimTK::State& state = integrator_.updAdvancedState();
    sb_.system.realize(state, SimTK::Stage::Dynamics);  // gravity's body forces
    const SimTK::Vector& Q = state.getQ();
    const SimTK::Vector& U = state.getU();
    const int n = robot_.dof();
    for (int i = 0; i < n; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      const double q_ref = previous_[i] + s * dt * command_velocity_[i];
      desired_[i] = kp_ * (q_ref - Q[q_index_[iu]]) + kd_ * (command_velocity_[i] - U[u_index_[iu]]);  // + qdd_ref = 0
    }
    for (const Coupling& c : couplings_) udot_[c.u] = c.multiplier * desired_[c.owner];
    // residual = M udot + c(q, u) - J^T f_gravity (the applied mobility forces, i.e. our own
    // previous torque, are left out: they are what we are computing).
    sb_.matter.calcResidualForceIgnoringConstraints(state, no_mobility_forces_,
                                                    sb_.system.getRigidBodyForces(state, SimTK::Stage::Dynamics), udot_,
                                                    residual_);
    torque_.setZero();
    for (const Coupling& c : couplings_) torque_[c.owner] += c.multiplier * residual_[c.u];
    const Eigen::VectorXd& effort = robot_.effortLimits();
    for (int i = 0; i < n; ++i) {
      if (effort[i] > 0.0) {
        peak_ratio_ = std::max(peak_ratio_, std::abs(torque_[i]) / effort[i]);
        torque_[i] = std::clamp(torque_[i], -effort[i], effort[i]);
      }
      force_[u_index_[static_cast<std::size_t>(i)]] = torque_[i];
    }
    sb_.joint_forces.setAllMobilityForces(state, force_);
    integrator_.reinitialize(SimTK::Stage::Dynamics, false);
  }

  /// Integrates to exactly t_end (a scheduled stop: no interpolation).
  void stepTo(double t_end) {
    for (int guard = 0; guard < 1000000; ++guard) {
      const SimTK::Integrator::SuccessfulStepStatus status = integrator_.stepTo(t_end, t_end);
      if (status == SimTK::Integrator::EndOfSimulation) throw std::runtime_error("integrator reached its end");
      if (integrator_.getTime() >= t_end) return;
    }
    throw std::runtime_error("integrator did not reach t = " + std::to_string(t_end));
  }

  void readState() {
    const SimTK::State& state = integrator_.getState();
    for (std::size_t i = 0; i < q_index_.size(); ++i) {
      q_[static_cast<Eigen::Index>(i)] = state.getQ()[q_index_[i]];
      qdot_[static_cast<Eigen::Index>(i)] = state.getU()[u_index_[i]];
    }
  }

  const robot::RobotModel& robot_;
  const robot::SimbodySystem& sb_;
  const PlantSettings settings_;
  SimTK::RungeKuttaMersonIntegrator integrator_;
  std::vector<Coupling> couplings_;     ///< per movable joint
  std::vector<SimTK::QIndex> q_index_;  ///< per independent joint
  std::vector<SimTK::UIndex> u_index_;
  double kp_ = 0.0, kd_ = 0.0;
  SimTK::Vector udot_, residual_, force_;  ///< nu: desired accelerations, inverse dynamics, applied torques
  const SimTK::Vector no_mobility_forces_;  ///< empty: read as all zero
  Eigen::VectorXd q_, qdot_, torque_, previous_, command_velocity_, desired_;
  double peak_ratio_ = 0.0, tracking_error_ = 0.0, violation_ = 0.0;
  bool initialized_ = false;
};

}  // namespace

std::unique_ptr<Plant> makeDynamicPlant(const robot::RobotModel& robot, const PlantSettings& settings) {
  return std::make_unique<DynamicPlant>(robot, settings);
}

}  // namespace rhomp::plant::internal
