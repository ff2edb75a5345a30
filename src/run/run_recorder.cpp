#include "run/run_recorder.hpp"

#include <cmath>
#include <filesystem>
#include <iomanip>

#include <Eigen/Geometry>

#include "common/input_error.hpp"
#include "run/controller.hpp"

namespace rhomp::run {

RunRecorder::RunRecorder(const std::string& out_dir, const scenario::Scenario& scenario, bool prior, bool realtime)
    : scenario_(scenario), prior_(prior), realtime_(realtime) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  csv_.open(out_dir + "/run.csv");
  if (!csv_) throw InputError(out_dir + ": cannot write run.csv there");
  const robot::RobotModel& robot = *scenario.robot;
  const motion::MotionModel& motion = *scenario.motion;
  csv_ << "t";
  for (const std::string& joint : robot.jointNames()) csv_ << ",q_" << joint;
  for (const auto& mp : motion.mps()) csv_ << ",a_" << mp.name;
  for (const auto& skill : motion.skills()) csv_ << ",a_skill_" << skill.name;
  for (const auto& mp : motion.mps()) csv_ << ",g_" << mp.name;
  for (const auto& neuron : motion.neurons())
    csv_ << ",u_" << motion.skills()[neuron.parent].name << "_"
         << (neuron.child.kind == motion::NodeRef::Kind::Mp ? motion.mps()[neuron.child.index].name
                                                             : motion.skills()[neuron.child.index].name);
  csv_ << ",risk,active_reaction";
  for (const auto& object : scenario.collision->environment())
    for (const char* field : {"_x", "_y", "_z", "_qw", "_qx", "_qy", "_qz"}) csv_ << "," << object.name << field;
  csv_ << ",hand_tracked_x,hand_tracked_y,hand_tracked_z,min_distance,closest_pair,optimized,block_join,tracking_error,effort_ratio";
  if (prior_)
    for (const std::string& joint : robot.jointNames()) csv_ << ",prior_q_" << joint;
  if (realtime_) csv_ << ",lateness_ms";
  csv_ << "\n";
  csv_ << std::setprecision(6);
}

void RunRecorder::write(const predict::SimulationState& state, const Controller& controller, const StepRecord& step) {
  csv_ << state.t;
  for (Eigen::Index i = 0; i < state.q.size(); ++i) csv_ << "," << state.q[i];
  for (const double a : controller.signals().mp_activation) csv_ << "," << a;
  for (const double a : controller.signals().skill_activation) csv_ << "," << a;
  for (const double g : controller.signals().mp_g) csv_ << "," << g;
  for (int e = 0; e < scenario_.motion->numNeurons(); ++e) csv_ << "," << state.motion[e];
  csv_ << "," << step.risk << "," << step.active_reaction;
  for (const auto& pose : state.world.object_pose) {
    const Eigen::Quaterniond rotation(pose.linear());
    csv_ << "," << pose.translation().x() << "," << pose.translation().y() << "," << pose.translation().z() << "," << rotation.w()
         << "," << rotation.x() << "," << rotation.y() << "," << rotation.z();
  }
  const Eigen::Vector3d tracked = controller.tracker().initialized() ? controller.tracker().position() : Eigen::Vector3d::Constant(NAN);
  csv_ << "," << tracked.x() << "," << tracked.y() << "," << tracked.z() << "," << step.min_distance << "," << step.closest_pair << ","
       << (step.optimized ? 1 : 0) << "," << (step.block_join ? 1 : 0) << "," << step.tracking_error << "," << step.effort_ratio;
  if (prior_)
    for (Eigen::Index i = 0; i < step.prior_command->size(); ++i) csv_ << "," << (*step.prior_command)[i];
  if (realtime_) csv_ << "," << step.lateness_ms.value_or(NAN);
  csv_ << "\n";
}

}  // namespace rhomp::run
