#include "robot/collision_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <set>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/capsule_capsule.h>
#include <fcl/narrowphase/distance.h>

#include "common/input_error.hpp"
#include "robot/mesh_loader.hpp"

namespace rhomp::robot {

/// FCL side of the model. Pairs of spheres and capsules (a sphere is a capsule of length 0) use
/// FCL's analytic capsule-capsule distance, which is exact and signed. Other pairs use GJK for
/// the distance and, when they penetrate, FCL's contact query (MPR) for the depth: FCL 0.7's
/// signed-distance EPA can fail an internal assertion on penetrating boxes and cylinders.
struct CollisionModel::Geometry {
  std::vector<std::shared_ptr<fcl::CollisionGeometryd>> per_shape;
  std::vector<std::optional<fcl::Capsuled>> as_capsule;  ///< spheres and capsules only
  /// GJK converged to 1e-12 m: at 1e-9 the distance noise still shows in finite differences of
  /// the gradient (checked in test_collision_model).
  fcl::DistanceRequestd distance_request{/*enable_nearest_points=*/true, /*enable_signed_distance=*/false,
                                         /*rel_err=*/0.0, /*abs_err=*/0.0, /*distance_tolerance=*/1e-12};
  fcl::CollisionRequestd contact_request{/*num_max_contacts=*/1, /*enable_contact=*/true};
};

namespace {

/// FCL geometry and the bounding volumes of a shape (see CollisionShape).
std::shared_ptr<fcl::CollisionGeometryd> makeGeometry(const Shape& shape, CollisionShape& bounds) {
  bounds.bound_center.setZero();
  switch (shape.kind) {
    case Shape::Kind::Sphere:
      bounds.bound_half_extents.setConstant(shape.radius);
      bounds.bound_radius = shape.radius;
      return std::make_shared<fcl::Sphered>(shape.radius);
    case Shape::Kind::Box:
      bounds.bound_half_extents = 0.5 * shape.box_size;
      bounds.bound_radius = bounds.bound_half_extents.norm();
      return std::make_shared<fcl::Boxd>(shape.box_size);
    case Shape::Kind::Cylinder:
      bounds.bound_half_extents = Eigen::Vector3d(shape.radius, shape.radius, 0.5 * shape.length);
      bounds.bound_radius = std::hypot(shape.radius, 0.5 * shape.length);
      return std::make_shared<fcl::Cylinderd>(shape.radius, shape.length);
    case Shape::Kind::Capsule:
      bounds.bound_half_extents = Eigen::Vector3d(shape.radius, shape.radius, shape.radius + 0.5 * shape.length);
      bounds.bound_radius = shape.radius + 0.5 * shape.length;
      return std::make_shared<fcl::Capsuled>(shape.radius, shape.length);
    case Shape::Kind::Mesh: {
      const TriangleMesh mesh = loadTriangleMesh(shape.mesh_file, shape.mesh_scale);
      Eigen::Vector3d lower = mesh.vertices.front(), upper = mesh.vertices.front();
      for (const Eigen::Vector3d& v : mesh.vertices) {
        lower = lower.cwiseMin(v);
        upper = upper.cwiseMax(v);
      }
      bounds.bound_center = 0.5 * (lower + upper);
      bounds.bound_half_extents = 0.5 * (upper - lower);
      bounds.bound_radius = 0.0;
      for (const Eigen::Vector3d& v : mesh.vertices)
        bounds.bound_radius = std::max(bounds.bound_radius, (v - bounds.bound_center).norm());
      std::vector<fcl::Triangle> triangles;
      triangles.reserve(mesh.triangles.size());
      for (const Eigen::Vector3i& t : mesh.triangles) triangles.emplace_back(t[0], t[1], t[2]);
      auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      model->beginModel();
      model->addSubModel(mesh.vertices, triangles);
      model->endModel();
      model->computeLocalAABB();
      return model;
    }
  }
  throw std::logic_error("unknown shape kind");
}

/// Closest points between the segment a + t d, t in [0, 1], and the box |x_i| <= h_i (box frame).
/// The squared distance is convex and piecewise quadratic in t, with breakpoints where a
/// coordinate crosses a face plane: minimizing each piece exactly gives the global minimum.
/// Returns the squared distance; `t` and the box point `q` are where it is reached.
double segmentBoxDistanceSquared(const Eigen::Vector3d& a, const Eigen::Vector3d& d, const Eigen::Vector3d& h, double& t,
                                 Eigen::Vector3d& q) {
  std::array<double, 8> breaks{};
  int count = 0;
  breaks[count++] = 0.0;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) continue;
    for (const double face : {-h[i], h[i]}) {
      const double tb = (face - a[i]) / d[i];
      if (tb > 0.0 && tb < 1.0) breaks[count++] = tb;
    }
  }
  breaks[count++] = 1.0;
  for (int i = 1; i < count; ++i)  // insertion sort of at most 8 values
    for (int j = i; j > 0 && breaks[j] < breaks[j - 1]; --j) std::swap(breaks[j], breaks[j - 1]);
  auto squared = [&](double s) {
    const Eigen::Vector3d p = a + s * d;
    return (p - p.cwiseMax(-h).cwiseMin(h)).squaredNorm();
  };
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k + 1 < count; ++k) {
    const double lo = breaks[k], hi = breaks[k + 1], mid = 0.5 * (lo + hi);
    // On (lo, hi) every axis stays on one side: f = sum over outside axes of (a_i + s d_i - face_i)^2.
    double alpha = 0.0, beta = 0.0;
    const Eigen::Vector3d p = a + mid * d;
    for (int i = 0; i < 3; ++i) {
      const double face = p[i] > h[i] ? h[i] : (p[i] < -h[i] ? -h[i] : std::numeric_limits<double>::quiet_NaN());
      if (std::isnan(face)) continue;
      alpha += d[i] * d[i];
      beta += 2.0 * d[i] * (a[i] - face);
    }
    const double s = alpha > 0.0 ? std::clamp(-beta / (2.0 * alpha), lo, hi) : lo;
    for (const double candidate : {s, lo, hi}) {
      const double value = squared(candidate);
      if (value < best) best = value, t = candidate;
    }
  }
  const Eigen::Vector3d p = a + t * d;
  q = p.cwiseMax(-h).cwiseMin(h);
  return best;
}

