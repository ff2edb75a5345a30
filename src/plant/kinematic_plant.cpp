/// @file
/// The kinematic plant: measured = commanded.

#include <stdexcept>

#include "plant/plant_internal.hpp"

namespace rhomp::plant::internal {

namespace {

class KinematicPlant final : public Plant {
 public:
  explicit KinematicPlant(const robot::RobotModel& robot)
      : robot_(robot), q_(Eigen::VectorXd::Zero(robot.dof())), qdot_(q_), torque_(q_) {}

  void reset(const Eigen::Ref<const Eigen::VectorXd>& q) override {
    checkJointVector(robot_, q, "Plant::reset");
    q_ = q;
    qdot_.setZero();
    violation_ = calcLimitViolation(robot_, q_);
    initialized_ = true;
  }

  void advance(const Eigen::Ref<const Eigen::VectorXd>& q_command, double dt) override {
    if (!initialized_) throw std::logic_error("Plant::advance: call reset() first");
    checkJointVector(robot_, q_command, "Plant::advance: q_command");
    checkStep(dt);
    qdot_ = (q_command - q_) / dt;
    q_ = q_command;
    violation_ = calcLimitViolation(robot_, q_);
  }

  const Eigen::VectorXd& q() const override { return q_; }
  const Eigen::VectorXd& qdot() const override { return qdot_; }
  const Eigen::VectorXd& torque() const override { return torque_; }
  double peakEffortRatio() const override { return 0.0; }
  double trackingError() const override { return 0.0; }
  double limitViolation() const override { return violation_; }

 private:
  const robot::RobotModel& robot_;
  Eigen::VectorXd q_, qdot_, torque_;
  double violation_ = 0.0;
  bool initialized_ = false;
};

}  // namespace

std::unique_ptr<Plant> makeKinematicPlant(const robot::RobotModel& robot) { return std::make_unique<KinematicPlant>(robot); }

}  // namespace rhomp::plant::internal
