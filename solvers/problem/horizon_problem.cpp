#include "problem/horizon_problem.hpp"

#include <algorithm>
#include <cmath>

#include <omp.h>

#include "common/input_error.hpp"
#include "motion/task_map.hpp"

namespace rhomp::problem {

double PrecisionSchedule::at(double start, double end, int t, int steps) {
  return steps <= 1 ? start : start * std::pow(end / start, static_cast<double>(t) / (steps - 1));
}

HorizonProblem::HorizonProblem(const predict::KinematicSimulator& simulator, const predict::Prediction& prior,
                               SimilarityTasks tasks, const PrecisionSchedule& schedule,
                               const robot::CollisionCostParams& collision, const robot::JointLimitCostParams& joint_limits,
                               TransitionDerivative derivative)
    : simulator_(simulator), prior_(prior), tasks_(std::move(tasks)), schedule_(schedule), collision_params_(collision),
      joint_limits_(simulator.robot(), joint_limits), derivative_(derivative), dof_(simulator.robot().dof()),
      mps_(static_cast<int>(simulator.motion().mps().size())), pairs_(static_cast<int>(simulator.collision().pairs().size())),
      transition_(simulator), kinematics_(simulator.robot().createData()), collision_data_(simulator.collision().createData()),
      frame_jacobian_(6, dof_) {
  if (prior.q.cols() < 2 || prior.states.size() != static_cast<std::size_t>(prior.q.cols()) ||
      prior.commands.size() != prior.states.size())
    throw InputError("horizon problem: the prior needs at least 2 steps with their states and commands");
  collision_params_.validate();
  residual_dimension_ = 6 * static_cast<int>(tasks_.frames.size()) + static_cast<int>(tasks_.joints.size()) + 2 * dof_ + mps_ + pairs_;
  limit_residual_.resize(dof_), limit_derivative_.resize(dof_), collision_residual_.resize(pairs_);
  collision_jacobian_.resize(pairs_, dof_);
  activation_jacobian_.resize(dof_, mps_);
  const auto threads = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  for (std::size_t w = 0; w < threads; ++w) difference_transitions_.emplace_back(simulator);
  difference_points_.assign(threads, Eigen::VectorXd(dof_ + mps_));
  difference_values_.assign(threads, Eigen::VectorXd(dof_));
  base_next_.resize(dof_);
  for (int t = 0; t < steps(); ++t) {
    simulator.robot().calcKinematics(kinematics_, prior.q.col(t));
    prior_frames_.emplace_back();
    for (const auto& [link, point] : tasks_.frames) {
      Eigen::Isometry3d pose = kinematics_.link_pose[link];
      pose.translation() = pose * point;
      prior_frames_.back().push_back(pose);
    }
  }
}

Eigen::MatrixXd HorizonProblem::priorStates() const {
  Eigen::MatrixXd states(stateDimension(), steps());
  states.topRows(dof_) = prior_.q;
  states.bottomRows(mps_) = prior_.activation;
  return states;
}

void HorizonProblem::calcResidual(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> r,
                                  Eigen::Ref<Eigen::MatrixXd> J) const {
  const robot::RobotModel& robot = simulator_.robot();
  const auto q = x.head(dof_);
  const auto a = x.tail(mps_);
  robot.calcKinematics(kinematics_, q);
  J.setZero();
  int row = 0;
  const double task = PrecisionSchedule::at(schedule_.task_start, schedule_.task_end, t, steps());
  for (std::size_t f = 0; f < tasks_.frames.size(); ++f) {  // similarity: position, then orientation
    const auto& [link, point] = tasks_.frames[f];
    const Eigen::Isometry3d& target = prior_frames_[t][f];
    const Eigen::Vector3d p = robot.pointPosition(kinematics_, link, point);
    robot.calcFrameJacobian(kinematics_, link, p, frame_jacobian_);
    r.segment<3>(row) = task * (p - target.translation());
    J.block(row, 0, 3, dof_) = task * frame_jacobian_.topRows<3>();
    row += 3;
    const Eigen::Vector3d phi = motion::rotationLog(target.linear().transpose() * kinematics_.link_pose[link].linear());
    r.segment<3>(row) = task * phi;
    J.block(row, 0, 3, dof_) = task * (motion::inverseLeftJacobian(phi) * target.linear().transpose()) * frame_jacobian_.bottomRows<3>();
    row += 3;
  }
  for (const int j : tasks_.joints) {
    r[row] = task * (q[j] - prior_.q(j, t));
    J(row++, j) = task;
  }
  const double prior = t == 0 ? schedule_.start_clamp : PrecisionSchedule::at(schedule_.prior_start, schedule_.prior_end, t, steps());
  r.segment(row, dof_) = prior * (q - prior_.q.col(t));
  J.block(row, 0, dof_, dof_).diagonal().setConstant(prior);
  row += dof_;
  r.segment(row, mps_) = prior * (a - prior_.activation.col(t));
  J.block(row, dof_, mps_, mps_).diagonal().setConstant(prior);
  row += mps_;
  joint_limits_.calcResiduals(q, limit_residual_, limit_derivative_);
  r.segment(row, dof_) = schedule_.joint_limit * limit_residual_;
  J.block(row, 0, dof_, dof_).diagonal() = schedule_.joint_limit * limit_derivative_;
  row += dof_;
  placeObjects(t);
  simulator_.collision().calcResiduals(kinematics_, collision_data_, collision_params_, collision_residual_, collision_jacobian_);
  r.segment(row, pairs_) = schedule_.collision * collision_residual_;
  J.block(row, 0, pairs_, dof_) = schedule_.collision * collision_jacobian_;
}

ObjectiveTerms HorizonProblem::calcObjectiveTerms(const Eigen::Ref<const Eigen::MatrixXd>& states) const {
  ObjectiveTerms terms;
  const int n = stateDimension(), similarity = 6 * static_cast<int>(tasks_.frames.size()) + static_cast<int>(tasks_.joints.size());
  Eigen::VectorXd r(residual_dimension_), next(n);
  Eigen::MatrixXd J(residual_dimension_, n);
  for (int t = 0; t < steps(); ++t) {
    calcResidual(t, states.col(t), r, J);  // rows: similarity, prior (q, a), joint limits, collision
    terms.similarity += 0.5 * r.head(similarity).squaredNorm();
    terms.prior += 0.5 * r.segment(similarity, n).squaredNorm();
    terms.joint_limit += 0.5 * r.segment(similarity + n, dof_).squaredNorm();
    terms.collision += 0.5 * r.tail(pairs_).squaredNorm();
    if (t + 1 == steps()) break;
    calcTransitionValue(t, states.col(t), next);
    terms.transition += 0.5 * transitionSqrtPrecision(t).cwiseProduct(states.col(t + 1) - next).squaredNorm();
  }
  return terms;
}

void HorizonProblem::calcTransition(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next,
                                    Eigen::Ref<Eigen::MatrixXd> J) const {
  const predict::SimulationState& held = prior_.states[t];
  const Eigen::VectorXd& commands = prior_.commands[t];
  transition_.calc(held, commands, x.head(dof_), x.tail(mps_), base_next_);
  next.head(dof_) = base_next_;
  next.tail(mps_) = x.tail(mps_);
  J.setZero();
  J.bottomRightCorner(mps_, mps_).setIdentity();  // a_{t+1} = a_t
  int differenced = dof_ + mps_;
  if (derivative_ == TransitionDerivative::SemiAnalytic) {
    transition_.calcActivationJacobian(x.tail(mps_), activation_jacobian_);
    J.topRightCorner(dof_, mps_) = activation_jacobian_;
    differenced = dof_;
  }
  // The rest by forward differences (the paper's choice), the columns spread over the threads.
  constexpr double h = 1e-6;
#pragma omp parallel for schedule(static) num_threads(static_cast<int>(difference_transitions_.size()))
  for (int i = 0; i < differenced; ++i) {
    const auto worker = static_cast<std::size_t>(omp_get_thread_num());
    Eigen::VectorXd& point = difference_points_[worker];
    Eigen::VectorXd& value = difference_values_[worker];
    point = x;
    point[i] += h;
    difference_transitions_[worker].calc(held, commands, point.head(dof_), point.tail(mps_), value);
    J.block(0, i, dof_, 1) = (value - base_next_) / h;
  }
}

void HorizonProblem::calcTransitionValue(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next) const {
  transition_.calc(prior_.states[t], prior_.commands[t], x.head(dof_), x.tail(mps_), base_next_);
  next.head(dof_) = base_next_;
  next.tail(mps_) = x.tail(mps_);
}

Eigen::VectorXd HorizonProblem::transitionSqrtPrecision(int) const {
  Eigen::VectorXd precision(dof_ + mps_);
  precision.head(dof_).setConstant(schedule_.transition_q);
  precision.tail(mps_).setConstant(schedule_.transition_a);
  return precision;
}

// ---- the hard-constraint form ------------------------------------------------------------------

PrecisionSchedule PrecisionSchedule::withoutCosts() const {
  PrecisionSchedule schedule = *this;
  schedule.collision = 0.0;
  schedule.joint_limit = 0.0;
  return schedule;
}

void HorizonProblem::placeObjects(int t) const {
  const predict::SimulationState& held = prior_.states[t];
  for (std::size_t o = 0; o < held.world.object_pose.size(); ++o) {
    collision_data_.object_pose[o] = held.world.object_pose[o];
    collision_data_.object_carrier[o] = held.world.carried_by[o];
  }
  predict::Transition::placeCarriedObjects(kinematics_, held, collision_data_.object_pose);
}

void HorizonProblem::stateDomain(int, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  ChainProblem::stateDomain(0, lower, upper);
  lower.tail(mps_).setZero();
  upper.tail(mps_).setOnes();
}

void HorizonProblem::stateBounds(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  if (t == 0) {
    lower.head(dof_) = upper.head(dof_) = prior_.q.col(0);
    lower.tail(mps_) = upper.tail(mps_) = prior_.activation.col(0);
    return;
  }
  lower.head(dof_) = simulator_.robot().lowerLimits();
  upper.head(dof_) = simulator_.robot().upperLimits();
  lower.tail(mps_).setZero();
  upper.tail(mps_).setOnes();
}

void HorizonProblem::calcConstraints(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> values,
                                     Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  if (t == 0) return;
  simulator_.robot().calcKinematics(kinematics_, x.head(dof_));
  placeObjects(t);
  jacobian.rightCols(mps_).setZero();
  simulator_.collision().calcDistancesAndJacobian(kinematics_, collision_data_, kDistanceCutoff, values, jacobian.leftCols(dof_));
}

}  // namespace rhomp::problem