/// Distance from a world point to a shape's bounding box.
double distanceToBoundingBox(const Eigen::Vector3d& point, const Eigen::Isometry3d& shape_pose, const CollisionShape& shape) {
  const Eigen::Vector3d local = shape_pose.linear().transpose() * (point - shape_pose.translation()) - shape.bound_center;
  return (local - local.cwiseMax(-shape.bound_half_extents).cwiseMin(shape.bound_half_extents)).norm();
}

}  // namespace

CollisionModel::CollisionModel(CollisionModel&&) noexcept = default;
CollisionModel::~CollisionModel() = default;

CollisionModel::CollisionModel(const RobotModel& robot, std::vector<EnvironmentObject> environment,
                               const CollisionPairOptions& options)
    : robot_(&robot), environment_(std::move(environment)), geometry_(std::make_unique<Geometry>()) {
  const RobotDescription& description = robot.description();
  auto addShape = [this](CollisionShape shape, const std::string& owner) {
    try {
      geometry_->per_shape.push_back(makeGeometry(shape.shape, shape));
      const Shape& s = shape.shape;
      geometry_->as_capsule.push_back(
          s.kind == Shape::Kind::Sphere    ? std::optional<fcl::Capsuled>(fcl::Capsuled(s.radius, 0.0))
          : s.kind == Shape::Kind::Capsule ? std::optional<fcl::Capsuled>(fcl::Capsuled(s.radius, s.length))
                                           : std::nullopt);
    } catch (const InputError& error) {
      throw InputError(std::string(error.what()) + " (collision shape of '" + owner + "')");
    }
    shapes_.push_back(std::move(shape));
  };
  for (std::size_t l = 0; l < description.links.size(); ++l) {
    const LinkDescription& link = description.links[l];
    for (std::size_t c = 0; c < link.collisions.size(); ++c) {
      CollisionShape shape;
      shape.name = link.collisions.size() == 1 ? link.name : link.name + "#" + std::to_string(c);
      shape.link = static_cast<int>(l);
      shape.shape = link.collisions[c].shape;
      shape.origin = link.collisions[c].origin;
      addShape(std::move(shape), link.name);
    }
  }
  std::set<std::string> names;
  for (std::size_t o = 0; o < environment_.size(); ++o) {
    const EnvironmentObject& object = environment_[o];
    if (!names.insert(object.name).second) throw InputError("environment object '" + object.name + "' is defined twice");
    if (description.findLink(object.name) >= 0)
      throw InputError("environment object '" + object.name + "' has the name of a robot link");
    CollisionShape shape;
    shape.name = object.name;
    shape.object = static_cast<int>(o);
    shape.shape = object.shape;
    addShape(std::move(shape), object.name);
  }
  buildPairs(options);
}

