#pragma once
/// @file
/// Collision model on FCL: the robot's collision shapes (from the URDF), the environment objects
/// (from a scene), the list of pairs to check, signed distances with nearest points, and the
/// collision cost of the paper's reference [19] with its analytic gradient and Hessian.
///
/// Cost per pair, with distance d, margin d_l (the notes' d_limit), slope s, weight w and
/// u = (d_l - d) / d_l:
///   c(d) = 0                              for d > d_l
///        = w s u^3 (2 - u)                for 0 < d <= d_l
///        = w s (1 - 2 d / d_l)            for d <= 0   (linear into penetration)
/// c, c', c'' vanish at d_l; at 0 both branches give c = w s, c' = -2 w s / d_l, c'' = 0: the cost
/// is C2 in d (c'' = 12 w s u (1 - u) / d_l^2 inside), so the RMRC step that carries its gradient
/// (eq. 2) is C1 wherever the distances are differentiable. The reactive MP layer uses the same shape.
/// Gradient: dc/dq = c'(d) n^T (J_a(p_a) - J_b(p_b)), n the unit normal from body b to body a at
/// the nearest points p_a, p_b, J the point Jacobians. Hessian: c''(d) grad d grad d^T + c'(d) Hess d,
/// Hess d from contact kinematics (calcDistanceHessian). Distances: FCL's analytic capsule distance
/// for sphere/capsule pairs (signed), rhomp's exact segment-box distance for sphere/capsule
/// against box, FCL's GJK (to 1e-12 m) for the rest, with the nearest points of a cylinder or box
/// against a capsule, cylinder or box polished by Newton's method on the nearest features (GJK's
/// points are off by 1e-8 .. 1e-5 m on a cylinder's rim or side, which shows in finite
/// differences of the gradient). Exact for separated pairs and for penetrating sphere/capsule
/// pairs (up to GJK where polishing does not apply: parallel features, meshes); for other
/// penetrating pairs the points come from FCL's contact position (MPR), so the rotational part
/// of the gradient is approximate (seen: within about 10 % for a capsule in a tilted box); its
/// direction still pushes them apart. With CollisionPairOptions::smoothing, pairs of primitives
/// are rounded (smooth_convex.hpp): those nearest points start Newton's method on the rounded
/// bodies, whose distance, points and Hessian are exact and smooth in every pose (separated or
/// penetrating); no parallel-feature kinks, no feature switches.

#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "robot/mesh_loader.hpp"
#include "robot/robot_model.hpp"
#include "robot/shape.hpp"

namespace rhomp::robot {

/// An object of the scene (table, cup, obstacle, a tracked hand), placed in the world.
struct EnvironmentObject {
  std::string name;
  Shape shape;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

/// How a mesh's distance is computed: GJK on its convex hull (fast; concave parts are filled in),
/// simplified to the vertices more than CollisionPairOptions::hull_tolerance above its facets and
/// grown by how far the others lie outside (about that tolerance), so that distances stay
/// conservative; or exactly on its triangles (a BVH; slower by about the triangle count's
/// logarithm and not C1 across triangle edges).
enum class MeshCollision { ConvexHull, Exact };

/// Which pairs the model checks, and how.
struct CollisionPairOptions {
  MeshCollision meshes = MeshCollision::ConvexHull;
  double hull_tolerance = 1e-3;  ///< [m] of the hull simplification (0: the full hull, no growth)
  /// false: no pairs at all (the shapes are still placed, e.g. for drawing): no collision avoidance.
  bool enabled = true;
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
  /// > 0 [m]: self pairs that cannot come closer than this anywhere in the joint ranges are left
  /// out (certified, see pair_pruning.cpp; pairs moved by up to 3 joints). The collision margin:
  /// such pairs never cost anything. 0: no pruning.
  double prune_beyond = 0.0;
  /// > 0 [m]: boxes, cylinders and capsules are rounded into strictly convex bodies
  /// (smooth_convex.hpp) for every pair of primitives, so that their distance is smooth in the
  /// poses (no kinks where faces, edges or segments lie parallel); the bodies grow by at most
  /// 3 (box), 2 (cylinder) or 1 (capsule) times this. 0: the exact primitives. Meshes are never
  /// rounded.
  double smoothing = 0.0;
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
  /// A mesh shape's triangles as collision uses them (its convex hull, or the mesh itself), in
  /// the shape frame, for drawing; empty for primitives.
  std::shared_ptr<const TriangleMesh> triangles;
  /// [m] a simplified hull (convex_hull.hpp) is taken grown by this: its distances are conservative.
  double inflation = 0.0;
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
  /// Set by calcDistanceHessian (and calcCostGradientAndHessian for the pairs within the margin):
  /// false when Hess d is approximate: a mesh, a penetrating pair other than sphere/capsule
  /// against sphere/capsule, a nearest point within 1e-7 m (or a normal within 1e-7 rad) of a
  /// feature switch (segment parameter at its clamp, box point at an edge of a face, ...), or
  /// non-unique nearest points (parallel faces or segments) that a motion can tilt (a kink), or
  /// `unpolished` points.
  bool hessian_exact = false;
  /// GJK's nearest points were kept where they are polished otherwise (the polish failed; not for
  /// parallel features, whose nearest points are all equally good): off by up to 1e-5 m, so that
  /// the gradient, and the transition of eq. 11 with it, jumps between nearby configurations.
  /// Also set when the Newton iteration of a rounded pair (CollisionPairOptions::smoothing) did
  /// not converge.
  bool unpolished = false;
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
  /// Pairs within the margin of the last calcCostGradientAndHessian whose Hess d was approximate
  /// (PairDistance::hessian_exact false).
  int approximate_hessians = 0;

