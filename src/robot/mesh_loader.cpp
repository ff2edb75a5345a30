#include "robot/mesh_loader.hpp"

#include <fstream>
#include <iomanip>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "common/input_error.hpp"

namespace rhomp::robot {

namespace {

void appendNode(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent_transform,
                const Eigen::Vector3d& scale, TriangleMesh& mesh) {
  const aiMatrix4x4 transform = parent_transform * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& source = *scene.mMeshes[node.mMeshes[m]];
    const int first = static_cast<int>(mesh.vertices.size());
    for (unsigned v = 0; v < source.mNumVertices; ++v) {
      const aiVector3D p = transform * source.mVertices[v];
      mesh.vertices.emplace_back(scale.x() * p.x, scale.y() * p.y, scale.z() * p.z);
    }
    for (unsigned f = 0; f < source.mNumFaces; ++f) {
      const aiFace& face = source.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines left by triangulation
      // A mirroring scale (negative determinant) turns the triangles over: keep them counter-clockwise.
      const bool mirrored = scale.prod() < 0.0;
      mesh.triangles.emplace_back(first + static_cast<int>(face.mIndices[0]),
                                  first + static_cast<int>(face.mIndices[mirrored ? 2 : 1]),
                                  first + static_cast<int>(face.mIndices[mirrored ? 1 : 2]));
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) appendNode(scene, *node.mChildren[c], transform, scale, mesh);
}

}  // namespace

TriangleMesh loadTriangleMesh(const std::string& path, const Eigen::Vector3d& scale) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode)
    throw InputError(path + ": cannot read collision mesh: " + importer.GetErrorString());
  TriangleMesh mesh;
  appendNode(*scene, *scene->mRootNode, aiMatrix4x4(), scale, mesh);
  if (mesh.triangles.empty()) throw InputError(path + ": collision mesh has no triangles");
  return mesh;
}

void writeObjFile(const TriangleMesh& mesh, const std::string& path, const std::string& comment) {
  std::ofstream out(path);
  out << "# " << comment << "\n" << std::setprecision(9);
  for (const Eigen::Vector3d& v : mesh.vertices) out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const Eigen::Vector3i& t : mesh.triangles) out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  if (!out.flush()) throw InputError(path + ": cannot write the mesh file");
}

}  // namespace rhomp::robot