void CollisionModel::buildPairs(const CollisionPairOptions& options) {
  const RobotModel& robot = *robot_;
  const RobotDescription& description = robot.description();
  auto nameOf = [&](const CollisionShape& shape) -> const std::string& {
    return shape.link >= 0 ? description.links[shape.link].name : environment_[shape.object].name;
  };
  for (const auto& [first, second] : options.excluded) {
    for (const std::string* name : {&first, &second})
      if (description.findLink(*name) < 0 &&
          std::none_of(environment_.begin(), environment_.end(), [&](const auto& o) { return o.name == *name; }))
        throw InputError("excluded collision pair names '" + *name + "', which is neither a link nor an object");
  }
  for (const std::string& name : options.objects_without_pairs)
    if (std::none_of(environment_.begin(), environment_.end(), [&](const auto& o) { return o.name == name; }))
      throw InputError("collision pairs: object '" + name + "' (listed without pairs) does not exist");
  auto excludedByName = [&](const CollisionShape& a, const CollisionShape& b) {
    if (b.object >= 0 && std::count(options.objects_without_pairs.begin(), options.objects_without_pairs.end(), nameOf(b)))
      return true;
    return std::any_of(options.excluded.begin(), options.excluded.end(), [&](const auto& pair) {
      return (pair.first == nameOf(a) && pair.second == nameOf(b)) || (pair.first == nameOf(b) && pair.second == nameOf(a));
    });
  };
  // Rigid groups joined by one movable joint are adjacent.
  std::set<std::pair<int, int>> adjacent;
  for (const JointDescription& joint : description.joints) {
    if (joint.type == JointType::Fixed) continue;
    const int g1 = robot.rigidGroup(joint.parent_link), g2 = robot.rigidGroup(joint.child_link);
    adjacent.insert({std::min(g1, g2), std::max(g1, g2)});
  }

  const int num_shapes = static_cast<int>(shapes_.size());
  for (int i = 0; i < num_shapes; ++i) {
    if (shapes_[i].link < 0) continue;
    for (int j = i + 1; j < num_shapes; ++j) {
      if (shapes_[j].link < 0) continue;
      const int gi = robot.rigidGroup(shapes_[i].link), gj = robot.rigidGroup(shapes_[j].link);
      if (gi == gj) continue;
      if (options.exclude_adjacent && adjacent.count({std::min(gi, gj), std::max(gi, gj)})) continue;
      if (excludedByName(shapes_[i], shapes_[j])) continue;
      pairs_.push_back({i, j});
    }
  }
  if (options.exclude_touching_at_home && !pairs_.empty()) {
    KinematicsData kinematics = robot.createData();
    const Eigen::VectorXd home = options.home.size() > 0 ? options.home : robot.homeConfiguration();
    if (home.size() != robot.dof() || !home.allFinite())
      throw InputError("collision pair options: the home configuration needs " + std::to_string(robot.dof()) +
                       " finite values, got " + std::to_string(home.size()));
    robot.calcKinematics(kinematics, home);
    CollisionData data = createData();
    calcDistances(kinematics, data, options.touching_distance);
    std::vector<CollisionPair> kept;
    for (std::size_t p = 0; p < pairs_.size(); ++p)
      if (!(data.pair[p].exact && data.pair[p].distance <= options.touching_distance)) kept.push_back(pairs_[p]);
    pairs_ = std::move(kept);
  }
  num_self_pairs_ = static_cast<int>(pairs_.size());
  std::vector<CollisionPair> carriable_pairs;
  for (const std::string& name : options.carriable_objects) {
    const auto carried = std::find_if(shapes_.begin(), shapes_.end(), [&](const CollisionShape& c) { return c.object >= 0 && nameOf(c) == name; });
    if (carried == shapes_.end()) throw InputError("collision pairs: carriable object '" + name + "' does not exist");
    const int a = static_cast<int>(carried - shapes_.begin());
    const auto isCarriable = [&](int j) {
      return std::count(options.carriable_objects.begin(), options.carriable_objects.end(), nameOf(shapes_[j])) > 0;
    };
    for (int j = 0; j < num_shapes; ++j)  // two carriable objects are paired once
      if (j != a && shapes_[j].object >= 0 && !(isCarriable(j) && j < a) && !excludedByName(shapes_[a], shapes_[j]))
        carriable_pairs.push_back({a, j});
  }
  if (options.include_environment) {
    for (int i = 0; i < num_shapes; ++i) {
      if (shapes_[i].link < 0) continue;
      for (int j = 0; j < num_shapes; ++j)
        if (shapes_[j].object >= 0 && !excludedByName(shapes_[i], shapes_[j])) pairs_.push_back({i, j});
    }
  }
  pairs_.insert(pairs_.end(), carriable_pairs.begin(), carriable_pairs.end());
}

