#pragma once
/// @file
/// Collision geometry as plain data: what a URDF <collision> element or a scene object describes.

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rhomp::robot {

/// A geometric primitive or a triangle mesh, in its own frame (URDF conventions: box centred;
/// cylinder and capsule centred with their axis along z).
struct Shape {
  enum class Kind { Sphere, Box, Cylinder, Capsule, Mesh };
  Kind kind = Kind::Sphere;
  double radius = 0.0;                       ///< sphere, cylinder, capsule
  double length = 0.0;                       ///< cylinder, capsule: length of the straight part
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();  ///< box: full edge lengths
  std::string mesh_file;                     ///< mesh: resolved file path
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();

  static Shape sphere(double r) { Shape s; s.kind = Kind::Sphere; s.radius = r; return s; }
  static Shape box(const Eigen::Vector3d& size) { Shape s; s.kind = Kind::Box; s.box_size = size; return s; }
  static Shape cylinder(double r, double l) { Shape s; s.kind = Kind::Cylinder; s.radius = r; s.length = l; return s; }
  static Shape capsule(double r, double l) { Shape s; s.kind = Kind::Capsule; s.radius = r; s.length = l; return s; }
};

const char* toString(Shape::Kind kind);

}  // namespace rhomp::robot