  /// Work space of the distance Hessians, sized by createData (dof columns).
  Jacobian6 jacobian_a, jacobian_b;  ///< frame Jacobians of the material points at p_a, p_b
  Jacobian6 jacobian_derivative;     ///< one slice dJ/dq_k
  Eigen::Matrix<double, 6, Eigen::Dynamic> contact_rows;    ///< B of calcDistanceHessian
  Eigen::Matrix<double, 6, Eigen::Dynamic> contact_solved;  ///< A^-1 B
  Eigen::VectorXd distance_gradient;                        ///< grad d of one pair
  Eigen::MatrixXd distance_hessian;                         ///< Hess d of one pair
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
  /// Self pairs left out by CollisionPairOptions::prune_beyond (not in pairs()).
  int numPrunedPairs() const { return num_pruned_pairs_; }
  /// "link_a/link_b" or "link/object", for tables and messages.
  std::string pairName(int pair) const;
  /// Index of an environment object; throws InputError if unknown.
  int objectIndex(const std::string& name) const;

  CollisionData createData() const;

  /// World poses of all shapes from the kinematics and the object poses in `data`.
  void calcShapePoses(const KinematicsData& kinematics, CollisionData& data) const;
  /// Signed distance and nearest points of every pair whose bounding volumes are closer than
  /// `cutoff`; the others get exact = false and a lower bound: the distance of the bounding
  /// spheres where it is beyond the cutoff, else the larger of the distances from each bounding
  /// sphere to the other shape's bounding box. Calls calcShapePoses.
  void calcDistances(const KinematicsData& kinematics, CollisionData& data,
                     double cutoff = std::numeric_limits<double>::infinity()) const;
  /// Sum of the pair costs (header comment). Calls calcDistances with cutoff = margin, which is
  /// exact for the cost: pairs beyond the margin cost nothing.
  double calcCost(const KinematicsData& kinematics, CollisionData& data, const CollisionCostParams& params) const;
  /// The same and its gradient with respect to q (`gradient` is overwritten, size dof).
  double calcCostAndGradient(const KinematicsData& kinematics, CollisionData& data, const CollisionCostParams& params,
                             Eigen::Ref<Eigen::VectorXd> gradient) const;
  /// The same from the distances in `data` (a calcDistances with a cutoff of at least the margin
  /// at the same kinematics and object poses): no distance query again.
  double calcCostAndGradientAtDistances(const KinematicsData& kinematics, const CollisionData& data,
                                        const CollisionCostParams& params, Eigen::Ref<Eigen::VectorXd> gradient) const;

