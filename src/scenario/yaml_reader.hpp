#pragma once
/// @file
/// Reading YAML user input with messages that name the file, the line, the key path and the value
/// (Drake's first error tier). yaml-cpp stays out of this header's users' headers but not this one:
/// include it only in scenario/*.cpp.

#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "robot/collision_model.hpp"
#include "robot/shape.hpp"

namespace rhomp::scenario {

class YamlReader {
 public:
  /// Loads the file; throws InputError for a missing, unreadable or malformed file. A top-level
  /// `include: FILE` lays this file over FILE: maps merge key by key (so `parameters:
  /// {duration: 30}` changes one parameter), anything else replaces; a `robot` map whose `urdf`
  /// is another file than FILE's replaces FILE's robot map whole (another robot). FILE is relative to this file, and
  /// the paths inside FILE (pathNodes in yaml_reader.cpp) to FILE.
  explicit YamlReader(const std::string& path) : YamlReader(path, 0) {}

  const YAML::Node& root() const { return root_; }
  const std::string& file() const { return file_; }
  /// Deprecated forms met while reading (e.g. a path found only relative to the including file).
  const std::vector<std::string>& warnings() const { return warnings_; }

  [[noreturn]] void fail(const YAML::Node& node, const std::string& key, const std::string& problem) const;
  static std::string text(const YAML::Node& node);

  /// The map at `node` (fails otherwise) with only the given keys.
  void expectMap(const YAML::Node& node, const std::string& key, const std::set<std::string>& allowed) const;
  bool has(const YAML::Node& map, const char* key) const { return map.IsMap() && map[key].IsDefined() && !map[key].IsNull(); }

  double number(const YAML::Node& node, const std::string& key) const;
  double positive(const YAML::Node& node, const std::string& key) const;
  double nonNegative(const YAML::Node& node, const std::string& key) const;
  int integer(const YAML::Node& node, const std::string& key) const;
  bool boolean(const YAML::Node& node, const std::string& key) const;
  std::string string(const YAML::Node& node, const std::string& key) const;
  Eigen::Vector3d vector3(const YAML::Node& node, const std::string& key, bool positive_entries = false) const;
  Eigen::VectorXd vector(const YAML::Node& node, const std::string& key) const;
  std::vector<std::string> strings(const YAML::Node& node, const std::string& key) const;
  /// A sequence (fails otherwise; a missing node is an empty sequence when `optional`).
  YAML::Node sequence(const YAML::Node& node, const std::string& key, bool optional = false) const;

  /// Sets the line reported for keys that are missing (the enclosing map's).
  void setEnclosing(const YAML::Node& node) { enclosing_.reset(node); }  // (operator= would write into it)

  /// A path relative to the file's folder.
  std::string relativePath(const std::string& path) const;

 private:
  YamlReader(const std::string& path, int include_depth);

  /// The file that holds `node` (an included one, or this file) and its 1-based line (0: none).
  std::pair<std::string, int> whereIs(const YAML::Node& node) const;

  std::string path_;  ///< this file
  std::string file_;  ///< this file and the one it includes, for messages not about one node
  std::string directory_;
  YAML::Node root_;
  YAML::Node enclosing_;
  /// The nodes of included files (deepest include first) with their file, so that a message
  /// about a node names the file its line is in.
  std::vector<std::pair<YAML::Node, std::string>> included_nodes_;
  std::vector<std::string> warnings_;
};

/// The shape keys of an object map (shape, size, radius, length, file, scale); scene_file.cpp.
robot::Shape readShape(const YamlReader& reader, const YAML::Node& object, const std::string& key);
/// One object map of a scene (name, shape keys, position, rpy); scene_file.cpp.
robot::EnvironmentObject readObject(const YamlReader& reader, const YAML::Node& object, const std::string& key);

}  // namespace rhomp::scenario
