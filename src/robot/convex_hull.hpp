#pragma once
/// @file
/// Convex hulls of triangle meshes (Qhull), for fast mesh collision: GJK on the hull's support
/// function instead of a triangle BVH.

#include <string>

#include "robot/mesh_loader.hpp"

namespace rhomp::robot {

/// The convex hull of the mesh's vertices as a triangle mesh, its triangles counter-clockwise
/// seen from outside, holding only the hull's vertices. Throws InputError naming `source` when
/// the vertices span no volume (a flat or degenerate mesh) or Qhull fails otherwise.
TriangleMesh convexHull(const TriangleMesh& mesh, const std::string& source);

}  // namespace rhomp::robot
