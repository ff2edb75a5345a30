#include "optimize/horizon_problem.hpp"

#include <cmath>

#include "common/input_error.hpp"
#include "motion/task_map.hpp"
#include "motion/world_state.hpp"

namespace rhomp::optimize {

double PrecisionSchedule::at(double start, double end, int t, int steps) {
  return steps <= 1 || start == end ? start : start * std::pow(end / start, static_cast<double>(t) / (steps - 1));
}

PrecisionSchedule PrecisionSchedule::withoutCosts() const {
  PrecisionSchedule schedule = *this;
  schedule.collision = 0.0;
  schedule.joint_limit = 0.0;
  return schedule;
}

HorizonData::HorizonData(const HorizonProblem& problem)
    : transition(problem.transition().createData()),
      kinematics(transition.workspace.kinematics),
      collision(transition.workspace.collision),
      frame_jacobian(6, problem.dof()),
      limit_residual(problem.dof()),
      limit_derivative(problem.dof()),
      distance_gradient(problem.dof()),
      distance_hessian(problem.dof(), problem.dof()),
      placed_point(problem.stateDimension()) {}

HorizonProblem::HorizonProblem(const predict::KinematicSimulator& simulator, SimilarityTasks tasks, const PrecisionSchedule& schedule,
                               const robot::CollisionCostParams& collision, const robot::JointLimitCostParams& joint_limits,
                               TransitionDerivative derivative)
    : simulator_(simulator), tasks_(std::move(tasks)), schedule_(schedule), collision_params_(collision),
      joint_limits_(simulator.robot(), joint_limits), transition_(simulator, derivative), dof_(simulator.robot().dof()),
      mps_(static_cast<int>(simulator.motion().mps().size())), pairs_(static_cast<int>(simulator.collision().pairs().size())) {
  collision_params_.validate();
  const robot::RobotModel& robot = simulator.robot();
  using Kind = HorizonTerm::Kind;
  std::vector<problem::CostTerm> costs;
  auto add = [&](HorizonTerm term, std::string name, int dimension, int first, int variables, problem::TermShape shape,
                 problem::TermActivation activation = problem::TermActivation::Quadratic) {
    terms_.push_back(term);
    costs.push_back({std::move(name), dimension, first, variables, shape, activation, 0});
  };
  const PrecisionSchedule& s = schedule_;
  for (std::size_t f = 0; f < tasks_.frames.size(); ++f)
    add({Kind::FramePose, static_cast<int>(f), s.task_start, s.task_end},
        "similarity " + robot.description().links[tasks_.frames[f].first].name, 6, 0, dof_, problem::TermShape::Dense);
  for (const int j : tasks_.joints)
    add({Kind::Joint, j, s.task_start, s.task_end}, "similarity " + robot.jointNames()[j], 1, j, 1, problem::TermShape::Diagonal);
  add({Kind::PriorQ, -1, s.prior_start, s.prior_end}, "prior q", dof_, 0, dof_, problem::TermShape::Diagonal);
  add({Kind::PriorA, -1, s.prior_start, s.prior_end}, "prior a", mps_, dof_, mps_, problem::TermShape::Diagonal);
  // The costs as activations of q and of the pair distances (their own curvature, not Gauss-Newton
  // of sqrt(2 c): that overstates it near contact and in penetration, where c is linear).
  if (s.joint_limit > 0.0)
    add({Kind::JointLimit, -1, s.joint_limit, s.joint_limit}, "joint limit", dof_, 0, dof_, problem::TermShape::Diagonal,
        problem::TermActivation::Elementwise);
  if (s.collision > 0.0 && pairs_ > 0)
    add({Kind::Collision, -1, s.collision, s.collision}, "collision", pairs_, 0, dof_, problem::TermShape::Dense,
        problem::TermActivation::Elementwise);
  setCostTerms(std::move(costs));
  transition_precision_.resize(dof_ + mps_);
  transition_precision_.head(dof_).setConstant(s.transition_q);
  transition_precision_.tail(mps_).setConstant(s.transition_a);
}

HorizonProblem::HorizonProblem(const predict::KinematicSimulator& simulator, const predict::Prediction& prior, SimilarityTasks tasks,
                               const PrecisionSchedule& schedule, const robot::CollisionCostParams& collision,
                               const robot::JointLimitCostParams& joint_limits, TransitionDerivative derivative)
    : HorizonProblem(simulator, std::move(tasks), schedule, collision, joint_limits, derivative) {
  setPrior(prior);
}

void HorizonProblem::setPrior(const predict::Prediction& prior) {
  const int T = static_cast<int>(prior.q.cols());
  if (T < 2 || prior.q.rows() != dof_ || prior.activation.rows() != mps_ || prior.activation.cols() != T ||
      prior.states.size() != static_cast<std::size_t>(T) || prior.commands.size() != prior.states.size())
    throw InputError("horizon problem: the prior needs at least 2 steps with their states, commands and activations");
  prior_ = &prior;
  const int blend = std::min(prior.join_steps, T - 1);
  join_precision_.resize(static_cast<std::size_t>(std::max(blend, 0)), transition_precision_);
  for (int t = 0; t < blend; ++t)
    join_precision_[t].head(dof_) = transition_precision_.head(dof_) * std::sqrt(static_cast<double>(blend) / (t + 1));
  const robot::RobotModel& robot = simulator_.robot();
  robot::KinematicsData kinematics = robot.createData();
  prior_frames_.resize(T);
  for (int t = 0; t < T; ++t) {
    robot.calcKinematics(kinematics, prior.q.col(t));
    prior_frames_[t].clear();
    for (const auto& [link, point] : tasks_.frames) {
      Eigen::Isometry3d pose = kinematics.link_pose[link];
      pose.translation() = pose * point;
      prior_frames_[t].push_back(pose);
    }
  }
}

Eigen::MatrixXd HorizonProblem::priorStates() const {
  Eigen::MatrixXd states(stateDimension(), steps());
  states.topRows(dof_) = prior_->q;
  states.bottomRows(mps_) = prior_->activation;
  return states;
}

std::unique_ptr<problem::ChainData> HorizonProblem::createData() const {
  auto data = std::make_unique<HorizonData>(*this);
  initData(*data);
  return data;
}

void HorizonProblem::placeRobotAndObjects(HorizonData& d, int t, const Eigen::Ref<const Eigen::VectorXd>& q) const {
  simulator_.robot().calcKinematics(d.kinematics, q);
  const predict::SimulationState& held = prior_->states[t];
  motion::placeObjects(held.world, d.collision);
  Transition::placeCarriedObjects(d.kinematics, held, d.collision.object_pose);
}

void HorizonProblem::evaluateCost(HorizonData& d, int t, const Eigen::Ref<const Eigen::VectorXd>& x, bool derivatives) const {
  const robot::RobotModel& robot = simulator_.robot();
  const robot::CollisionModel& collision = simulator_.collision();
  const auto q = x.head(dof_);
  const auto a = x.tail(mps_);
  placeRobotAndObjects(d, t, q);
  d.placed_step = t;
  d.placed_point = x;
  d.placed_distances = false;
  const int T = steps();
  for (std::size_t k = 0; k < terms_.size(); ++k) {
    const HorizonTerm& term = terms_[k];
    const problem::CostTerm& layout = costTerms()[k];
    auto r = d.residual.segment(layout.offset, layout.dimension);
    Eigen::MatrixXd& J = d.term_jacobian[k];
    const bool prior_term = term.kind == HorizonTerm::Kind::PriorQ || term.kind == HorizonTerm::Kind::PriorA;
    const double w = prior_term && t == 0 ? schedule_.start_clamp : PrecisionSchedule::at(term.start, term.end, t, T);
    switch (term.kind) {
      case HorizonTerm::Kind::FramePose: {  // sec. III-A similarity: position, then the rotation log against the prior's
        const auto& [link, point] = tasks_.frames[term.index];
        const Eigen::Isometry3d& target = prior_frames_[t][term.index];
        const Eigen::Vector3d p = robot.pointPosition(d.kinematics, link, point);
        const Eigen::Vector3d phi = motion::rotationLog(target.linear().transpose() * d.kinematics.link_pose[link].linear());
        r.head<3>() = w * (p - target.translation());
        r.tail<3>() = w * phi;
        if (!derivatives) break;
        robot.calcFrameJacobian(d.kinematics, link, p, d.frame_jacobian);
        J.topRows<3>() = w * d.frame_jacobian.topRows<3>();
        J.bottomRows<3>().noalias() = (w * motion::inverseLeftJacobian(phi) * target.linear().transpose()) * d.frame_jacobian.bottomRows<3>();
        break;
      }
      case HorizonTerm::Kind::Joint:
        r[0] = w * (q[term.index] - prior_->q(term.index, t));
        J(0, 0) = w;
        break;
      case HorizonTerm::Kind::PriorQ:
        r = w * (q - prior_->q.col(t));
        J.col(0).setConstant(w);
        break;
      case HorizonTerm::Kind::PriorA:
        r = w * (a - prior_->activation.col(t));
        J.col(0).setConstant(w);
        break;
      case HorizonTerm::Kind::JointLimit: {  // sec. III-A joint limits (H of eq. 2): r = q, a_i = w^2 c_i(q_i)
        joint_limits_.calcResiduals(q, d.limit_residual, d.limit_derivative);  // c_i = rho_i^2 / 2
        r = q;
        d.activation[k] = (0.5 * w * w) * d.limit_residual.cwiseAbs2();
        if (!derivatives) break;
        J.col(0).setOnes();
        joint_limits_.calcWithGradientAndHessian(q, d.activation_gradient[k], d.activation_hessian[k]);
        d.activation_gradient[k] *= w * w;
        d.activation_hessian[k] *= w * w;
        break;
      }
      case HorizonTerm::Kind::Collision: {  // sec. III-A collisions (H of eq. 2): r_p = d_p, a_p = w^2 c(d_p) within the margin
        if (derivatives)
          collision.calcDistancesAndJacobian(d.kinematics, d.collision, collision_params_.margin, r, J);
        else
          collision.calcDistances(d.kinematics, d.collision, collision_params_.margin);
        d.placed_distances = true;
        for (int p = 0; p < pairs_; ++p) {
          const robot::PairDistance& pair = d.collision.pair[p];
          const bool costs = pair.exact && pair.distance <= collision_params_.margin;
          r[p] = costs ? pair.distance : 0.0;  // the pairs beyond the margin: no residual, no row
          d.activation[k][p] = costs ? w * w * robot::CollisionModel::pairCost(pair.distance, collision_params_) : 0.0;
          if (!derivatives) continue;
          if (!costs && pair.exact) J.row(p).setZero();
          d.activation_gradient[k][p] = costs ? w * w * robot::CollisionModel::pairCostDerivative(pair.distance, collision_params_) : 0.0;
          d.activation_hessian[k][p] = costs ? w * w * robot::CollisionModel::pairCostSecondDerivative(pair.distance, collision_params_) : 0.0;
        }
        break;
      }
    }
  }
}

void HorizonProblem::calcCost(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const {
  evaluateCost(static_cast<HorizonData&>(data), t, x, false);
}

void HorizonProblem::calcCostDiff(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const {
  evaluateCost(static_cast<HorizonData&>(data), t, x, true);
}

void HorizonProblem::reusePlacement(HorizonData& d, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const bool placed = d.placed_step == t && d.placed_point == x;
  d.transition.kinematics_ready = placed;
  d.transition.distances_ready = placed && d.placed_distances &&
                                 collision_params_.margin >= simulator_.rmrc().collisionParams().margin;
  d.placed_step = -1;  // the transition moves the workspace (finite differences) or recomputes the distances
}

/// The prediction's join blend at t (data of the prior: no derivative), and a_{t+1} = a_t.
void HorizonProblem::addJoinBlend(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd& next) const {
  if (prior_->join_offset.cols() > t) next.head(dof_) += prior_->join_offset.col(t);
  next.tail(mps_) = x.tail(mps_);
}

void HorizonProblem::calcTransition(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const {
  // eq. 11: (q_{t+1}, a_{t+1}) = (f(a_t, q_t), a_t) + noise, f the RMRC step of eq. 2-3.
  HorizonData& d = static_cast<HorizonData&>(data);
  reusePlacement(d, t, x);
  transition_.calc(d.transition, prior_->states[t], prior_->commands[t], x.head(dof_), x.tail(mps_), d.next.head(dof_));
  addJoinBlend(t, x, d.next);
}

void HorizonProblem::calcTransitionDiff(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const {
  HorizonData& d = static_cast<HorizonData&>(data);
  reusePlacement(d, t, x);
  transition_.calcDiff(d.transition, prior_->states[t], prior_->commands[t], x.head(dof_), x.tail(mps_), d.next.head(dof_),
                       d.transition_jacobian.leftCols(dof_), d.transition_jacobian.rightCols(mps_));
  addJoinBlend(t, x, d.next);
}

void HorizonProblem::addCostCurvature(problem::ChainData& data, int, Eigen::Ref<Eigen::MatrixXd> hessian) const {
  HorizonData& d = static_cast<HorizonData&>(data);
  const robot::CollisionModel& collision = simulator_.collision();
  for (std::size_t k = 0; k < terms_.size(); ++k) {
    if (terms_[k].kind != HorizonTerm::Kind::Collision) continue;
    for (int p = 0; p < pairs_; ++p) {
      const double slope = d.activation_gradient[k][p];  // w^2 c'(d_p), 0 beyond the margin
      if (slope == 0.0) continue;
      collision.calcDistanceHessian(d.kinematics, d.collision, p, d.distance_gradient, d.distance_hessian);
      hessian.topLeftCorner(dof_, dof_) += slope * d.distance_hessian;
    }
  }
}

void HorizonProblem::addTransitionCurvature(problem::ChainData& data, int, const Eigen::Ref<const Eigen::VectorXd>& v,
                                            Eigen::Ref<Eigen::MatrixXd> hessian) const {
  transition_.addActivationCurvature(static_cast<HorizonData&>(data).transition, v, hessian.bottomRightCorner(mps_, mps_));
}

// ---- the domain and the hard-constraint form -----------------------------------------------------

void HorizonProblem::stateDomain(int, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  ChainProblem::stateDomain(0, lower, upper);
  lower.tail(mps_).setZero();
  upper.tail(mps_).setOnes();
}

void HorizonProblem::stateBounds(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  if (t == 0) {
    lower.head(dof_) = upper.head(dof_) = prior_->q.col(0);
    lower.tail(mps_) = upper.tail(mps_) = prior_->activation.col(0);
    return;
  }
  lower.head(dof_) = simulator_.robot().lowerLimits();
  upper.head(dof_) = simulator_.robot().upperLimits();
  lower.tail(mps_).setZero();
  upper.tail(mps_).setOnes();
}

void HorizonProblem::calcConstraints(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                     Eigen::Ref<Eigen::VectorXd> values, Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  if (t == 0) return;
  HorizonData& d = static_cast<HorizonData&>(data);
  placeRobotAndObjects(d, t, x.head(dof_));
  d.placed_step = -1;  // its distances have another cutoff
  jacobian.rightCols(mps_).setZero();
  simulator_.collision().calcDistancesAndJacobian(d.kinematics, d.collision, kDistanceCutoff, values, jacobian.leftCols(dof_));
}

int HorizonProblem::countNonsmoothPairs(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const {
  HorizonData& d = static_cast<HorizonData&>(data);
  placeRobotAndObjects(d, t, x.head(dof_));
  d.placed_step = -1;  // its distances have another cutoff
  const robot::CollisionModel& collision = simulator_.collision();
  const double margin = std::max(collision_params_.margin, simulator_.rmrc().collisionParams().margin);
  collision.calcDistances(d.kinematics, d.collision, margin);
  return collision.countApproximateHessians(d.kinematics, d.collision, margin);
}

}  // namespace rhomp::optimize