  /// The same, its gradient and its Hessian d^2 c / dq^2 (dof x dof, overwritten): the sum over
  /// the pairs within the margin of c''(d) grad d grad d^T + c'(d) Hess d (calcDistanceHessian).
  /// Sets PairDistance::hessian_exact of those pairs and CollisionData::approximate_hessians.
  /// Allocates nothing for pairs rhomp computes itself (sphere/capsule/box; FCL's GJK allocates).
  double calcCostGradientAndHessian(const KinematicsData& kinematics, CollisionData& data,
                                    const CollisionCostParams& params, Eigen::Ref<Eigen::VectorXd> gradient,
                                    Eigen::Ref<Eigen::MatrixXd> hessian) const;
  /// The same from the distances in `data` (a calcDistances with a cutoff of at least the margin,
  /// or a calcCostAndGradient, at the same kinematics and object poses): no distance query again.
  double calcCostGradientAndHessianAtDistances(const KinematicsData& kinematics, CollisionData& data,
                                               const CollisionCostParams& params, Eigen::Ref<Eigen::VectorXd> gradient,
                                               Eigen::Ref<Eigen::MatrixXd> hessian) const;

  /// grad d and Hess d (size dof, dof x dof; overwritten) of pair `pair` of the last calcDistances,
  /// which must have computed it (PairDistance::exact). With the frame Jacobians J^v, J^w of the
  /// material points at p_a, p_b (zero for static objects; a carried object moves with its
  /// carrier), a tangent basis T (3 x 2) of the plane normal to n, and for each body the
  /// directions e_i in which its nearest point can slide (T^T e_i the columns of P) with the
  /// normal curvature k_i of its surface along e_i (the nearest feature: sphere 2 directions 1/r;
  /// capsule or cylinder side: axis 0, across 1/r; capsule cap 1/r; box or cylinder face 2
  /// directions 0; box edge: along it 0; cylinder rim: along it (o . radial) / r, o the outward
  /// normal (Meusnier); box vertex: none), contact kinematics (Montana) give
  ///   Hess d = n^T (H_a(p_a) - H_b(p_b)) + B^T A^-1 B,
  ///   A = [d I_2, P_a, P_b; P_a^T, -K_a, 0; P_b^T, 0, -K_b],
  ///   B = [T^T (J^v_a - J^v_b); ((n x e_ai)^T J^w_a)_i; ((n x e_bi)^T J^w_b)_i],
  /// H the kinematic Hessians (RobotModel::calcFrameJacobianDerivative). Eliminating the slides,
  /// with the radius tensors R = K^-1 (infinite along flat directions, 0 across edges), this is
  /// n^T (H_a - H_b) + Z^T M Z - W_a^T R_a W_a - W_b^T R_b W_b, Z = U + R_a W_a + R_b W_b,
  /// M = (R_a + R_b + d I)^-1, U = T^T (J^v_a - J^v_b), W = T^T (J^w x n); the form with K needs
  /// no infinite radii. When A is singular (non-unique nearest points: parallel faces, edges or
  /// segments) A^-1 is its pseudo-inverse, exact if B has no component in the null space of A
  /// (the motions keep the contact degenerate, e.g. a box edge that stays parallel to a face);
  /// otherwise d has a kink and the curvature in those directions is left out. Exact where
  /// PairDistance::hessian_exact (set here). Approximate: a mesh point counts as a face; for
  /// penetration other than sphere/capsule pairs the points come from FCL's contact query; a
  /// kink of a degenerate contact; nearest points within the tolerance of a feature switch
  /// (the one-sided second derivatives differ there).
  void calcDistanceHessian(const KinematicsData& kinematics, CollisionData& data, int pair,
                           Eigen::Ref<Eigen::VectorXd> gradient, Eigen::Ref<Eigen::MatrixXd> hessian) const;
  /// After calcDistances with a cutoff of at least `margin`: the pairs within `margin` whose Hess d
  /// is approximate (PairDistance::hessian_exact, set here for them), i.e. where d is not twice
  /// differentiable; `within` (optional) gets how many pairs are within `margin`.
  int countApproximateHessians(const KinematicsData& kinematics, CollisionData& data, double margin, int* within = nullptr) const;

