#include "robot/convex_hull.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include "common/input_error.hpp"

namespace rhomp::robot {

TriangleMesh convexHull(const TriangleMesh& mesh, const std::string& source, double outside_tolerance) {
  std::vector<coordT> points;
  points.reserve(3 * mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) points.insert(points.end(), {v.x(), v.y(), v.z()});
  // Qhull reports to a FILE*: a temporary one, read back for the message.
  const std::unique_ptr<FILE, int (*)(FILE*)> errors(std::tmpfile(), &std::fclose);
  FILE* const error_file = errors ? errors.get() : stderr;  // no temporary file: Qhull's words on stderr
  qhT qh_state;
  qhT* qh = &qh_state;
  qh_zero(qh, error_file);
  // Triangulated facets; Wn: points less than n above a facet are not made hull vertices.
  std::string options = "qhull Qt";
  if (outside_tolerance > 0.0) options += " W" + std::to_string(outside_tolerance);
  const int status = qh_new_qhull(qh, 3, static_cast<int>(mesh.vertices.size()), points.data(), /*ismalloc=*/False,
                                  options.data(), nullptr, error_file);
  TriangleMesh hull;
  if (status == 0) {
    std::map<int, int> index;  // Qhull point id -> hull vertex
    facetT* facet;
    FORALLfacets {
      int corner[3], n = 0;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) {
        if (n == 3) break;
        const int id = qh_pointid(qh, vertex->point);
        const auto [it, added] = index.emplace(id, static_cast<int>(hull.vertices.size()));
        if (added) hull.vertices.push_back(mesh.vertices[static_cast<std::size_t>(id)]);
        corner[n++] = it->second;
      }
      if (n != 3) continue;
      const Eigen::Vector3d& a = hull.vertices[corner[0]];
      const Eigen::Vector3d normal(facet->normal[0], facet->normal[1], facet->normal[2]);
      if ((hull.vertices[corner[1]] - a).cross(hull.vertices[corner[2]] - a).dot(normal) < 0.0) std::swap(corner[1], corner[2]);
      hull.triangles.emplace_back(corner[0], corner[1], corner[2]);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int long_blocks = 0, long_bytes = 0;
  qh_memfreeshort(qh, &long_blocks, &long_bytes);
  if (status != 0 || hull.triangles.size() < 4) {
    std::string reason;
    if (errors) {
      std::rewind(errors.get());
      for (int c; (c = std::fgetc(errors.get())) != EOF && reason.size() < 300;) reason += c == '\n' ? ' ' : static_cast<char>(c);
    }
    throw InputError(source + ": no convex hull of its " + std::to_string(mesh.vertices.size()) +
                     " vertices (a flat or degenerate mesh?)" + (reason.empty() ? "" : ": Qhull: " + reason));
  }
  return hull;
}

namespace {

/// Distance from p to the triangle (a, b, c): the closest point by its Voronoi region (Ericson,
/// Real-Time Collision Detection, 5.1.5).
double pointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return ap.norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return bp.norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return cp.norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denominator = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denominator) + ac * (vc * denominator))).norm();
}

}  // namespace

SimplifiedHull simplifyHull(const TriangleMesh& hull, double tolerance, const std::string& source) {
  SimplifiedHull result;
  result.mesh = convexHull(hull, source, tolerance);
  // How far the vertices lie outside: the distance to the nearest triangle of the simplified hull
  // for those outside a face plane (the others are inside, at 0).
  const TriangleMesh& m = result.mesh;
  for (const Eigen::Vector3d& p : hull.vertices) {
    bool outside = false;
    for (const Eigen::Vector3i& t : m.triangles) {
      const Eigen::Vector3d& a = m.vertices[t[0]];
      if ((m.vertices[t[1]] - a).cross(m.vertices[t[2]] - a).dot(p - a) > 0.0) {
        outside = true;
        break;
      }
    }
    if (!outside) continue;
    double nearest = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3i& t : m.triangles)
      nearest = std::min(nearest, pointTriangleDistance(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]));
    result.inflation = std::max(result.inflation, nearest);
  }
  return result;
}

}  // namespace rhomp::robot
