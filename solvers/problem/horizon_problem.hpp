#pragma once
/// @file
/// The maximum-a-posteriori problem of eq. 11 over x_t = (q_t, a_t), t = 0 .. T_h - 1, around the
/// prior of the kinematic prediction (Q, A):
///  - transition q_{t+1} = f(q_t, a_t) (exactly the MP layer's RMRC step, predict/transition.hpp)
///    and a_{t+1} = a_t, with precisions sigma_q^-2 and sigma_a^-2; df/dq by forward finite
///    differences, as the paper does, df/da by them too or semi-analytically (the default:
///    control::Rmrc::calcActivationJacobian, one back substitution per MP instead of one RMRC step);
///  - movement similarity to the prior: positions and orientations of the given frames (both
///    hands) and the given joints (the grasp joints);
///  - collision and joint-limit costs as residuals (robot/collision_model.hpp, joint_limit_cost.hpp);
///  - the prior on q and a.
/// Precision schedule of sec. III-B: cost > task > prior; task and prior precision high at t = 0
/// and falling geometrically to their end values (x_0 is thus held at the current state); cost
/// precision constant and high.

#include <utility>
#include <vector>

#include <Eigen/Core>

#include "predict/transition.hpp"
#include "problem/chain_problem.hpp"
#include "robot/joint_limit_cost.hpp"

namespace rhomp::problem {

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

enum class TransitionDerivative { FiniteDifferences, SemiAnalytic };

/// The similarity tasks: frames (link, point) whose position and orientation should stay close
/// to the prior's, and joints.
struct SimilarityTasks {
  std::vector<std::pair<int, Eigen::Vector3d>> frames;
  std::vector<int> joints;
};

/// J split by term (their sum is ChainProblem::calcObjective).
struct ObjectiveTerms {
  double transition = 0.0, similarity = 0.0, prior = 0.0, joint_limit = 0.0, collision = 0.0;
  double total() const { return transition + similarity + prior + joint_limit + collision; }
};

class HorizonProblem final : public ChainProblem {
 public:
  /// Keeps references to the simulator and the prior (they must outlive the problem).
  HorizonProblem(const predict::KinematicSimulator& simulator, const predict::Prediction& prior, SimilarityTasks tasks,
                 const PrecisionSchedule& schedule, const robot::CollisionCostParams& collision,
                 const robot::JointLimitCostParams& joint_limits,
                 TransitionDerivative derivative = TransitionDerivative::SemiAnalytic);

  int steps() const override { return static_cast<int>(prior_.q.cols()); }
  int stateDimension() const override { return dof_ + mps_; }
  int residualDimension(int) const override { return residual_dimension_; }
  void calcResidual(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> residual,
                    Eigen::Ref<Eigen::MatrixXd> jacobian) const override;
  void calcTransition(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next,
                      Eigen::Ref<Eigen::MatrixXd> jacobian) const override;
  void calcTransitionValue(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next) const override;
  Eigen::VectorXd transitionSqrtPrecision(int t) const override;

  ObjectiveTerms calcObjectiveTerms(const Eigen::Ref<const Eigen::MatrixXd>& states) const;

  /// The prior as a trajectory of states (n x T): the EKS's usual initialization.
  Eigen::MatrixXd priorStates() const;
  const predict::Prediction& prior() const { return prior_; }

  /// a in [0, 1]: the transition clips activations there, and with the prior's activations in
  /// [0, 1] projecting a onto [0, 1] raises no term of J (f sees the same a; the prior and
  /// a_{t+1} = a_t terms shrink, the projection being 1-Lipschitz).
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
  void calcConstraints(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> values,
                       Eigen::Ref<Eigen::MatrixXd> jacobian) const override;
  static constexpr double kDistanceCutoff = 0.1;  ///< [m]

 private:
  const predict::KinematicSimulator& simulator_;
  const predict::Prediction& prior_;
  SimilarityTasks tasks_;
  PrecisionSchedule schedule_;
  robot::CollisionCostParams collision_params_;
  robot::JointLimitCost joint_limits_;
  TransitionDerivative derivative_;
  int dof_, mps_, pairs_, residual_dimension_;
  std::vector<std::vector<Eigen::Isometry3d>> prior_frames_;  ///< per t, per frame: world pose of the prior

  /// Object poses of step t into collision_data_, carried ones at the link poses of kinematics_.
  void placeObjects(int t) const;

  // Work memory: the problem is evaluated by one solver thread.
  mutable predict::Transition transition_;
  /// Finite differences of f run on OpenMP threads (OMP_NUM_THREADS), each with its own workspace.
  mutable std::vector<predict::Transition> difference_transitions_;
  mutable std::vector<Eigen::VectorXd> difference_points_, difference_values_;
  mutable robot::KinematicsData kinematics_;
  mutable robot::CollisionData collision_data_;
  mutable robot::Jacobian6 frame_jacobian_;
  mutable Eigen::VectorXd limit_residual_, limit_derivative_, collision_residual_, base_next_;
  mutable Eigen::MatrixXd collision_jacobian_, activation_jacobian_;
};

}  // namespace rhomp::problem
