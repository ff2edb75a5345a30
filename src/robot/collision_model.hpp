#pragma once
/// @file
/// Collision model on FCL: the robot's collision shapes (from the URDF), the environment objects
/// (from a scene), the list of pairs to check, signed distances with nearest points, and the
/// collision cost of the paper's reference [19] with its analytic gradient.
///
/// Cost per pair, with distance d, margin d_l (the notes' d_limit), slope s and weight w:
///   c(d) = 0                              for d > d_l
///        = w s / d_l^2 (d - d_l)^2        for 0 < d <= d_l
///        = w (s - 2 s d / d_l)            for d <= 0   (linear into penetration, C1 at 0)
/// Gradient: dc/dq = c'(d) n^T (J_a(p_a) - J_b(p_b)), n the unit normal from body b to body a at
/// the nearest points p_a, p_b, J the point Jacobians. Distances: FCL's analytic capsule distance
/// for sphere/capsule pairs (signed), rhomp's exact segment-box distance for sphere/capsule
/// against box, FCL's GJK (to 1e-12 m) for the rest. Exact for separated pairs and for
/// penetrating sphere/capsule pairs; for other penetrating pairs the points come
/// from FCL's contact position (MPR), so the rotational part of the gradient is approximate
/// (seen: within about 10 % for a capsule in a tilted box); its direction still pushes them apart.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "robot/robot_model.hpp"
#include "robot/shape.hpp"

namespace rhomp::robot {

/// An object of the scene (table, cup, obstacle, a tracked hand), placed in the world.
struct EnvironmentObject {
  std::string name;
  Shape shape;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

/// Which pairs the model checks.
struct CollisionPairOptions {
  /// Never checked: shapes on one link, or on links joined by fixed joints (their distance is constant).
  /// Optionally excluded: links joined by one movable joint.
  bool exclude_adjacent = true;
  /// Self pairs closer than `touching_distance` at the home configuration are excluded.
  bool exclude_touching_at_home = true;
  double touching_distance = 1e-3;
  /// Home configuration for that test; empty means RobotModel::homeConfiguration().
  Eigen::VectorXd home;
  /// Robot-environment pairs (every robot shape against every object).
  bool include_environment = true;
  /// Further pairs to leave out, by link or object names.
  std::vector<std::pair<std::string, std::string>> excluded;
  /// Objects that are in the world (their poses are tracked) but in no pair, e.g. a human hand.
  std::vector<std::string> objects_without_pairs;
  /// Objects the robot may carry (a grasped cup): also paired with the other objects, and moved
  /// with the carrying link in the gradient (CollisionData::object_carrier).
  std::vector<std::string> carriable_objects;
};

struct CollisionCostParams {
  double margin = 0.05;  ///< d_l [m]: pairs farther apart cost nothing
  double slope = 1.0;    ///< s
  double weight = 1.0;   ///< w
  /// Throws InputError unless margin > 0 and slope, weight >= 0 (all finite).
  void validate() const;
};

/// One collision shape, attached to a robot link (link >= 0) or to an environment object.
struct CollisionShape {
  std::string name;
  int link = -1;
  int object = -1;
  Shape shape;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< link or object frame -> shape frame
  /// Bounding volumes in the shape frame, both centred at bound_center: a sphere and a box
  /// (half extents). They give the cheap lower bound that skips pairs beyond the cutoff.
  Eigen::Vector3d bound_center = Eigen::Vector3d::Zero();
  double bound_radius = 0.0;
  Eigen::Vector3d bound_half_extents = Eigen::Vector3d::Zero();
};

/// A pair of shape indices: `a` a robot shape and `b` a robot or object shape, or `a` a carriable
/// object and `b` another object.
struct CollisionPair {
  int a = -1;
  int b = -1;
};

struct PairDistance {
  double distance = 0.0;                              ///< signed: negative in penetration
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();  ///< nearest points, world frame
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, from b to a: the direction that increases d
  bool exact = false;  ///< false: only a lower bound from bounding volumes (pair beyond the cutoff)
};

/// Workspace of a CollisionModel. Object poses are inputs the caller may change between steps.
struct CollisionData {
  std::vector<Eigen::Isometry3d> object_pose;  ///< per environment object
  std::vector<int> object_carrier;             ///< per object: the link carrying it, -1 if none
  std::vector<Eigen::Isometry3d> shape_pose;   ///< per shape, world frame
  std::vector<PairDistance> pair;              ///< per pair
  /// Pairs of the last calcDistances that went through FCL's GJK (box or cylinder with anything
  /// but a sphere/capsule-box pair): each costs a few microseconds and two small heap objects
  /// inside FCL (GJKInitializer::createGJKObject).
  int gjk_queries = 0;
};

class CollisionModel {
 public:
  /// Keeps a reference to `robot`, which must outlive this model. Throws InputError for a
  /// collision mesh that cannot be read and for excluded pairs that name unknown links or objects.
  CollisionModel(const RobotModel& robot, std::vector<EnvironmentObject> environment = {},
                 const CollisionPairOptions& options = {});
  CollisionModel(CollisionModel&&) noexcept;
  ~CollisionModel();

