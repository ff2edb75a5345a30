#include "robot/smooth_convex.hpp"

#include <algorithm>
#include <cmath>

namespace rhomp::robot {

SmoothConvex smoothConvex(const Shape& shape, double rounding) {
  SmoothConvex body;
  const Eigen::Vector3d round = Eigen::Vector3d::Constant(rounding * rounding);
  auto add = [&body](const Eigen::Vector3d& diagonal) { body.diagonal[body.terms++] = diagonal; };
  auto axis = [](int i, double length) { Eigen::Vector3d v = Eigen::Vector3d::Zero(); v[i] = length * length; return v; };
  const double half_length = 0.5 * shape.length, r2 = shape.radius * shape.radius;
  switch (shape.kind) {
    case Shape::Kind::Sphere:
      add(Eigen::Vector3d::Constant(r2));
      break;
    case Shape::Kind::Box:
      for (int i = 0; i < 3; ++i) add(axis(i, 0.5 * shape.box_size[i]) + round);
      body.growth = 3.0 * rounding;
      break;
    case Shape::Kind::Cylinder:
      add(axis(2, half_length) + round);
      add(Eigen::Vector3d(r2, r2, 0.0) + round);
      body.growth = 2.0 * rounding;
      break;
    case Shape::Kind::Capsule:
      add(axis(2, half_length) + round);
      add(Eigen::Vector3d::Constant(r2));
      body.growth = rounding;
      break;
    case Shape::Kind::Mesh:
      break;
  }
  return body;
}

namespace {

/// h, s and Hess h in the body's own frame (v: a unit direction there).
void evaluateLocalSupport(const SmoothConvex& body, const Eigen::Vector3d& v, Support& out) {
  // h(v) = sum_k sqrt(v^T M_k v), s = sum_k M_k v / s_k, Hess h = sum_k M_k / s_k - (M_k v)(M_k v)^T / s_k^3.
  out.value = 0.0;
  out.point.setZero();
  out.hessian.setZero();
  for (int k = 0; k < body.terms; ++k) {
    const Eigen::Vector3d mv = body.diagonal[k].cwiseProduct(v);
    const double s = std::sqrt(v.dot(mv));
    if (!(s > 0.0)) continue;  // a degenerate term (a zero-size primitive) contributes nothing
    out.value += s;
    out.point += mv / s;
    out.hessian.diagonal() += body.diagonal[k] / s;
    out.hessian.noalias() -= mv * mv.transpose() / (s * s * s);
  }
}

}  // namespace

void evaluateSupport(const SmoothConvex& body, const Eigen::Isometry3d& pose, const Eigen::Vector3d& u, Support& out) {
  const Eigen::Matrix3d& rotation = pose.linear();
  Support local;
  evaluateLocalSupport(body, rotation.transpose() * u, local);
  out.value = local.value + u.dot(pose.translation());
  out.point = pose.translation() + rotation * local.point;
  out.hessian.noalias() = rotation * local.hessian * rotation.transpose();
}

SmoothDistance smoothSignedDistance(const SmoothConvex& a, const Eigen::Isometry3d& pose_a, const SmoothConvex& b,
                                    const Eigen::Isometry3d& pose_b, const Eigen::Vector3d& start) {
  constexpr double gradient_tolerance = 1e-12;  // [m]: |T^T (s_b - s_a)|
  SmoothDistance result;
  // In a's frame: a's support needs no transformation, b's the relative pose.
  const Eigen::Isometry3d b_in_a = pose_a.inverse() * pose_b;
  auto evaluate = [&](const Eigen::Vector3d& u, Support& at_a, Support& at_b) {
    evaluateLocalSupport(a, u, at_a);
    evaluateSupport(b, b_in_a, -u, at_b);
    return -at_a.value - at_b.value;
  };
  Eigen::Vector3d u = (pose_a.linear().transpose() * start).normalized();
  Support at_a, at_b, trial_a, trial_b;
  double sigma = evaluate(u, at_a, at_b);
  for (int iteration = 0; iteration < 60; ++iteration) {
    // On the sphere: grad sigma = T^T (s_b - s_a); -Hess sigma = N = T^T (H_a + H_b) T + sigma I
    // (the radii of curvature of both bodies plus their separation): positive at a maximum.
    const Eigen::Vector3d t1 = u.cross(std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).normalized();
    const Eigen::Vector3d t2 = u.cross(t1);
    const Eigen::Vector3d difference = at_b.point - at_a.point;
    const Eigen::Vector2d g(t1.dot(difference), t2.dot(difference));
    const Eigen::Matrix3d curvature = at_a.hessian + at_b.hessian;
    Eigen::Matrix2d n;
    n << t1.dot(curvature * t1) + sigma, t1.dot(curvature * t2), t2.dot(curvature * t1), t2.dot(curvature * t2) + sigma;
    const bool definite = n(0, 0) > 0.0 && n.determinant() > 0.0;
    if (g.norm() <= gradient_tolerance) {
      result.converged = definite;
      break;
    }
    // Newton where the model is concave, else a gradient step scaled by the curvature.
    Eigen::Vector2d step = definite ? Eigen::Vector2d(n.inverse() * g)
                                    : Eigen::Vector2d(g / (std::abs(n.trace()) + std::abs(sigma) + 1e-6));
    if (step.norm() > 0.5) step *= 0.5 / step.norm();  // at most about 30 degrees per iteration
    // Close to the maximum sigma's increase (|g|^2 / N) is below its rounding: full Newton steps.
    const bool local = definite && step.norm() < 1e-6;
    bool accepted = false;
    for (double length = 1.0; length > 1e-12; length *= 0.5) {
      const Eigen::Vector3d candidate = (u + length * (step[0] * t1 + step[1] * t2)).normalized();
      const double value = evaluate(candidate, trial_a, trial_b);
      if (value >= sigma || local) {
        u = candidate, sigma = value, at_a = trial_a, at_b = trial_b;
        accepted = true;
        break;
      }
    }
    ++result.iterations;
    if (!accepted) {  // no ascent left above rounding
      result.converged = definite && g.norm() <= 1e3 * gradient_tolerance;
      break;
    }
  }
  result.distance = sigma;  // back to the world frame
  result.direction = pose_a.linear() * u;
  result.point_a = pose_a * at_a.point;
  result.point_b = pose_a * at_b.point;
  return result;
}

}  // namespace rhomp::robot