  /// The cost as residuals, c = 1/2 sum_p rho_p^2, for least-squares solvers: rho = sqrt(2 c(d)),
  ///   rho' = c' / rho = -sqrt(2 w s) / d_l u^(1/2) (3 - 2 u) / sqrt(2 - u) on (0, d_l],
  ///   rho = sqrt(2 w s (1 - 2 d / d_l)), rho' = -2 w s / (d_l rho) for d <= 0, 0 beyond;
  /// C1 (rho' -> 0 at d_l). `jacobian` (pairs x dof) rows are rho'(d) n^T (J_a - J_b).
  void calcResiduals(const KinematicsData& kinematics, CollisionData& data, const CollisionCostParams& params,
                     Eigen::Ref<Eigen::VectorXd> residual, Eigen::Ref<Eigen::MatrixXd> jacobian) const;

  /// Signed distances d_p of all pairs and their gradients, rows dd_p/dq = n^T (J_a(p_a) - J_b(p_b))
  /// (pairs x dof): the hard-constraint form d_p >= 0. Pairs beyond `cutoff` get the lower bound
  /// of calcDistances and a zero row.
  void calcDistancesAndJacobian(const KinematicsData& kinematics, CollisionData& data, double cutoff,
                                Eigen::Ref<Eigen::VectorXd> distance, Eigen::Ref<Eigen::MatrixXd> jacobian) const;

  static double pairCost(double distance, const CollisionCostParams& params);
  static double pairCostDerivative(double distance, const CollisionCostParams& params);
  static double pairCostSecondDerivative(double distance, const CollisionCostParams& params);
  /// rho(d) of calcResiduals (1/2 rho^2 = pairCost), and d rho / dd into `derivative` if given.
  static double pairResidual(double distance, const CollisionCostParams& params, double* derivative = nullptr);

 private:
  void buildPairs(const CollisionPairOptions& options);
  /// Removes the self pairs of pairs_ that stay farther apart than `beyond` for every q in the
  /// joint ranges (the other joints at `home`); pair_pruning.cpp.
  void pruneOverJointRanges(double beyond, const Eigen::VectorXd& home);
  /// A lower bound on pair p's distance: its bounding volumes' if those are farther apart than
  /// `cutoff` (data.pair[p].exact false), else the exact distance. Needs calcShapePoses.
  void calcPairDistanceBeyond(int pair, CollisionData& data, double cutoff) const;
  /// A rounded pair beyond `cutoff` gets a lower bound (exact false).
  void calcPairDistance(int pair, CollisionData& data, double cutoff) const;
  /// Both shapes of the pair rounded (CollisionPairOptions::smoothing).
  bool rounded(int pair) const;
  /// The rounded bodies' signed distance from the exact primitives' nearest points (in `data`).
  void calcRoundedPairDistance(int pair, CollisionData& data) const;
  /// Sphere/capsule against box, exact; false when they touch or penetrate.
  bool calcCapsuleBoxDistance(int pair, CollisionData& data) const;
  /// FCL: GJK for the distance, the contact query (MPR) in penetration; minus the shapes' inflation.
  void calcGeneralPairDistance(int pair, CollisionData& data) const;
  void calcGjkPairDistance(int pair, CollisionData& data) const;
  void setNormalFromPoints(int pair, CollisionData& data) const;
  /// The link that moves a shape: its own, the one carrying it (an object), -1 if none does.
  int movingLink(const CollisionShape& shape, const CollisionData& data) const;
  /// Adds scale * dd_p/dq to `row` (the distance of pair p from the last calcDistances).
  /// grad d, Hess d of pair p into data.distance_gradient, data.distance_hessian; sets hessian_exact.
  void calcPairDistanceHessian(const KinematicsData& kinematics, CollisionData& data, int pair) const;
  void addDistanceGradient(const KinematicsData& kinematics, const CollisionData& data, int pair, double scale,
                           Eigen::Ref<Eigen::VectorXd, 0, Eigen::InnerStride<>> row) const;

  const RobotModel* robot_;
  std::vector<EnvironmentObject> environment_;
  std::vector<CollisionShape> shapes_;
  std::vector<CollisionPair> pairs_;
  int num_self_pairs_ = 0;
  int num_pruned_pairs_ = 0;
  struct Geometry;  ///< FCL geometries, kept out of this header
  std::unique_ptr<Geometry> geometry_;
};

}  // namespace rhomp::robot