  const RobotModel& robot() const { return *robot_; }
  const std::vector<CollisionShape>& shapes() const { return shapes_; }
  const std::vector<CollisionPair>& pairs() const { return pairs_; }
  const std::vector<EnvironmentObject>& environment() const { return environment_; }
  int numSelfPairs() const { return num_self_pairs_; }
  /// "link_a/link_b" or "link/object", for tables and messages.
  std::string pairName(int pair) const;
  /// Index of an environment object; throws InputError if unknown.
  int objectIndex(const std::string& name) const;

  CollisionData createData() const;

  /// World poses of all shapes from the kinematics and the object poses in `data`.
  void calcShapePoses(const KinematicsData& kinematics, CollisionData& data) const;
  /// Signed distance and nearest points of every pair whose bounding volumes are closer than
  /// `cutoff`; the others get exact = false and a lower bound (the larger of the distances from
  /// each bounding sphere to the other shape's bounding box). Calls calcShapePoses.
  void calcDistances(const KinematicsData& kinematics, CollisionData& data,
                     double cutoff = std::numeric_limits<double>::infinity()) const;
  /// Sum of the pair costs (header comment). Calls calcDistances with cutoff = margin, which is
  /// exact for the cost: pairs beyond the margin cost nothing.
  double calcCost(const KinematicsData& kinematics, CollisionData& data, const CollisionCostParams& params) const;
  /// The same and its gradient with respect to q (`gradient` is overwritten, size dof).
  double calcCostAndGradient(const KinematicsData& kinematics, CollisionData& data, const CollisionCostParams& params,
                             Eigen::Ref<Eigen::VectorXd> gradient) const;

  /// The cost as residuals, c = 1/2 sum_p rho_p^2, for least-squares solvers:
  ///   rho(d) = sqrt(2 w s) (d_l - d) / d_l on (0, d_l], sqrt(2 w s (1 - 2 d / d_l)) for d <= 0, 0 beyond;
  /// C1 at 0 and d_l. `jacobian` (pairs x dof) rows are rho'(d) n^T (J_a - J_b).
  void calcResiduals(const KinematicsData& kinematics, CollisionData& data, const CollisionCostParams& params,
                     Eigen::Ref<Eigen::VectorXd> residual, Eigen::Ref<Eigen::MatrixXd> jacobian) const;

  /// Signed distances d_p of all pairs and their gradients, rows dd_p/dq = n^T (J_a(p_a) - J_b(p_b))
  /// (pairs x dof): the hard-constraint form d_p >= 0. Pairs beyond `cutoff` get the lower bound
  /// of calcDistances and a zero row.
  void calcDistancesAndJacobian(const KinematicsData& kinematics, CollisionData& data, double cutoff,
                                Eigen::Ref<Eigen::VectorXd> distance, Eigen::Ref<Eigen::MatrixXd> jacobian) const;

  static double pairCost(double distance, const CollisionCostParams& params);
  static double pairCostDerivative(double distance, const CollisionCostParams& params);

 private:
  void buildPairs(const CollisionPairOptions& options);
  void calcPairDistance(int pair, CollisionData& data) const;
  /// Sphere/capsule against box, exact; false when they touch or penetrate.
  bool calcCapsuleBoxDistance(int pair, CollisionData& data) const;
  /// FCL: GJK for the distance, the contact query (MPR) in penetration.
  void calcGeneralPairDistance(int pair, CollisionData& data) const;
  void setNormalFromPoints(int pair, CollisionData& data) const;
  /// Adds scale * dd_p/dq to `row` (the distance of pair p from the last calcDistances).
  void addDistanceGradient(const KinematicsData& kinematics, const CollisionData& data, int pair, double scale,
                           Eigen::Ref<Eigen::VectorXd, 0, Eigen::InnerStride<>> row) const;

  const RobotModel* robot_;
  std::vector<EnvironmentObject> environment_;
  std::vector<CollisionShape> shapes_;
  std::vector<CollisionPair> pairs_;
  int num_self_pairs_ = 0;
  struct Geometry;  ///< FCL geometries, kept out of this header
  std::unique_ptr<Geometry> geometry_;
};

}  // namespace rhomp::robot