std::string CollisionModel::pairName(int pair) const {
  return shapes_[pairs_[pair].a].name + "/" + shapes_[pairs_[pair].b].name;
}

int CollisionModel::objectIndex(const std::string& name) const {
  for (std::size_t o = 0; o < environment_.size(); ++o)
    if (environment_[o].name == name) return static_cast<int>(o);
  throw InputError("unknown environment object '" + name + "'");
}

CollisionData CollisionModel::createData() const {
  CollisionData data;
  for (const EnvironmentObject& object : environment_) data.object_pose.push_back(object.pose);
  data.object_carrier.assign(environment_.size(), -1);
  data.shape_pose.assign(shapes_.size(), Eigen::Isometry3d::Identity());
  data.pair.assign(pairs_.size(), PairDistance{});
  return data;
}

void CollisionModel::calcShapePoses(const KinematicsData& kinematics, CollisionData& data) const {
  for (std::size_t s = 0; s < shapes_.size(); ++s) {
    const CollisionShape& shape = shapes_[s];
    const Eigen::Isometry3d& frame = shape.link >= 0 ? kinematics.link_pose[shape.link] : data.object_pose[shape.object];
    data.shape_pose[s] = frame * shape.origin;
  }
}

void CollisionModel::calcPairDistance(int p, CollisionData& data) const {
  const CollisionPair& pair = pairs_[p];
  const Geometry& g = *geometry_;
  PairDistance& out = data.pair[p];
  out.exact = true;
  const Shape::Kind kind_a = shapes_[pair.a].shape.kind, kind_b = shapes_[pair.b].shape.kind;
  if (g.as_capsule[pair.a] && g.as_capsule[pair.b]) {
    fcl::detail::capsuleCapsuleDistance(*g.as_capsule[pair.a], data.shape_pose[pair.a], *g.as_capsule[pair.b],
                                        data.shape_pose[pair.b], &out.distance, &out.point_a, &out.point_b);
    setNormalFromPoints(p, data);
  } else if ((g.as_capsule[pair.a] && kind_b == Shape::Kind::Box) || (g.as_capsule[pair.b] && kind_a == Shape::Kind::Box)) {
    if (!calcCapsuleBoxDistance(p, data)) calcGeneralPairDistance(p, data);  // penetration: FCL
  } else {
    calcGeneralPairDistance(p, data);
  }
}

bool CollisionModel::calcCapsuleBoxDistance(int p, CollisionData& data) const {
  // Sphere or capsule against a box: the exact segment-box distance, in the box frame.
  const CollisionPair& pair = pairs_[p];
  const bool capsule_first = shapes_[pair.b].shape.kind == Shape::Kind::Box;
  const int capsule = capsule_first ? pair.a : pair.b, box = capsule_first ? pair.b : pair.a;
  const Eigen::Isometry3d& box_pose = data.shape_pose[box];
  const Eigen::Isometry3d& capsule_pose = data.shape_pose[capsule];
  const Shape& c = shapes_[capsule].shape;
  const double half = c.kind == Shape::Kind::Capsule ? 0.5 * c.length : 0.0;
  const Eigen::Isometry3d capsule_in_box = box_pose.inverse() * capsule_pose;
  const Eigen::Vector3d top = capsule_in_box * Eigen::Vector3d(0, 0, half);
  const Eigen::Vector3d bottom = capsule_in_box * Eigen::Vector3d(0, 0, -half);
  double t = 0.0;
  Eigen::Vector3d on_box;
  const double axis_distance =
      std::sqrt(segmentBoxDistanceSquared(bottom, top - bottom, 0.5 * shapes_[box].shape.box_size, t, on_box));
  if (!(axis_distance > c.radius + 1e-9)) return false;
  const Eigen::Vector3d on_axis = bottom + t * (top - bottom);
  const Eigen::Vector3d box_to_capsule = (on_axis - on_box) / axis_distance;
  const Eigen::Vector3d capsule_point = box_pose * (on_axis - c.radius * box_to_capsule);
  const Eigen::Vector3d box_point = box_pose * on_box;
  PairDistance& out = data.pair[p];
  out.distance = axis_distance - c.radius;
  out.point_a = capsule_first ? capsule_point : box_point;
  out.point_b = capsule_first ? box_point : capsule_point;
  out.normal = (capsule_first ? 1.0 : -1.0) * (box_pose.linear() * box_to_capsule);
  return true;
}

