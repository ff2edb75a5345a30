#pragma once
/// @file
/// Primitives smoothed into strictly convex bodies, for a signed distance that is C-infinity in
/// the poses (no kinks where flat faces, edges or segments lie parallel).
///
/// A box, cylinder or capsule is replaced by a Minkowski sum of ellipsoids with support function
///   h(u) = sum_k sqrt(u^T M_k u),  M_k diagonal in the shape frame,
/// with a rounding length r:
///   box (half extents e):          M_i = e_i^2 E_ii + r^2 I,                          i = 1..3
///   cylinder (radius R, half length L): M_1 = L^2 E_zz + r^2 I, M_2 = R^2 (E_xx + E_yy) + r^2 I
///   capsule:                       M_1 = L^2 E_zz + r^2 I, M_2 = R^2 I
///   sphere:                        M = R^2 I (unchanged).
/// Each term exceeds the exact one (e |u_i|, L |u_z|, R |u_xy|) by at most r, so the smoothed body
/// contains the primitive and lies within `growth` = (number of rounded terms) r of it: a pair's
/// distance is conservative by at most the sum of its two growths. Flat faces become surfaces of
/// radius about e^2 / r.
/// Support point s(u) = grad h(u); the Hessian of h at u, restricted to the plane normal to u, is
/// the surface's radius-of-curvature tensor at s(u).
///
/// Signed distance of two such bodies a, b: d = max_{|u| = 1} sigma(u), sigma(u) = -h_a(u) - h_b(-u)
/// (u from a to b; separation along u, minus the penetration depth when they overlap), by Newton's
/// method on the sphere. At the maximum s_b(-u) - s_a(u) = d u: the nearest points.

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "robot/shape.hpp"

namespace rhomp::robot {

struct SmoothConvex {
  int terms = 0;
  std::array<Eigen::Vector3d, 3> diagonal;  ///< of M_k, shape frame
  double growth = 0.0;                      ///< [m] bound on how far it lies outside the primitive
};

/// The smoothed primitive (rounding > 0); a mesh has none (terms = 0).
SmoothConvex smoothConvex(const Shape& shape, double rounding);

/// h, s = grad h and Hess h at the world direction u (unit) of the body at world pose `pose`.
struct Support {
  double value = 0.0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
};
void evaluateSupport(const SmoothConvex& body, const Eigen::Isometry3d& pose, const Eigen::Vector3d& u, Support& out);

struct SmoothDistance {
  double distance = 0.0;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  ///< u: unit, from a to b
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();     ///< s_a(u), s_b(-u): the nearest points, world frame
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();
  int iterations = 0;
  /// false: the Newton iteration stopped before |grad sigma| <= 1e-12 m, or ended where sigma's
  /// curvature on the sphere is not negative (a saddle; deep penetration only).
  bool converged = false;
};

/// Maximizes sigma from the unit direction `start` (from a to b; the exact primitives' nearest
/// points give a good one). Allocates nothing.
SmoothDistance smoothSignedDistance(const SmoothConvex& a, const Eigen::Isometry3d& pose_a, const SmoothConvex& b,
                                    const Eigen::Isometry3d& pose_b, const Eigen::Vector3d& start);

}  // namespace rhomp::robot
