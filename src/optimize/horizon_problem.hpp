#pragma once
/// @file
/// The maximum-a-posteriori problem of eq. 11 over x_t = (q_t, a_t), t = 0 .. T_h - 1, around the
/// prior of the kinematic prediction (Q, A):
///  - transition q_{t+1} = f(q_t, a_t) + b_t (exactly the MP layer's RMRC step,
///    optimize/transition.hpp, and b_t the prior's join blend, Prediction::join_offset: the
///    block's first steps continue the velocity of the block before, KinematicSimulator::
///    startJoinBlend) and a_{t+1} = a_t (the carried part of the state), with precisions
///    sigma_q^-2, sigma_a^-2;
///  - a named sum of state-cost terms (their residuals whitened by their precision schedules):
///      "similarity <link>"   6D pose of a frame against the prior's (position, then rotation log)
///      "similarity <joint>"  a joint against the prior's (the grasp joints)
///      "prior q", "prior a"  the prior itself
///      "joint limit"         robot/joint_limit_cost.hpp as residuals
///      "collision"           robot/collision_model.hpp as residuals, one per pair
/// Precision schedule of sec. III-B: cost > task > prior; task and prior precision high at t = 0
/// and falling geometrically to their end values (x_0 is thus held at the current state); cost
/// precision constant and high.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "optimize/transition.hpp"
#include "problem/chain_problem.hpp"
#include "robot/joint_limit_cost.hpp"

namespace rhomp::optimize {

/// Square roots of the precisions (1 / sigma) of each term.
struct PrecisionSchedule {
  double transition_q = 300.0;   ///< [1/rad]
  double transition_a = 10.0;
  double task_start = 100.0;     ///< similarity at t = 0 ...
  double task_end = 3.0;         ///< ... and at t = T - 1 [1/m, 1/rad]
  double prior_start = 100.0;
  double prior_end = 0.3;
  double start_clamp = 1e4;      ///< prior at t = 0: x_0 is the state the block starts from
  double collision = 10.0;       ///< multiplies the collision residuals
  double joint_limit = 10.0;     ///< multiplies the joint-limit residuals
  /// start * (end / start)^(t / (T - 1))
  static double at(double start, double end, int t, int steps);
  /// The schedule of the hard-constraint form: collision and joint-limit costs off (they are
  /// constraints there, HorizonProblem::calcConstraints and stateBounds).
  PrecisionSchedule withoutCosts() const;
};

/// The similarity tasks: frames (link, point) whose position and orientation should stay close
/// to the prior's, and joints.
struct SimilarityTasks {
  std::vector<std::pair<int, Eigen::Vector3d>> frames;
  std::vector<int> joints;
};

/// One term of the state cost: its kind, what it is about (frame or joint index) and its weight
/// over the horizon, start * (end / start)^(t / (T - 1)) (the prior terms: start_clamp at t = 0).
struct HorizonTerm {
  enum class Kind { FramePose, Joint, PriorQ, PriorA, JointLimit, Collision };
  Kind kind = Kind::PriorQ;
  int index = -1;
  double start = 1.0, end = 1.0;
};

class HorizonProblem;

/// Work memory of one evaluator of a HorizonProblem.
struct HorizonData final : problem::ChainData {
  explicit HorizonData(const HorizonProblem& problem);
  HorizonData(const HorizonData&) = delete;
  TransitionData transition;
  /// The transition's: a cost evaluated at x_t leaves the robot and the objects placed (and the
  /// collision distances computed) for the transition of the same x_t.
  robot::KinematicsData& kinematics;
  robot::CollisionData& collision;
  robot::Jacobian6 frame_jacobian;
  Eigen::VectorXd limit_residual, limit_derivative;
  Eigen::VectorXd distance_gradient;  ///< of one pair (addCostCurvature)
  Eigen::MatrixXd distance_hessian;
  int placed_step = -1;          ///< t and x of the last cost evaluation (-1: none since)
  Eigen::VectorXd placed_point;
  bool placed_distances = false;  ///< it computed the distances (cutoff: the collision margin)
};

class HorizonProblem final : public problem::ChainProblem {
 public:
  /// Keeps a reference to the simulator (it must outlive the problem). Terms whose precision is 0
  /// are left out (the hard form's costs).
  HorizonProblem(const predict::KinematicSimulator& simulator, SimilarityTasks tasks, const PrecisionSchedule& schedule,
                 const robot::CollisionCostParams& collision, const robot::JointLimitCostParams& joint_limits,
                 TransitionDerivative derivative = TransitionDerivative::Exact);
  /// The same, around `prior`.
  HorizonProblem(const predict::KinematicSimulator& simulator, const predict::Prediction& prior, SimilarityTasks tasks,
                 const PrecisionSchedule& schedule, const robot::CollisionCostParams& collision,
                 const robot::JointLimitCostParams& joint_limits, TransitionDerivative derivative = TransitionDerivative::Exact);

