#include "scenario/scene_file.hpp"

#include <cmath>
#include <filesystem>
#include <set>

#include <yaml-cpp/yaml.h>

#include "common/input_error.hpp"
#include "common/pose.hpp"

namespace rhomp::scenario {

namespace {

struct Reader {
  std::string file;
  YAML::Mark enclosing;  ///< where the current object starts, for keys that are missing

  [[noreturn]] void fail(const YAML::Node& node, const std::string& key, const std::string& problem) const {
    const YAML::Mark mark = node.IsDefined() ? node.Mark() : enclosing;
    const int line = mark.line >= 0 ? mark.line + 1 : 0;
    throw InputError(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + key + ": " + problem);
  }

  static std::string text(const YAML::Node& node) {
    if (!node.IsDefined() || node.IsNull()) return "(missing)";
    YAML::Emitter out;
    out << YAML::Flow << node;
    return std::string("'") + out.c_str() + "'";
  }

  double number(const YAML::Node& node, const std::string& key, bool positive) const {
    double value = 0.0;
    if (!node.IsDefined() || !node.IsScalar() || !YAML::convert<double>::decode(node, value) || !std::isfinite(value))
      fail(node, key, "expected a finite number, got " + text(node));
    if (positive && value <= 0.0) fail(node, key, "expected a positive number, got " + text(node));
    return value;
  }

  Eigen::Vector3d vector3(const YAML::Node& node, const std::string& key, bool positive) const {
    if (!node.IsDefined() || !node.IsSequence() || node.size() != 3) fail(node, key, "expected a list of 3 numbers, got " + text(node));
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = number(node[i], key + "[" + std::to_string(i) + "]", positive);
    return v;
  }

  robot::Shape shape(const YAML::Node& object, const std::string& key) const {
    const YAML::Node type = object["shape"];
    const std::string name = type.IsDefined() && type.IsScalar() ? type.as<std::string>() : "";
    if (name == "sphere") return robot::Shape::sphere(number(object["radius"], key + ".radius", true));
    if (name == "box") return robot::Shape::box(vector3(object["size"], key + ".size", true));
    if (name == "cylinder" || name == "capsule") {
      const double radius = number(object["radius"], key + ".radius", true);
      const double length = number(object["length"], key + ".length", true);
      return name == "cylinder" ? robot::Shape::cylinder(radius, length) : robot::Shape::capsule(radius, length);
    }
    if (name == "mesh") {
      robot::Shape mesh;
      mesh.kind = robot::Shape::Kind::Mesh;
      const YAML::Node file_node = object["file"];
      if (!file_node.IsDefined() || !file_node.IsScalar()) fail(object, key + ".file", "a mesh object needs a file, got " + text(file_node));
      mesh.mesh_file = (std::filesystem::path(file).parent_path() / file_node.as<std::string>()).string();
      if (object["scale"].IsDefined()) mesh.mesh_scale = vector3(object["scale"], key + ".scale", true);
      return mesh;
    }
    fail(type.IsDefined() ? type : object, key + ".shape",
         "expected sphere, box, cylinder, capsule or mesh, got " + text(type));
  }
};

}  // namespace

std::vector<robot::EnvironmentObject> readSceneFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path + ": scene file not found");
  Reader reader{path};
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot read the scene file");
  } catch (const YAML::Exception& error) {
    throw InputError(path + ":" + std::to_string(error.mark.line + 1) + ": malformed YAML: " + error.msg);
  }
  if (!root.IsMap()) reader.fail(root, "(top level)", "expected a map with the key 'objects'");
  for (const auto& entry : root)
    if (entry.first.as<std::string>() != "objects")
      reader.fail(entry.first, entry.first.as<std::string>(), "unknown key (a scene file has only 'objects')");
  const YAML::Node objects = root["objects"];
  if (!objects.IsDefined() || !objects.IsSequence()) reader.fail(root, "objects", "expected a list of objects, got " + Reader::text(objects));
  std::vector<robot::EnvironmentObject> result;
  std::set<std::string> names;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const YAML::Node object = objects[i];
    const std::string key = "objects[" + std::to_string(i) + "]";
    if (!object.IsMap()) reader.fail(object, key, "expected a map, got " + Reader::text(object));
    reader.enclosing = object.Mark();
    for (const auto& entry : object) {
      static const std::set<std::string> known = {"name", "shape", "size", "radius", "length", "file", "scale", "position", "rpy"};
      const std::string key_name = entry.first.as<std::string>();
      if (!known.count(key_name))
        reader.fail(entry.first, key + "." + key_name, "unknown key (expected name, shape, size, radius, length, file, scale, position, rpy)");
    }
    robot::EnvironmentObject entry;
    const YAML::Node name = object["name"];
    if (!name.IsDefined() || !name.IsScalar() || name.as<std::string>().empty())
      reader.fail(object, key + ".name", "expected a name, got " + Reader::text(name));
    entry.name = name.as<std::string>();
    if (!names.insert(entry.name).second) reader.fail(name, key + ".name", "'" + entry.name + "' is defined twice");
    entry.shape = reader.shape(object, key);
    const Eigen::Vector3d position = reader.vector3(object["position"], key + ".position", false);
    const Eigen::Vector3d rpy =
        object["rpy"].IsDefined() ? reader.vector3(object["rpy"], key + ".rpy", false) : Eigen::Vector3d::Zero();
    entry.pose = poseFromXyzRpy(position, rpy);
    result.push_back(std::move(entry));
  }
  return result;
}

}  // namespace rhomp::scenario
