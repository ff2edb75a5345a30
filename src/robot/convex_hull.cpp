#include "robot/convex_hull.hpp"

#include <cstdio>
#include <map>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include "common/input_error.hpp"

namespace rhomp::robot {

TriangleMesh convexHull(const TriangleMesh& mesh, const std::string& source) {
  std::vector<coordT> points;
  points.reserve(3 * mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) points.insert(points.end(), {v.x(), v.y(), v.z()});
  // Qhull reports to a FILE*: a temporary one, read back for the message.
  const std::unique_ptr<FILE, int (*)(FILE*)> errors(std::tmpfile(), &std::fclose);
  qhT qh_state;
  qhT* qh = &qh_state;
  qh_zero(qh, errors.get());
  char options[] = "qhull Qt";  // triangulated facets
  const int status = qh_new_qhull(qh, 3, static_cast<int>(mesh.vertices.size()), points.data(), /*ismalloc=*/False,
                                  options, nullptr, errors.get());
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
    std::rewind(errors.get());
    for (int c; (c = std::fgetc(errors.get())) != EOF && reason.size() < 300;) reason += c == '\n' ? ' ' : static_cast<char>(c);
    throw InputError(source + ": no convex hull of its " + std::to_string(mesh.vertices.size()) +
                     " vertices (a flat or degenerate mesh?)" + (reason.empty() ? "" : ": Qhull: " + reason));
  }
  return hull;
}

}  // namespace rhomp::robot
