#include "robot/collision_model.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <optional>
#include <set>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/capsule_capsule.h>
#include <fcl/narrowphase/distance.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "common/input_error.hpp"
#include "robot/convex_hull.hpp"
#include "robot/mesh_loader.hpp"
#include "robot/smooth_convex.hpp"

namespace rhomp::robot {

/// FCL side of the model. Pairs of spheres and capsules (a sphere is a capsule of length 0) use
/// FCL's analytic capsule-capsule distance, which is exact and signed. Other pairs use GJK for
/// the distance (its points polished, polishNearestPoints) and, when they penetrate, FCL's
/// contact query (MPR) for the depth: FCL 0.7's signed-distance EPA can fail an internal
/// assertion on penetrating boxes and cylinders.
struct CollisionModel::Geometry {
  std::vector<std::shared_ptr<fcl::CollisionGeometryd>> per_shape;
  std::vector<std::optional<fcl::Capsuled>> as_capsule;  ///< spheres and capsules only
  std::vector<SmoothConvex> rounded;                     ///< per shape; no terms: not rounded
  /// GJK converged to 1e-12 m: at 1e-9 the distance noise still shows in finite differences of
  /// the gradient (checked in test_collision_model).
  fcl::DistanceRequestd distance_request{/*enable_nearest_points=*/true, /*enable_signed_distance=*/false,
                                         /*rel_err=*/0.0, /*abs_err=*/0.0, /*distance_tolerance=*/1e-12};
  fcl::CollisionRequestd contact_request{/*num_max_contacts=*/1, /*enable_contact=*/true};
};

namespace {

/// FCL geometry and the bounding volumes of a shape (see CollisionShape).
std::shared_ptr<fcl::CollisionGeometryd> makeGeometry(const Shape& shape, const CollisionPairOptions& options,
                                                      CollisionShape& bounds) {
  const MeshCollision meshes = options.meshes;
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
      TriangleMesh mesh = loadTriangleMesh(shape.mesh_file, shape.mesh_scale);
      if (meshes == MeshCollision::ConvexHull) mesh = convexHull(mesh, shape.mesh_file);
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
      if (meshes == MeshCollision::ConvexHull && options.hull_tolerance > 0.0) {  // simplified, grown
        SimplifiedHull simple = simplifyHull(mesh, options.hull_tolerance, shape.mesh_file);
        mesh = std::move(simple.mesh);
        bounds.inflation = simple.inflation;  // the bounds of the full hull, grown likewise, stay conservative
        bounds.bound_radius += simple.inflation;
        bounds.bound_half_extents.array() += simple.inflation;
      }
      bounds.triangles = std::make_shared<const TriangleMesh>(mesh);
      if (meshes == MeshCollision::ConvexHull) {
        auto faces = std::make_shared<std::vector<int>>();
        faces->reserve(4 * mesh.triangles.size());
        for (const Eigen::Vector3i& t : mesh.triangles) faces->insert(faces->end(), {3, t[0], t[1], t[2]});
        auto convex = std::make_shared<fcl::Convexd>(std::make_shared<const std::vector<Eigen::Vector3d>>(std::move(mesh.vertices)),
                                                     static_cast<int>(mesh.triangles.size()), faces);
        convex->computeLocalAABB();
        return convex;
      }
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

/// Tolerance of the nearest-feature identification: 1e-7 m for points, 1e-7 for normal components.
constexpr double kFeatureTolerance = 1e-7;

/// A feature of a primitive as a world point set, inflated by `inflation` (a sphere is its centre
/// inflated by r, a capsule its segment, a cylinder side its axis): x(s) = origin + basis s
/// (point, line, plane, disk: 0, 1, 2, 2 parameters) or a circle origin + radius (cos s u + sin s v),
/// u, v the columns of basis. Bounded parameters are clamped (a box face to its edges, an edge or
/// a segment to its ends, a disk to its rim, a cylinder's axis to a rim). `cone` holds the outward
/// normals of the faces that meet at the feature (a circle adds its radial direction): the
/// outward normal of the shape at the nearest point lies in the cone they span.
struct CoreFeature {
  enum class Kind { Point, Line, Plane, Disk, Circle } kind = Kind::Point;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 2> basis = Eigen::Matrix<double, 3, 2>::Zero();
  double radius = 0.0;  ///< circle, disk
  double inflation = 0.0;
  Eigen::Vector2d bound = Eigen::Vector2d::Zero();  ///< line, plane: |s_i| <= bound_i
  std::array<bool, 2> fixed{false, false};          ///< clamped at a bound
  bool axis = false;                                ///< line: a cylinder's axis
  Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();  ///< cylinder: its orientation
  std::array<Eigen::Vector3d, 3> cone;
  int cone_count = 0;

  int dims() const { return kind == Kind::Point ? 0 : (kind == Kind::Plane || kind == Kind::Disk ? 2 : 1); }
  Eigen::Vector3d at(const Eigen::Vector2d& s) const {
    if (kind == Kind::Circle) return origin + radius * (std::cos(s[0]) * basis.col(0) + std::sin(s[0]) * basis.col(1));
    return origin + basis.leftCols(dims()) * s.head(dims());
  }
  /// dx/ds (3 x dims), zero for clamped parameters.
  Eigen::Matrix<double, 3, 2> tangent(const Eigen::Vector2d& s) const {
    Eigen::Matrix<double, 3, 2> t = basis;
    if (kind == Kind::Circle) t.col(0) = radius * (-std::sin(s[0]) * basis.col(0) + std::cos(s[0]) * basis.col(1)), t.col(1).setZero();
    for (int i = 0; i < 2; ++i)
      if (fixed[i]) t.col(i).setZero();
    return t;
  }
  void addCone(const Eigen::Vector3d& normal) { cone[cone_count++] = normal; }
  /// The active constraints of the step s -> next: a bounded parameter that would leave the
  /// feature is clamped at its bound (and fixed), a cylinder's axis past an end becomes the rim
  /// there (the point facing `toward`, the other body's point), a disk past its edge its rim.
  /// Returns whether s changed that way (then the step is not taken).
  bool clamp(Eigen::Vector2d& s, const Eigen::Vector2d& next, const Eigen::Vector3d& toward) {
    bool changed = false;
    if (kind == Kind::Line || kind == Kind::Plane) {
      for (int i = 0; i < dims(); ++i) {
        if (fixed[i] || std::abs(next[i]) <= bound[i]) continue;
        const double end = next[i] > 0 ? bound[i] : -bound[i];
        if (axis) {
          origin = origin + end * basis.col(0), basis = frame.leftCols<2>(), inflation = 0.0, kind = Kind::Circle;
          addCone(end > 0 ? frame.col(2) : Eigen::Vector3d(-frame.col(2)));
          const Eigen::Vector3d local = frame.transpose() * (toward - origin);
          s = Eigen::Vector2d(std::atan2(local.y(), local.x()), 0.0);
          return true;
        }
        s[i] = end, fixed[i] = true, changed = true;
        addCone(end > 0 ? basis.col(i) : Eigen::Vector3d(-basis.col(i)));
      }
    } else if (kind == Kind::Disk && next.norm() > radius) {
      kind = Kind::Circle;
      s = Eigen::Vector2d(std::atan2(next[1], next[0]), 0.0);
      changed = true;
    }
    return changed;
  }
  /// Whether `w` (toward the other body) lies in the normal cone: the point is nearest on the
  /// whole shape, not only on the feature.
  bool inNormalCone(const Eigen::Vector2d& s, const Eigen::Vector3d& w) const {
    const double slack = -1e-9 * w.norm();
    for (int i = 0; i < cone_count; ++i)
      if (w.dot(cone[i]) < slack) return false;
    return kind != Kind::Circle || w.dot(at(s) - origin) >= slack * radius;
  }
};

/// The core feature of a primitive at its surface point `point` (world), with points within
/// `tol` of an edge, rim or end taken to be on it, and its parameters there; false for meshes
/// and points off the surface. A box's axes in the bit mask `released` stay free even where
/// the point lies on their faces.
bool coreFeature(const Shape& shape, const Eigen::Isometry3d& pose, const Eigen::Vector3d& point, double tol,
                 CoreFeature& f, Eigen::Vector2d& s, int released = 0) {
  const Eigen::Vector3d p = pose.inverse() * point;
  const Eigen::Matrix3d& R = pose.linear();
  s.setZero();
  switch (shape.kind) {
    case Shape::Kind::Sphere:
      f.kind = CoreFeature::Kind::Point, f.origin = pose.translation(), f.inflation = shape.radius;
      return true;
    case Shape::Kind::Capsule:
      f.origin = pose.translation(), f.basis.col(0) = R.col(2), f.inflation = shape.radius, f.bound[0] = 0.5 * shape.length;
      f.kind = CoreFeature::Kind::Line, s[0] = std::clamp(p.z(), -f.bound[0], f.bound[0]);
      return true;
    case Shape::Kind::Cylinder: {
      const double h = 0.5 * shape.length, radial = std::hypot(p.x(), p.y());
      const bool on_cap = std::abs(p.z()) >= h - tol, on_side = radial >= shape.radius - tol;
      f.frame = R;
      if (on_side && !on_cap) {  // the axis, inflated
        f.kind = CoreFeature::Kind::Line, f.origin = pose.translation(), f.basis.col(0) = R.col(2);
        f.bound[0] = h, f.inflation = shape.radius, f.axis = true, s[0] = p.z();
      } else if (on_cap) {  // the cap's disk, or its rim
        f.origin = pose * Eigen::Vector3d(0, 0, p.z() > 0 ? h : -h), f.basis = R.leftCols<2>(), f.radius = shape.radius;
        f.addCone(p.z() > 0 ? R.col(2) : Eigen::Vector3d(-R.col(2)));
        f.kind = on_side ? CoreFeature::Kind::Circle : CoreFeature::Kind::Disk;
        if (on_side) s[0] = std::atan2(p.y(), p.x()); else s = p.head<2>();
      } else {
        return false;
      }
      return true;
    }
    case Shape::Kind::Box: {
      const Eigen::Vector3d half = 0.5 * shape.box_size;
      Eigen::Vector3d corner = Eigen::Vector3d::Zero();
      int free[3], count = 0;
      for (int i = 0; i < 3; ++i) {
        if (!(released >> i & 1) && std::abs(p[i]) >= half[i] - tol) {
          corner[i] = p[i] > 0 ? half[i] : -half[i];
          f.addCone(p[i] > 0 ? R.col(i) : Eigen::Vector3d(-R.col(i)));
        } else {
          free[count++] = i;
        }
      }
      if (count == 3) return false;  // not on the surface
      f.kind = count == 0 ? CoreFeature::Kind::Point : (count == 1 ? CoreFeature::Kind::Line : CoreFeature::Kind::Plane);
      f.origin = pose * corner;
      for (int k = 0; k < count; ++k) f.basis.col(k) = R.col(free[k]), f.bound[k] = half[free[k]], s[k] = p[free[k]];
      return true;
    }
    case Shape::Kind::Mesh:
      return false;
  }
  return false;
}

enum class Polish { Done, Degenerate, Failed };

/// The face of a box whose outward normal the direction `w` (toward the other body) points
/// against, at a point of the feature `f` that lies on it: its axis is added to `released`
/// (the point may leave that face). False if there is none, or `shape` is not a box.
bool releaseViolatedFace(const Shape& shape, const Eigen::Isometry3d& pose, const CoreFeature& f, const Eigen::Vector2d& s,
                         const Eigen::Vector3d& w, int& released) {
  if (shape.kind != Shape::Kind::Box) return false;
  const Eigen::Vector3d p = pose.inverse() * f.at(s), local_w = pose.linear().transpose() * w;
  const Eigen::Vector3d half = 0.5 * shape.box_size;
  for (int i = 0; i < 3; ++i) {
    const bool on_face = !(released >> i & 1) && std::abs(p[i]) >= half[i] - 1e-9;
    if (on_face && local_w[i] * (p[i] > 0 ? 1.0 : -1.0) < -1e-9 * w.norm()) {
      released |= 1 << i;
      return true;
    }
  }
  return false;
}

/// One Newton solve of polishNearestPoints with the features GJK's points give at tolerance `tol`.
/// Where it converges to points outside a box feature's normal cone (GJK put the point on a face
/// it has to leave, e.g. at a corner for a point of an edge), that face is released and the
/// solve goes on from there (an active-set step, at most three times).
Polish polishFrom(const Shape& shape_a, const Eigen::Isometry3d& pose_a, const Shape& shape_b,
                  const Eigen::Isometry3d& pose_b, double tol, PairDistance& out) {
  Eigen::Vector3d start_a = out.point_a, start_b = out.point_b;
  int released_a = 0, released_b = 0;
  for (int round = 0; round < 4; ++round) {
    CoreFeature fa, fb;
    Eigen::Vector2d sa, sb;
    if (!coreFeature(shape_a, pose_a, start_a, tol, fa, sa, released_a) || !coreFeature(shape_b, pose_b, start_b, tol, fb, sb, released_b))
      return Polish::Failed;
    bool converged = false;
    for (int iteration = 0; iteration < 32 && !converged; ++iteration) {
      const int da = fa.dims(), db = fb.dims();
      const Eigen::Vector3d xa = fa.at(sa), xb = fb.at(sb), r = xa - xb;
      Eigen::Matrix<double, 3, 4> J = Eigen::Matrix<double, 3, 4>::Zero();  // dr / d(s, t)
      J.leftCols(da) = fa.tangent(sa).leftCols(da);
      J.middleCols(da, db) = -fb.tangent(sb).leftCols(db);
      if (iteration == 0) {  // a segment's end where the descent leaves the segment: fixed there
        for (int side = 0; side < 2; ++side) {
          CoreFeature& f = side == 0 ? fa : fb;
          const double s0 = side == 0 ? sa[0] : sb[0];
          const int column = side == 0 ? 0 : da;
          if (f.kind == CoreFeature::Kind::Line && !f.axis && std::abs(s0) >= f.bound[0] && s0 * J.col(column).dot(r) < 0.0) {
            f.fixed[0] = true;
            f.addCone(s0 > 0 ? f.basis.col(0) : Eigen::Vector3d(-f.basis.col(0)));
            J.col(column).setZero();
          }
        }
      }
      const Eigen::Vector4d g = J.transpose() * r;  // gradient of 1/2 |r|^2
      Eigen::Matrix4d G = J.transpose() * J;       // and its Hessian
      if (fa.kind == CoreFeature::Kind::Circle) G(0, 0) -= r.dot(xa - fa.origin);  // r . d^2 x_a / ds^2
      if (fb.kind == CoreFeature::Kind::Circle) G(da, da) += r.dot(xb - fb.origin);
      for (int i = 0; i < 4; ++i)  // clamped and unused parameters: no step
        if (J.col(i).isZero(0.0)) G(i, i) = 1.0;
      const Eigen::LLT<Eigen::Matrix4d> llt(G);
      if (llt.info() != Eigen::Success) {  // J^T J singular: parallel features (else a rim's curvature made G indefinite)
        const Eigen::Matrix4d gram = J.transpose() * J;
        const Eigen::Vector4d eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(gram, Eigen::EigenvaluesOnly).eigenvalues();
        int used = 0;
        for (int i = 0; i < 4; ++i) used += !J.col(i).isZero(0.0);
        return eigenvalues[4 - used] < 1e-10 * eigenvalues[3] ? Polish::Degenerate : Polish::Failed;
      }
      const auto pivots = llt.matrixLLT().diagonal().array().square();
      if (pivots.minCoeff() < 1e-10 * pivots.maxCoeff()) return Polish::Degenerate;  // parallel: not unique
      Eigen::Vector4d step = -llt.solve(g);
      if (!step.allFinite()) return Polish::Failed;
      // On a rim, at most 0.1 rad per iteration: the distance along a circle is flat where the
      // circle is nearly parallel to the other feature, and GJK's point may lie far along it.
      double rim_step = 0.0;
      if (fa.kind == CoreFeature::Kind::Circle) rim_step = std::max(rim_step, std::abs(step[0]));
      if (fb.kind == CoreFeature::Kind::Circle) rim_step = std::max(rim_step, std::abs(step[da]));
      const bool full_step = rim_step <= 0.1;
      if (!full_step) step *= 0.1 / rim_step;
      Eigen::Vector2d next_a = sa, next_b = sb;
      next_a.head(da) += step.head(da);
      next_b.head(db) += step.segment(da, db);
      const bool clamped_a = fa.clamp(sa, next_a, xb), clamped_b = fb.clamp(sb, next_b, xa);
      if (clamped_a || clamped_b) continue;
      if ((fa.at(next_a) - fb.at(next_b)).squaredNorm() > (1.0 + 1e-12) * r.squaredNorm()) return Polish::Failed;  // no descent
      sa = next_a, sb = next_b;
      converged = full_step && step.norm() < 1e-13;
    }
    const Eigen::Vector3d r = fa.at(sa) - fb.at(sb);
    if (!converged) return Polish::Failed;
    const bool cone_a = fa.inNormalCone(sa, -r), cone_b = fb.inNormalCone(sb, r);
    if (!cone_a || !cone_b) {
      // Both sides release their violated faces (no short circuit).
      const bool released_face_a = !cone_a && releaseViolatedFace(shape_a, pose_a, fa, sa, -r, released_a);
      const bool released_face_b = !cone_b && releaseViolatedFace(shape_b, pose_b, fb, sb, r, released_b);
      if (!released_face_a && !released_face_b) return Polish::Failed;
      const Eigen::Vector3d n = r.normalized();  // the surface points, where the next features are taken
      start_a = fa.at(sa) - fa.inflation * n, start_b = fb.at(sb) + fb.inflation * n;
      continue;
    }
    const double length = r.norm(), distance = length - fa.inflation - fb.inflation;
    if (!(distance > 0.0 && distance <= out.distance + 1e-10)) return Polish::Failed;
    const Eigen::Vector3d n = r / length;
    out.distance = distance;
    out.point_a = fa.at(sa) - fa.inflation * n;
    out.point_b = fb.at(sb) + fb.inflation * n;
    return Polish::Done;
  }
  return Polish::Failed;
}

/// Refines GJK's nearest points of two primitives (on curved shapes only good to 1e-8 .. 1e-5 m,
/// too coarse for finite differences of the gradient, let alone the Hessian) by Newton's method
/// on 1/2 |x_a(s) - x_b(t)|^2 over the parameters of the nearest features, with their bounds as
/// active constraints, from GJK's points. The result is accepted if it is a KKT point of the whole
/// shapes (the normal in both normal cones), which for convex shapes is the global minimum, and
/// not farther than GJK's. The features are first taken with a loose tolerance (1e-5 m, GJK's
/// error on rims), then, unless they were degenerate, a tight one (1e-9 m). Keeps GJK's result
/// for meshes (Failed) and for degenerate (parallel) features (Degenerate: any of the nearest
/// points is as good, calcDistanceHessian tells whether a motion can tilt them).
Polish polishNearestPoints(const Shape& shape_a, const Eigen::Isometry3d& pose_a, const Shape& shape_b,
                           const Eigen::Isometry3d& pose_b, PairDistance& out) {
  const Polish loose = polishFrom(shape_a, pose_a, shape_b, pose_b, 1e-5, out);
  if (loose != Polish::Failed) return loose;
  return polishFrom(shape_a, pose_a, shape_b, pose_b, 1e-9, out);
}

/// Pairs whose GJK points are polished: a cylinder or a box against a capsule, a cylinder or a
/// box (GJK's pairs but spheres, which go to FCL's analytic sphere-cylinder; rhomp computes
/// sphere/capsule against box itself).
bool polished(Shape::Kind a, Shape::Kind b) {
  const auto solid = [](Shape::Kind k) { return k == Shape::Kind::Cylinder || k == Shape::Kind::Box; };
  return (solid(a) && (solid(b) || b == Shape::Kind::Capsule)) || (solid(b) && a == Shape::Kind::Capsule);
}

/// Distance from a world point to a shape's bounding box.
double distanceToBoundingBox(const Eigen::Vector3d& point, const Eigen::Isometry3d& shape_pose, const CollisionShape& shape) {
  const Eigen::Vector3d local = shape_pose.linear().transpose() * (point - shape_pose.translation()) - shape.bound_center;
  return (local - local.cwiseMax(-shape.bound_half_extents).cwiseMin(shape.bound_half_extents)).norm();
}

/// Where the nearest point of one body can slide on its surface at first order: up to two unit
/// world directions e_i normal to n, with the normal curvature k_i of the surface along e_i
/// (sphere 1/r, flat 0). A direction across an edge (curvature infinite) is no slide direction.
struct SlideDirections {
  int count = 0;
  std::array<Eigen::Vector3d, 2> direction;
  std::array<double, 2> curvature{};
  bool exact = true;  ///< false: within the tolerance of a feature switch, or an approximation
  void add(const Eigen::Vector3d& e, double k) { direction[count] = e, curvature[count++] = k; }
};

/// v projected on the plane normal to the unit n, normalized (v not parallel to n).
Eigen::Vector3d tangential(const Eigen::Vector3d& v, const Eigen::Vector3d& n) { return (v - v.dot(n) * n).normalized(); }

/// The nearest feature of `shape` (world pose `pose`) at the world point `point`, where the
/// body's outward normal is `outward`; t1, t2: unit tangent basis normal to it.
SlideDirections nearestFeature(const Shape& shape, const Eigen::Isometry3d& pose, const Eigen::Vector3d& point,
                               const Eigen::Vector3d& outward, const Eigen::Vector3d& t1, const Eigen::Vector3d& t2) {
  constexpr double tol = kFeatureTolerance;
  SlideDirections slide;
  const Eigen::Vector3d p = pose.inverse() * point;               // shape frame
  const Eigen::Vector3d o = pose.linear().transpose() * outward;  // shape frame
  auto sphere = [&](double r) { slide.add(t1, 1.0 / r), slide.add(t2, 1.0 / r); };
  auto face = [&] { slide.add(t1, 0.0), slide.add(t2, 0.0); };
  auto side = [&](double r) {  // cylindrical surface: flat along the axis, 1/r across
    const Eigen::Vector3d along = tangential(pose.linear().col(2), outward);
    slide.add(along, 0.0), slide.add(outward.cross(along), 1.0 / r);
  };
  switch (shape.kind) {
    case Shape::Kind::Sphere:
      sphere(shape.radius);
      break;
    case Shape::Kind::Capsule: {  // |z| <= h: cylindrical side, beyond: a cap (sphere)
      const double h = 0.5 * shape.length, z = std::abs(p.z());
      if (z <= h) side(shape.radius); else sphere(shape.radius);
      slide.exact = std::abs(z - h) > tol;
      break;
    }
    case Shape::Kind::Cylinder: {
      const double h = 0.5 * shape.length, radial = std::hypot(p.x(), p.y());
      const bool on_side = radial >= shape.radius - tol, on_cap = std::abs(p.z()) >= h - tol;
      if (on_side && on_cap) {  // rim: slides along the circle, k = (o . radial) / r (Meusnier)
        const Eigen::Vector3d radial_unit(p.x() / radial, p.y() / radial, 0.0);
        const double cos_radial = o.dot(radial_unit), cos_axial = p.z() > 0.0 ? o.z() : -o.z();
        slide.add(tangential(pose.linear() * Eigen::Vector3d::UnitZ().cross(radial_unit), outward),
                  std::max(cos_radial, 0.0) / shape.radius);
        slide.exact = cos_radial > tol && cos_axial > tol;
      } else if (on_side) {
        side(shape.radius);
      } else {
        face();
        slide.exact = on_cap;  // else not on the surface (a contact point of FCL's penetration query)
      }
      break;
    }
    case Shape::Kind::Box: {
      const Eigen::Vector3d half = 0.5 * shape.box_size;
      int on_planes = 0, free_axis = 0;
      for (int i = 0; i < 3; ++i) {
        if (std::abs(p[i]) >= half[i] - tol) {
          ++on_planes;
          slide.exact = slide.exact && (p[i] > 0.0 ? o[i] : -o[i]) > tol;  // inside the normal cone
        } else {
          free_axis = i;
        }
      }
      if (on_planes == 1) {  // face: the normal is its normal
        slide.exact = true;
        face();
      } else if (on_planes == 2) {  // edge along the free axis
        slide.add(tangential(pose.linear().col(free_axis), outward), 0.0);
      } else if (on_planes == 0) {  // not on the surface (FCL's penetration query)
        face();
        slide.exact = false;
      }  // 3: a vertex does not slide
      break;
    }
    case Shape::Kind::Mesh:  // approximate: every mesh point counts as a point of a face
      face();
      slide.exact = false;
      break;
  }
  return slide;
}

/// The same for a rounded body (smooth_convex.hpp): the principal directions of its radius-of-
/// curvature tensor (Hess h at the outward normal, in the tangent plane), curvature 1 / radius.
SlideDirections roundedFeature(const SmoothConvex& body, const Eigen::Isometry3d& pose, const Eigen::Vector3d& outward,
                               const Eigen::Vector3d& t1, const Eigen::Vector3d& t2) {
  Support support;
  evaluateSupport(body, pose, outward, support);
  Eigen::Matrix2d radii;
  radii << t1.dot(support.hessian * t1), t1.dot(support.hessian * t2), t2.dot(support.hessian * t1), t2.dot(support.hessian * t2);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> principal(radii);
  SlideDirections slide;
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector2d v = principal.eigenvectors().col(i);
    slide.add(v[0] * t1 + v[1] * t2, 1.0 / principal.eigenvalues()[i]);
  }
  slide.exact = principal.eigenvalues()[0] > 0.0;
  return slide;
}

}  // namespace

CollisionModel::CollisionModel(CollisionModel&&) noexcept = default;
CollisionModel::~CollisionModel() = default;

CollisionModel::CollisionModel(const RobotModel& robot, std::vector<EnvironmentObject> environment,
                               const CollisionPairOptions& options)
    : robot_(&robot), environment_(std::move(environment)), geometry_(std::make_unique<Geometry>()) {
  const RobotDescription& description = robot.description();
  auto addShape = [this, &options](CollisionShape shape, const std::string& owner) {
    try {
      geometry_->per_shape.push_back(makeGeometry(shape.shape, options, shape));
      const Shape& s = shape.shape;
      geometry_->rounded.push_back(options.smoothing > 0.0 ? smoothConvex(s, options.smoothing) : SmoothConvex{});
      shape.bound_radius += geometry_->rounded.back().growth;  // the bounds stay conservative
      shape.bound_half_extents.array() += geometry_->rounded.back().growth;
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
  if (!options.enabled) return;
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
  if (options.prune_beyond > 0.0 && !pairs_.empty())
    pruneOverJointRanges(options.prune_beyond, options.home.size() > 0 ? options.home : robot.homeConfiguration());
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
  const int dof = robot_->dof();
  data.jacobian_a.setZero(6, dof);
  data.jacobian_b.setZero(6, dof);
  data.jacobian_derivative.setZero(6, dof);
  data.contact_rows.setZero(6, dof);
  data.contact_solved.setZero(6, dof);
  data.distance_gradient.setZero(dof);
  data.distance_hessian.setZero(dof, dof);
  return data;
}

void CollisionModel::calcShapePoses(const KinematicsData& kinematics, CollisionData& data) const {
  for (std::size_t s = 0; s < shapes_.size(); ++s) {
    const CollisionShape& shape = shapes_[s];
    const Eigen::Isometry3d& frame = shape.link >= 0 ? kinematics.link_pose[shape.link] : data.object_pose[shape.object];
    data.shape_pose[s] = frame * shape.origin;
  }
}

void CollisionModel::calcPairDistance(int p, CollisionData& data, double cutoff) const {
  const CollisionPair& pair = pairs_[p];
  const Geometry& g = *geometry_;
  PairDistance& out = data.pair[p];
  out.exact = true;
  out.unpolished = false;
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
  if (!rounded(p)) return;
  // The rounded bodies lie within their growths of the primitives: beyond the cutoff by more,
  // the pair only needs a lower bound (no Newton iteration).
  const double growth = geometry_->rounded[pair.a].growth + geometry_->rounded[pair.b].growth;
  if (out.distance - growth > cutoff) {
    out.distance -= growth;
    out.exact = false;
    return;
  }
  calcRoundedPairDistance(p, data);
}

bool CollisionModel::rounded(int p) const {
  return geometry_->rounded[pairs_[p].a].terms > 0 && geometry_->rounded[pairs_[p].b].terms > 0;
}

void CollisionModel::calcRoundedPairDistance(int p, CollisionData& data) const {
  PairDistance& out = data.pair[p];
  const int a = pairs_[p].a, b = pairs_[p].b;
  const SmoothDistance rounded = smoothSignedDistance(geometry_->rounded[a], data.shape_pose[a], geometry_->rounded[b],
                                                      data.shape_pose[b], -out.normal);
  out.distance = rounded.distance;
  out.point_a = rounded.point_a;
  out.point_b = rounded.point_b;
  out.normal = -rounded.direction;
  out.unpolished = !rounded.converged;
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
  calcGjkPairDistance(p, data);
  // Simplified hulls are grown by their inflation: the distance and the points move along n.
  const CollisionShape &a = shapes_[pairs_[p].a], &b = shapes_[pairs_[p].b];
  if (a.inflation == 0.0 && b.inflation == 0.0) return;
  PairDistance& out = data.pair[p];
  out.distance -= a.inflation + b.inflation;
  out.point_a -= a.inflation * out.normal;
  out.point_b += b.inflation * out.normal;
}

void CollisionModel::calcGjkPairDistance(int p, CollisionData& data) const {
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
  } else if (!rounded(p) && polished(shapes_[pair.a].shape.kind, shapes_[pair.b].shape.kind) &&
             (movingLink(shapes_[pair.a], data) >= 0 || movingLink(shapes_[pair.b], data) >= 0)) {  // static pairs: no gradient
    out.unpolished = polishNearestPoints(shapes_[pair.a].shape, pose_a, shapes_[pair.b].shape, pose_b, out) == Polish::Failed;
  }
  setNormalFromPoints(p, data);
}

int CollisionModel::movingLink(const CollisionShape& shape, const CollisionData& data) const {
  const int link = shape.link >= 0 ? shape.link : data.object_carrier[shape.object];
  return link >= 0 && !robot_->supportingCoordinates(link).empty() ? link : -1;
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
  for (std::size_t p = 0; p < pairs_.size(); ++p) calcPairDistanceBeyond(static_cast<int>(p), data, cutoff);
}

void CollisionModel::calcPairDistanceBeyond(int p, CollisionData& data, double cutoff) const {
  const int ia = pairs_[p].a, ib = pairs_[p].b;
  const CollisionShape& a = shapes_[ia];
  const CollisionShape& b = shapes_[ib];
  const Eigen::Vector3d center_a = data.shape_pose[ia] * a.bound_center;
  const Eigen::Vector3d center_b = data.shape_pose[ib] * b.bound_center;
  // The bounding spheres first (the cheap bound; most pairs are far), then sphere against box.
  const double sphere_bound = (center_a - center_b).norm() - a.bound_radius - b.bound_radius;
  const double lower_bound = sphere_bound > cutoff
                                 ? sphere_bound
                                 : std::max(distanceToBoundingBox(center_a, data.shape_pose[ib], b) - a.bound_radius,
                                            distanceToBoundingBox(center_b, data.shape_pose[ia], a) - b.bound_radius);
  if (lower_bound > cutoff) {
    data.pair[p].distance = lower_bound;
    data.pair[p].exact = false;
    return;
  }
  calcPairDistance(p, data, cutoff);
}

void CollisionCostParams::validate() const {
  if (!(std::isfinite(margin) && margin > 0.0) || !(std::isfinite(slope) && slope >= 0.0) ||
      !(std::isfinite(weight) && weight >= 0.0))
    throw InputError("collision cost: margin must be positive, slope and weight non-negative (got margin " +
                     std::to_string(margin) + ", slope " + std::to_string(slope) + ", weight " + std::to_string(weight) + ")");
}

double CollisionModel::pairCost(double d, const CollisionCostParams& c) {
  if (d > c.margin) return 0.0;
  if (d > 0.0) {  // w s u^3 (2 - u)
    const double u = (c.margin - d) / c.margin;
    return c.weight * c.slope * u * u * u * (2.0 - u);
  }
  return c.weight * c.slope * (1.0 - 2.0 * d / c.margin);
}

double CollisionModel::pairCostDerivative(double d, const CollisionCostParams& c) {
  if (d > c.margin) return 0.0;
  if (d > 0.0) {  // -2 w s / d_l u^2 (3 - 2 u)
    const double u = (c.margin - d) / c.margin;
    return -2.0 * c.weight * c.slope / c.margin * u * u * (3.0 - 2.0 * u);
  }
  return -2.0 * c.weight * c.slope / c.margin;
}

double CollisionModel::pairCostSecondDerivative(double d, const CollisionCostParams& c) {
  if (d > c.margin || d <= 0.0) return 0.0;
  const double u = (c.margin - d) / c.margin;  // 12 w s u (1 - u) / d_l^2
  return 12.0 * c.weight * c.slope / (c.margin * c.margin) * u * (1.0 - u);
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
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const PairDistance& pair = data.pair[p];
    if (!pair.exact || pair.distance > params.margin) continue;
    double slope = 0.0;
    residual[p] = pairResidual(pair.distance, params, &slope);
    addDistanceGradient(kinematics, data, static_cast<int>(p), slope, jacobian.row(static_cast<Eigen::Index>(p)).transpose());
  }
}

double CollisionModel::pairResidual(double distance, const CollisionCostParams& params, double* derivative) {
  double slope = 0.0, residual = 0.0;
  const double root = std::sqrt(2.0 * params.weight * params.slope);
  if (distance > params.margin) {
    residual = 0.0;
  } else if (distance > 0.0) {  // rho = sqrt(2 w s) u^(3/2) sqrt(2 - u), rho' = c' / rho in closed form
    const double u = (params.margin - distance) / params.margin, root_u = std::sqrt(u), tail = std::sqrt(2.0 - u);
    residual = root * u * root_u * tail;
    slope = -root / params.margin * root_u * (3.0 - 2.0 * u) / tail;
  } else {
    const double inside = std::sqrt(1.0 - 2.0 * distance / params.margin);
    residual = root * inside;
    slope = -root / (params.margin * inside);
  }
  if (derivative) *derivative = slope;
  return residual;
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
  const PairDistance& pair = data.pair[p];
  const int link_a = movingLink(shapes_[pairs_[p].a], data), link_b = movingLink(shapes_[pairs_[p].b], data);
  if (link_a >= 0) robot_->addProjectedPointJacobian(kinematics, link_a, pair.point_a, pair.normal, scale, row);
  if (link_b >= 0) robot_->addProjectedPointJacobian(kinematics, link_b, pair.point_b, pair.normal, -scale, row);
}

double CollisionModel::calcCostAndGradient(const KinematicsData& kinematics, CollisionData& data,
                                           const CollisionCostParams& params,
                                           Eigen::Ref<Eigen::VectorXd> gradient) const {
  calcDistances(kinematics, data, params.margin);
  return calcCostAndGradientAtDistances(kinematics, data, params, gradient);
}

double CollisionModel::calcCostAndGradientAtDistances(const KinematicsData& kinematics, const CollisionData& data,
                                                      const CollisionCostParams& params, Eigen::Ref<Eigen::VectorXd> gradient) const {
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

void CollisionModel::calcPairDistanceHessian(const KinematicsData& kinematics, CollisionData& data, int p) const {
  const CollisionPair& pair = pairs_[p];
  PairDistance& out = data.pair[p];
  const CollisionShape& shape_a = shapes_[pair.a];
  const CollisionShape& shape_b = shapes_[pair.b];
  const Eigen::Vector3d n = out.normal;
  const double d = out.distance;
  const Eigen::Index dof = robot_->dof();
  // Tangent basis T = (t1, t2) of the plane normal to n; the outward normals are -n (a) and n (b).
  const Eigen::Vector3d t1 = n.cross(std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d t2 = n.cross(t1);
  const bool smooth = rounded(p);
  SlideDirections slide_a = smooth ? roundedFeature(geometry_->rounded[pair.a], data.shape_pose[pair.a], -n, t1, t2)
                                   : nearestFeature(shape_a.shape, data.shape_pose[pair.a], out.point_a, -n, t1, t2);
  SlideDirections slide_b = smooth ? roundedFeature(geometry_->rounded[pair.b], data.shape_pose[pair.b], n, t1, t2)
                                   : nearestFeature(shape_b.shape, data.shape_pose[pair.b], out.point_b, n, t1, t2);
  const bool capsules = geometry_->as_capsule[pair.a] && geometry_->as_capsule[pair.b];
  // A rounded pair in penetration: Newton starts from FCL's contact query, so which local
  // maximum of sigma (which penetration direction) it reaches can change between nearby poses.
  out.hessian_exact = slide_a.exact && slide_b.exact && (d > 0.0 || capsules) && !out.unpolished;

  // Frame Jacobians of the material points at p_a, p_b (the carrier moves a carried object).
  const int link_a = movingLink(shape_a, data), link_b = movingLink(shape_b, data);
  if (link_a >= 0) robot_->calcFrameJacobian(kinematics, link_a, out.point_a, data.jacobian_a); else data.jacobian_a.setZero();
  if (link_b >= 0) robot_->calcFrameJacobian(kinematics, link_b, out.point_b, data.jacobian_b); else data.jacobian_b.setZero();

  // grad d = n^T (J^v_a - J^v_b); B = [T^T (J^v_a - J^v_b); (n x e_ai)^T J^w_a; (n x e_bi)^T J^w_b].
  Eigen::Matrix<double, 6, 3> projection = Eigen::Matrix<double, 6, 3>::Zero();
  projection.row(0) = t1.transpose();
  projection.row(1) = t2.transpose();
  for (int i = 0; i < slide_a.count; ++i) projection.row(2 + i) = n.cross(slide_a.direction[i]).transpose();
  for (int i = 0; i < slide_b.count; ++i) projection.row(4 + i) = n.cross(slide_b.direction[i]).transpose();
  for (Eigen::Index j = 0; j < dof; ++j) {
    const Eigen::Vector3d relative = data.jacobian_a.col(j).head<3>() - data.jacobian_b.col(j).head<3>();
    data.distance_gradient[j] = n.dot(relative);
    data.contact_rows.col(j).head<2>() = projection.topRows<2>() * relative;
    data.contact_rows.col(j).segment<2>(2) = projection.middleRows<2>(2) * data.jacobian_a.col(j).tail<3>();
    data.contact_rows.col(j).tail<2>() = projection.bottomRows<2>() * data.jacobian_b.col(j).tail<3>();
  }

  // A = [d I, P_a, P_b; P_a^T, -K_a, 0; P_b^T, 0, -K_b]; unused slide slots are decoupled (1 on
  // the diagonal, zero rows of B).
  const std::array<SlideDirections*, 2> slides{&slide_a, &slide_b};
  auto system = [&]() {
    Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
    a(0, 0) = a(1, 1) = d;
    for (int side = 0; side < 2; ++side) {
      const SlideDirections& slide = *slides[side];
      for (int i = 0; i < 2; ++i) {
        const int k = 2 + 2 * side + i;
        if (i >= slide.count) {
          a(k, k) = 1.0;
          continue;
        }
        a(0, k) = a(k, 0) = t1.dot(slide.direction[i]);
        a(1, k) = a(k, 1) = t2.dot(slide.direction[i]);
        a(k, k) = -slide.curvature[i];
      }
    }
    return a;
  };
  const Eigen::Matrix<double, 6, 6> a = system();
  const Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu(a);
  Eigen::Matrix<double, 6, 6> inverse;
  if (lu.rcond() > 1e-10) {
    inverse = lu.inverse();
  } else {
    // Non-unique nearest points (parallel faces, edges or segments, touching vertices): the
    // pseudo-inverse. Exact if B has no component in the null space of A (the motion keeps the
    // contact set degenerate, e.g. a box edge that stays parallel to a face); otherwise d has a
    // kink there and its curvature in those directions is left out.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(a);
    const double largest = eigen.eigenvalues().cwiseAbs().maxCoeff(), scale = data.contact_rows.cwiseAbs().maxCoeff();
    inverse.setZero();
    for (int i = 0; i < 6; ++i) {
      const Eigen::Matrix<double, 6, 1> v = eigen.eigenvectors().col(i);
      if (std::abs(eigen.eigenvalues()[i]) > 1e-10 * largest) {
        inverse.noalias() += v * v.transpose() / eigen.eigenvalues()[i];
      } else {
        double leak = 0.0;  // max_j |v^T B_j|
        for (Eigen::Index j = 0; j < dof; ++j) leak = std::max(leak, std::abs(v.dot(data.contact_rows.col(j))));
        if (leak > 1e-9 * scale) out.hessian_exact = false;
      }
    }
  }

  // Hess d = B^T A^-1 B + n^T (H_a(p_a) - H_b(p_b)).
  data.contact_solved.noalias() = inverse.lazyProduct(data.contact_rows);
  data.distance_hessian.noalias() = data.contact_rows.transpose().lazyProduct(data.contact_solved);
  for (int side = 0; side < 2; ++side) {
    const int link = side == 0 ? link_a : link_b;
    if (link < 0) continue;
    const Eigen::Vector3d& point = side == 0 ? out.point_a : out.point_b;
    const double sign = side == 0 ? 1.0 : -1.0;
    for (const int k : robot_->supportingCoordinates(link)) {  // row k: n^T dJ^v/dq_k
      robot_->calcFrameJacobianDerivative(kinematics, link, point, k, data.jacobian_derivative);
      for (Eigen::Index j = 0; j < dof; ++j) data.distance_hessian(k, j) += sign * n.dot(data.jacobian_derivative.col(j).head<3>());
    }
  }
  for (Eigen::Index j = 0; j < dof; ++j)  // symmetric up to rounding: make it exactly so
    for (Eigen::Index i = j + 1; i < dof; ++i)
      data.distance_hessian(i, j) = data.distance_hessian(j, i) = 0.5 * (data.distance_hessian(i, j) + data.distance_hessian(j, i));
}

void CollisionModel::calcDistanceHessian(const KinematicsData& kinematics, CollisionData& data, int pair,
                                         Eigen::Ref<Eigen::VectorXd> gradient, Eigen::Ref<Eigen::MatrixXd> hessian) const {
  assert(data.pair[pair].exact);
  calcPairDistanceHessian(kinematics, data, pair);
  gradient = data.distance_gradient;
  hessian = data.distance_hessian;
}

int CollisionModel::countApproximateHessians(const KinematicsData& kinematics, CollisionData& data, double margin,
                                             int* within) const {
  int approximate = 0, count = 0;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const PairDistance& pair = data.pair[p];
    if (!pair.exact || pair.distance > margin) continue;
    ++count;
    calcPairDistanceHessian(kinematics, data, static_cast<int>(p));
    approximate += !pair.hessian_exact;
  }
  if (within) *within = count;
  return approximate;
}

double CollisionModel::calcCostGradientAndHessian(const KinematicsData& kinematics, CollisionData& data,
                                                  const CollisionCostParams& params, Eigen::Ref<Eigen::VectorXd> gradient,
                                                  Eigen::Ref<Eigen::MatrixXd> hessian) const {
  calcDistances(kinematics, data, params.margin);
  return calcCostGradientAndHessianAtDistances(kinematics, data, params, gradient, hessian);
}

double CollisionModel::calcCostGradientAndHessianAtDistances(const KinematicsData& kinematics, CollisionData& data,
                                                             const CollisionCostParams& params, Eigen::Ref<Eigen::VectorXd> gradient,
                                                             Eigen::Ref<Eigen::MatrixXd> hessian) const {
  gradient.setZero();
  hessian.setZero();
  data.approximate_hessians = 0;
  const Eigen::Index dof = robot_->dof();
  double cost = 0.0;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const PairDistance& pair = data.pair[p];
    if (!pair.exact || pair.distance > params.margin) continue;
    cost += pairCost(pair.distance, params);
    calcPairDistanceHessian(kinematics, data, static_cast<int>(p));
    data.approximate_hessians += !pair.hessian_exact;
    const double first = pairCostDerivative(pair.distance, params), second = pairCostSecondDerivative(pair.distance, params);
    const Eigen::VectorXd& g = data.distance_gradient;
    gradient += first * g;
    hessian += first * data.distance_hessian;  // + c'' g g^T
    if (second != 0.0)
      for (Eigen::Index j = 0; j < dof; ++j)
        if (g[j] != 0.0)
          for (Eigen::Index i = 0; i < dof; ++i) hessian(i, j) += second * g[i] * g[j];
  }
  return cost;
}

}  // namespace rhomp::robot