  /// The prior of the next solve (it must outlive its use: the problem keeps a reference). For a
  /// receding horizon one problem serves every block, so that solvers keep their workspaces.
  void setPrior(const predict::Prediction& prior);
  const predict::Prediction& prior() const { return *prior_; }
  /// The prior as a trajectory of states (n x T): the EKS's usual initialization.
  Eigen::MatrixXd priorStates() const;

  int steps() const override { return prior_ ? static_cast<int>(prior_->q.cols()) : 0; }
  int stateDimension() const override { return dof_ + mps_; }
  int carriedDimension() const override { return mps_; }
  int dof() const { return dof_; }
  const std::vector<HorizonTerm>& terms() const { return terms_; }
  const Transition& transition() const { return transition_; }

  std::unique_ptr<problem::ChainData> createData() const override;
  void calcCost(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  void calcCostDiff(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  void calcTransition(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  void calcTransitionDiff(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  /// sigma_q^-1, sigma_a^-1; over the prior's join blend (its first Prediction::join_steps = K
  /// steps) sigma_q^-1 sqrt(K / (t + 1)): the EKS's departure from the blended MP step may grow
  /// linearly over the blend instead of at once (continuity in velocity at the join).
  const Eigen::VectorXd& transitionSqrtPrecision(int t) const override {
    return t < static_cast<int>(join_precision_.size()) ? join_precision_[t] : transition_precision_;
  }
  /// The exact curvature of f in the activations (their block of the Hessian): the RMRC step is
  /// rational in a (W = diag(a) inside N^-1), the part of f that Gauss-Newton models worst.
  /// The collision term's: sum_p w^2 c'(d_p) Hess d_p (CollisionModel::calcDistanceHessian).
  void addCostCurvature(problem::ChainData& data, int t, Eigen::Ref<Eigen::MatrixXd> hessian) const override;
  void addTransitionCurvature(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& v,
                              Eigen::Ref<Eigen::MatrixXd> hessian) const override;

  /// a in [0, 1]: the MP layer's activations live there, and f uses them as given.
  void stateDomain(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const override;
  /// The hard-constraint form (solvers/ipopt, Formulation::Hard). Bounds: x_0 fixed to the prior
  /// (the current state); for t > 0 the joint limits on q (continuous joints unbounded) and
  /// a in [0, 1].
  void stateBounds(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const override;
  /// One signed distance per collision pair, d_p(q_t) >= 0, for t > 0 (x_0 is fixed, so its
  /// distances are data, not constraints).
  int constraintDimension(int t) const override { return t == 0 ? 0 : pairs_; }
  /// d_p and dd_p/dx = (n^T (J_a - J_b), 0): pairs whose bounding volumes are farther apart than
  /// kDistanceCutoff report that lower bound with a zero gradient (they cannot be active).
  void calcConstraints(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x,
                       Eigen::Ref<Eigen::VectorXd> values, Eigen::Ref<Eigen::MatrixXd> jacobian) const override;
  static constexpr double kDistanceCutoff = 0.1;  ///< [m]

  /// Pairs within the collision margin (of the cost or of the RMRC step, the larger) at x_t whose
  /// distance is not twice differentiable there (robot::PairDistance::hessian_exact false:
  /// parallel nearest features, a feature switch, penetration other than capsule pairs, meshes).
  /// There the transition f of eq. 11 (whose null space carries the distance gradient) has a
  /// kink, and a Newton-type solver whose optimum lies on one cannot converge to a tight tolerance.
  int countNonsmoothPairs(problem::ChainData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const;

 private:
  /// Residuals (and with `derivatives` their Jacobians) of every term at t.
  void evaluateCost(HorizonData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x, bool derivatives) const;
  /// Kinematics at q and the object poses of step t, carried ones at the link poses.
  void placeRobotAndObjects(HorizonData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// next += the prior's join blend at t (Prediction::join_offset); next's activations = x's.
  void addJoinBlend(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd& next) const;
  /// Tells the transition of (t, x) whether the last cost evaluation placed the robot there.
  void reusePlacement(HorizonData& data, int t, const Eigen::Ref<const Eigen::VectorXd>& x) const;

  const predict::KinematicSimulator& simulator_;
  const predict::Prediction* prior_ = nullptr;
  SimilarityTasks tasks_;
  PrecisionSchedule schedule_;
  robot::CollisionCostParams collision_params_;
  robot::JointLimitCost joint_limits_;
  Transition transition_;
  int dof_, mps_, pairs_;
  std::vector<HorizonTerm> terms_;
  Eigen::VectorXd transition_precision_;
  std::vector<Eigen::VectorXd> join_precision_;  ///< per t < the prior's join_steps
  std::vector<std::vector<Eigen::Isometry3d>> prior_frames_;  ///< per t, per frame: world pose of the prior
};

}  // namespace rhomp::optimize