void CollisionModel::calcGeneralPairDistance(int p, CollisionData& data) const {
  const CollisionPair& pair = pairs_[p];
  const Eigen::Isometry3d& pose_a = data.shape_pose[pair.a];
  const Eigen::Isometry3d& pose_b = data.shape_pose[pair.b];
  const Geometry& g = *geometry_;
  PairDistance& out = data.pair[p];
  fcl::DistanceResultd result;
  ++data.gjk_queries;
  fcl::distance(g.per_shape[pair.a].get(), pose_a, g.per_shape[pair.b].get(), pose_b, g.distance_request, result);
  out.distance = result.min_distance;
  out.point_a = result.nearest_points[0];
  out.point_b = result.nearest_points[1];
  if (out.distance <= 0.0) {  // penetration: depth and normal from the contact query
    fcl::CollisionResultd contacts;
    fcl::collide(g.per_shape[pair.a].get(), pose_a, g.per_shape[pair.b].get(), pose_b, g.contact_request, contacts);
    if (contacts.numContacts() > 0) {
      const fcl::Contactd& contact = contacts.getContact(0);
      const Eigen::Vector3d normal_ab = -contact.normal;  // FCL: from a to b
      out.distance = -contact.penetration_depth;
      out.point_a = contact.pos - 0.5 * contact.penetration_depth * normal_ab;
      out.point_b = contact.pos + 0.5 * contact.penetration_depth * normal_ab;
      out.normal = normal_ab;
      return;
    }
    // Touching, or GJK and MPR disagree at the boundary: distance 0 between the shapes' centres.
    out.distance = 0.0;
    out.point_a = out.point_b = 0.5 * (pose_a * shapes_[pair.a].bound_center + pose_b * shapes_[pair.b].bound_center);
  }
  setNormalFromPoints(p, data);
}

void CollisionModel::setNormalFromPoints(int p, CollisionData& data) const {
  const CollisionPair& pair = pairs_[p];
  PairDistance& out = data.pair[p];
  const Eigen::Vector3d difference = out.point_a - out.point_b;
  const double length = difference.norm();
  if (length > 1e-9) {
    out.normal = (out.distance < 0.0 ? -1.0 : 1.0) / length * difference;
  } else {  // touching: the nearest points coincide, take the direction between the bounding centres
    const Eigen::Vector3d centers = data.shape_pose[pair.a] * shapes_[pair.a].bound_center -
                                    data.shape_pose[pair.b] * shapes_[pair.b].bound_center;
    out.normal = centers.norm() > 1e-12 ? Eigen::Vector3d(centers.normalized()) : Eigen::Vector3d::UnitZ();
  }
}

void CollisionModel::calcDistances(const KinematicsData& kinematics, CollisionData& data, double cutoff) const {
  calcShapePoses(kinematics, data);
  data.gjk_queries = 0;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const int ia = pairs_[p].a, ib = pairs_[p].b;
    const CollisionShape& a = shapes_[ia];
    const CollisionShape& b = shapes_[ib];
    const Eigen::Vector3d center_a = data.shape_pose[ia] * a.bound_center;
    const Eigen::Vector3d center_b = data.shape_pose[ib] * b.bound_center;
    const double lower_bound = std::max(distanceToBoundingBox(center_a, data.shape_pose[ib], b) - a.bound_radius,
                                        distanceToBoundingBox(center_b, data.shape_pose[ia], a) - b.bound_radius);
    if (lower_bound > cutoff) {
      data.pair[p].distance = lower_bound;
      data.pair[p].exact = false;
      continue;
    }
    calcPairDistance(static_cast<int>(p), data);
  }
}

