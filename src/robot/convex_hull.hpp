#pragma once
/// @file
/// Convex hulls of triangle meshes (Qhull), for fast mesh collision: GJK on the hull's support
/// function instead of a triangle BVH.

#include <string>

#include "robot/mesh_loader.hpp"

namespace rhomp::robot {

/// The convex hull of the mesh's vertices as a triangle mesh, its triangles counter-clockwise
/// seen from outside, holding only the hull's vertices. With `outside_tolerance` > 0 [m], points
/// less than that above a facet are not made vertices (Qhull's W option): fewer vertices, some
/// points slightly outside. Throws InputError naming `source` when the vertices span no volume
/// (a flat or degenerate mesh) or Qhull fails otherwise.
TriangleMesh convexHull(const TriangleMesh& mesh, const std::string& source, double outside_tolerance = 0.0);

/// A hull of fewer vertices (convexHull with `tolerance`) and `inflation` [m], the largest
/// distance of a vertex of `hull` outside it (point-triangle distances, exact). The simplified
/// hull lies inside `hull`, and grown by `inflation` it contains `hull`: distances to it minus
/// `inflation` are conservative.
struct SimplifiedHull {
  TriangleMesh mesh;
  double inflation = 0.0;
};
SimplifiedHull simplifyHull(const TriangleMesh& hull, double tolerance, const std::string& source);

}  // namespace rhomp::robot
