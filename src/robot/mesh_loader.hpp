#pragma once
/// @file
/// Triangle meshes from files (STL, OBJ, DAE, PLY, ... through assimp), for collision BVHs.

#include <string>
#include <vector>

#include <Eigen/Core>

namespace rhomp::robot {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

/// Loads every mesh of the file into one triangle soup, each vertex multiplied by `scale`.
/// Throws InputError naming the file if it cannot be read or holds no triangles.
TriangleMesh loadTriangleMesh(const std::string& path, const Eigen::Vector3d& scale);

/// Writes the mesh as a Wavefront OBJ file (vertices and triangles only). Throws InputError naming
/// the file if it cannot be written.
void writeObjFile(const TriangleMesh& mesh, const std::string& path, const std::string& comment);

}  // namespace rhomp::robot