void CollisionCostParams::validate() const {
  if (!(std::isfinite(margin) && margin > 0.0) || !(std::isfinite(slope) && slope >= 0.0) ||
      !(std::isfinite(weight) && weight >= 0.0))
    throw InputError("collision cost: margin must be positive, slope and weight non-negative (got margin " +
                     std::to_string(margin) + ", slope " + std::to_string(slope) + ", weight " + std::to_string(weight) + ")");
}

double CollisionModel::pairCost(double d, const CollisionCostParams& c) {
  if (d > c.margin) return 0.0;
  if (d > 0.0) return c.weight * c.slope / (c.margin * c.margin) * (d - c.margin) * (d - c.margin);
  return c.weight * (c.slope - 2.0 * c.slope * d / c.margin);
}

double CollisionModel::pairCostDerivative(double d, const CollisionCostParams& c) {
  if (d > c.margin) return 0.0;
  if (d > 0.0) return 2.0 * c.weight * c.slope / (c.margin * c.margin) * (d - c.margin);
  return -2.0 * c.weight * c.slope / c.margin;
}

double CollisionModel::calcCost(const KinematicsData& kinematics, CollisionData& data,
                                const CollisionCostParams& params) const {
  calcDistances(kinematics, data, params.margin);
  double cost = 0.0;
  for (const PairDistance& pair : data.pair)
    if (pair.exact) cost += pairCost(pair.distance, params);
  return cost;
}

void CollisionModel::calcResiduals(const KinematicsData& kinematics, CollisionData& data, const CollisionCostParams& params,
                                   Eigen::Ref<Eigen::VectorXd> residual, Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  calcDistances(kinematics, data, params.margin);
  residual.setZero();
  jacobian.setZero();
  const double root = std::sqrt(2.0 * params.weight * params.slope);
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const PairDistance& pair = data.pair[p];
    if (!pair.exact || pair.distance > params.margin) continue;
    double slope = 0.0;
    if (pair.distance > 0.0) {
      residual[p] = root * (params.margin - pair.distance) / params.margin;
      slope = -root / params.margin;
    } else {
      const double inside = std::sqrt(1.0 - 2.0 * pair.distance / params.margin);
      residual[p] = root * inside;
      slope = -root / (params.margin * inside);
    }
    addDistanceGradient(kinematics, data, static_cast<int>(p), slope, jacobian.row(static_cast<Eigen::Index>(p)).transpose());
  }
}

void CollisionModel::calcDistancesAndJacobian(const KinematicsData& kinematics, CollisionData& data, double cutoff,
                                              Eigen::Ref<Eigen::VectorXd> distance, Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  calcDistances(kinematics, data, cutoff);
  jacobian.setZero();
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    distance[static_cast<Eigen::Index>(p)] = data.pair[p].distance;
    if (data.pair[p].exact)
      addDistanceGradient(kinematics, data, static_cast<int>(p), 1.0, jacobian.row(static_cast<Eigen::Index>(p)).transpose());
  }
}

void CollisionModel::addDistanceGradient(const KinematicsData& kinematics, const CollisionData& data, int p, double scale,
                                         Eigen::Ref<Eigen::VectorXd, 0, Eigen::InnerStride<>> row) const {
  // The link that moves each side: its own, or the one carrying the object (-1: static).
  auto movingLink = [&](const CollisionShape& shape) { return shape.link >= 0 ? shape.link : data.object_carrier[shape.object]; };
  const PairDistance& pair = data.pair[p];
  const int link_a = movingLink(shapes_[pairs_[p].a]), link_b = movingLink(shapes_[pairs_[p].b]);
  if (link_a >= 0) robot_->addProjectedPointJacobian(kinematics, link_a, pair.point_a, pair.normal, scale, row);
  if (link_b >= 0) robot_->addProjectedPointJacobian(kinematics, link_b, pair.point_b, pair.normal, -scale, row);
}

double CollisionModel::calcCostAndGradient(const KinematicsData& kinematics, CollisionData& data,
                                           const CollisionCostParams& params,
                                           Eigen::Ref<Eigen::VectorXd> gradient) const {
  calcDistances(kinematics, data, params.margin);
  gradient.setZero();
  double cost = 0.0;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const PairDistance& pair = data.pair[p];
    if (!pair.exact || pair.distance > params.margin) continue;
    cost += pairCost(pair.distance, params);
    addDistanceGradient(kinematics, data, static_cast<int>(p), pairCostDerivative(pair.distance, params), gradient);
  }
  return cost;
}

}  // namespace rhomp::robot
