#include "scenario/scene_file.hpp"

#include <filesystem>
#include <set>

#include "common/input_error.hpp"
#include "common/pose.hpp"
#include "scenario/scenario_keys.hpp"
#include "scenario/yaml_reader.hpp"

namespace rhomp::scenario {

robot::Shape readShape(const YamlReader& reader, const YAML::Node& object, const std::string& key) {
  const YAML::Node type = object["shape"];
  const std::string name = type.IsDefined() && type.IsScalar() ? type.Scalar() : "";
  if (name == "sphere") return robot::Shape::sphere(reader.positive(object["radius"], key + ".radius"));
  if (name == "box") return robot::Shape::box(reader.vector3(object["size"], key + ".size", true));
  if (name == "cylinder" || name == "capsule") {
    const double radius = reader.positive(object["radius"], key + ".radius");
    const double length = reader.positive(object["length"], key + ".length");
    return name == "cylinder" ? robot::Shape::cylinder(radius, length) : robot::Shape::capsule(radius, length);
  }
  if (name == "mesh") {
    robot::Shape mesh;
    mesh.kind = robot::Shape::Kind::Mesh;
    mesh.mesh_file = reader.relativePath(reader.string(object["file"], key + ".file"));
    if (reader.has(object, "scale")) mesh.mesh_scale = reader.vector3(object["scale"], key + ".scale", true);
    return mesh;
  }
  reader.fail(type.IsDefined() ? type : object, key + ".shape", "expected sphere, box, cylinder, capsule or mesh, got " +
                                                                    YamlReader::text(type));
}

robot::EnvironmentObject readObject(const YamlReader& reader, const YAML::Node& object, const std::string& key) {
  reader.expectMap(object, key, keyNames("objects[]"));
  robot::EnvironmentObject entry;
  entry.name = reader.string(object["name"], key + ".name");
  entry.shape = readShape(reader, object, key);
  const Eigen::Vector3d position = reader.vector3(object["position"], key + ".position");
  const Eigen::Vector3d rpy = reader.has(object, "rpy") ? reader.vector3(object["rpy"], key + ".rpy") : Eigen::Vector3d::Zero();
  entry.pose = poseFromXyzRpy(position, rpy);
  return entry;
}

std::vector<robot::EnvironmentObject> readSceneFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path + ": scene file not found");  // names the kind
  YamlReader reader(path);
  const YAML::Node& root = reader.root();
  if (!root.IsMap()) reader.fail(root, "(top level)", "expected a map with the key 'objects'");
  reader.expectMap(root, "", keyNames("scene file"));
  const YAML::Node objects = root["objects"];
  if (!objects.IsDefined() || !objects.IsSequence())
    reader.fail(objects, "objects", "expected a list of objects, got " + YamlReader::text(objects));
  std::vector<robot::EnvironmentObject> result;
  std::set<std::string> names;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const YAML::Node object = objects[i];
    const std::string key = "objects[" + std::to_string(i) + "]";
    reader.setEnclosing(object);
    robot::EnvironmentObject entry = readObject(reader, object, key);
    if (!names.insert(entry.name).second) reader.fail(object["name"], key + ".name", "'" + entry.name + "' is defined twice");
    result.push_back(std::move(entry));
  }
  return result;
}

}  // namespace rhomp::scenario
