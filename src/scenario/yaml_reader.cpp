#include "scenario/yaml_reader.hpp"

#include <cmath>
#include <filesystem>

#include "common/input_error.hpp"
#include "common/input_file.hpp"

namespace rhomp::scenario {

namespace {

/// `over` laid over `base`: maps merge key by key, recursively; anything else in `over` wins.
/// The key nodes are the files' own (with their lines, for messages); base's order, then over's new keys.
YAML::Node mergeMaps(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return over;
  YAML::Node merged(YAML::NodeType::Map);
  for (const auto& entry : base) {
    bool overridden = false;
    for (const auto& other : over)
      if (other.first.Scalar() == entry.first.Scalar()) {
        merged.force_insert(other.first, mergeMaps(entry.second, other.second));
        overridden = true;
      }
    if (!overridden) merged.force_insert(entry.first, entry.second);
  }
  for (const auto& entry : over)
    if (!base[entry.first.Scalar()].IsDefined()) merged.force_insert(entry.first, entry.second);
  return merged;
}

/// The scalar nodes of `root` that hold file paths: robot.urdf, robot.package_paths[i], scene,
/// human_hand.csv, objects[i].file.
std::vector<YAML::Node> pathNodes(const YAML::Node& root) {
  std::vector<YAML::Node> nodes;
  // A const lookup of a missing key gives an invalid node: IsDefined() is the one safe question.
  auto is = [](const YAML::Node& node, YAML::NodeType::value type) { return node.IsDefined() && node.Type() == type; };
  auto add = [&](const YAML::Node& node) {
    if (is(node, YAML::NodeType::Scalar)) nodes.push_back(node);
  };
  if (!is(root, YAML::NodeType::Map)) return nodes;
  const YAML::Node robot = root["robot"], hand = root["human_hand"], objects = root["objects"];
  if (is(robot, YAML::NodeType::Map)) {
    add(robot["urdf"]);
    if (is(robot["package_paths"], YAML::NodeType::Sequence))
      for (const YAML::Node& item : robot["package_paths"]) add(item);
  }
  add(root["scene"]);
  if (is(hand, YAML::NodeType::Map)) add(hand["csv"]);
  if (is(objects, YAML::NodeType::Sequence))
    for (const YAML::Node& object : objects)
      if (is(object, YAML::NodeType::Map)) add(object["file"]);
  return nodes;
}

}  // namespace

YamlReader::YamlReader(const std::string& path, int include_depth)
    : path_(path), file_(path), directory_(std::filesystem::path(path).parent_path().string()) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path + ": file not found");
  checkInputFileSize(path, "YAML file");
  try {
    root_ = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot read the file");
  } catch (const YAML::Exception& error) {
    throw InputError(path + ":" + std::to_string(error.mark.line + 1) + ": malformed YAML: " + error.msg);
  }
  enclosing_.reset(root_);
  if (root_.IsMap() && root_["include"].IsDefined()) {
    // The included file's top-level keys, where this file does not set them.
    const std::string included = relativePath(string(root_["include"], "include"));
    constexpr int kMaxIncludeDepth = 8;
    if (include_depth >= kMaxIncludeDepth)
      fail(root_["include"], "include", "includes nest deeper than " + std::to_string(kMaxIncludeDepth) + " files (a cycle?)");
    const YamlReader other = [&] {
      try {
        return YamlReader(included, include_depth + 1);
      } catch (const InputError& error) {  // say where the include is
        fail(root_["include"], "include", error.what());
      }
    }();
    if (!other.root_.IsMap()) fail(root_["include"], "include", "'" + included + "' is not a map of keys");
    // Paths in the included file are relative to that file. Earlier versions resolved them against the
    // including file: a path found only that way still works, with a deprecation note.
    for (YAML::Node node : pathNodes(other.root_)) {
      // Absolute, so that this file's relativePath leaves them as they are.
      const std::string written = node.Scalar(), own = std::filesystem::absolute(other.relativePath(written), ec).string(),
                        old = std::filesystem::absolute(relativePath(written), ec).string();
      if (!std::filesystem::exists(own, ec) && own != old && std::filesystem::exists(old, ec)) {
        node = old;
        warnings_.push_back(included + ": '" + written + "' is resolved relative to " + path +
                            " (the including file); paths in an included file are relative to that file, this "
                            "fallback is deprecated");
      } else {
        node = own;
      }
    }
    warnings_.insert(warnings_.end(), other.warnings_.begin(), other.warnings_.end());
    included_nodes_ = other.included_nodes_;  // deeper includes first: they are found first
    auto collect = [&](auto&& self, const YAML::Node& node) -> void {
      included_nodes_.emplace_back(node, included);
      if (node.IsMap())
        for (const auto& entry : node) {
          self(self, entry.first);
          self(self, entry.second);
        }
      else if (node.IsSequence())
        for (const YAML::Node& item : node) self(self, item);
    };
    collect(collect, other.root_);
    // A robot section with another URDF is another robot: the included one's initial pose, frames
    // and joint groups name that robot's joints and links, so it is replaced, not merged.
    YAML::Node included_root = other.root_;
    const YAML::Node& this_root = root_;  // const lookups add no keys
    const YAML::Node robot = this_root["robot"], included_robot = other.root_["robot"];
    auto urdfOf = [](const YAML::Node& robot_map) {  // IsDefined() first: a missing key gives an invalid node
      return robot_map.IsDefined() && robot_map.IsMap() && robot_map["urdf"].IsDefined() && robot_map["urdf"].IsScalar();
    };
    if (urdfOf(robot) && urdfOf(included_robot) &&
        std::filesystem::absolute(relativePath(robot["urdf"].Scalar()), ec).lexically_normal() !=
            std::filesystem::path(included_robot["urdf"].Scalar()).lexically_normal())
      included_root.remove("robot");
    root_ = mergeMaps(included_root, root_);
    root_.remove("include");
    file_ = path + " (including " + included + ")";
  }
}

std::pair<std::string, int> YamlReader::whereIs(const YAML::Node& node) const {
  const int line = node.Mark().line >= 0 ? node.Mark().line + 1 : 0;
  for (const auto& [included, file] : included_nodes_)
    if (included.is(node)) return {file, line};
  return {line > 0 ? path_ : file_, line};  // a node made by merging has no line: name both files
}

void YamlReader::fail(const YAML::Node& node, const std::string& key, const std::string& problem) const {
  const auto [file, line] = whereIs(node.IsDefined() ? node : enclosing_);
  throw InputError(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + key + ": " + problem);
}

std::string YamlReader::text(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "(missing)";
  YAML::Emitter out;
  out << YAML::Flow << node;
  return std::string("'") + out.c_str() + "'";
}

void YamlReader::expectMap(const YAML::Node& node, const std::string& key, const std::set<std::string>& allowed) const {
  if (!node.IsDefined() || !node.IsMap()) fail(node, key, "expected a map, got " + text(node));
  for (const auto& entry : node) {
    if (!entry.first.IsScalar()) fail(entry.first, key, "a key must be a plain name, got " + text(entry.first));
    const std::string name = entry.first.Scalar();
    if (!allowed.count(name)) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(entry.first, key.empty() ? name : key + "." + name, "unknown key (expected one of: " + list + ")");
    }
  }
}

double YamlReader::number(const YAML::Node& node, const std::string& key) const {
  double value = 0.0;
  if (!node.IsDefined() || !node.IsScalar() || !YAML::convert<double>::decode(node, value) || !std::isfinite(value))
    fail(node, key, "expected a finite number, got " + text(node));
  return value;
}

double YamlReader::positive(const YAML::Node& node, const std::string& key) const {
  const double value = number(node, key);
  if (!(value > 0.0)) fail(node, key, "expected a positive number, got " + text(node));
  return value;
}

double YamlReader::nonNegative(const YAML::Node& node, const std::string& key) const {
  const double value = number(node, key);
  if (value < 0.0) fail(node, key, "expected a non-negative number, got " + text(node));
  return value;
}

int YamlReader::integer(const YAML::Node& node, const std::string& key) const {
  int value = 0;
  if (!node.IsDefined() || !node.IsScalar() || !YAML::convert<int>::decode(node, value))
    fail(node, key, "expected an integer, got " + text(node));
  return value;
}

bool YamlReader::boolean(const YAML::Node& node, const std::string& key) const {
  bool value = false;
  if (!node.IsDefined() || !node.IsScalar() || !YAML::convert<bool>::decode(node, value))
    fail(node, key, "expected true or false, got " + text(node));
  return value;
}

std::string YamlReader::string(const YAML::Node& node, const std::string& key) const {
  if (!node.IsDefined() || !node.IsScalar() || node.Scalar().empty()) fail(node, key, "expected a name, got " + text(node));
  return node.Scalar();
}

Eigen::Vector3d YamlReader::vector3(const YAML::Node& node, const std::string& key, bool positive_entries) const {
  if (!node.IsDefined() || !node.IsSequence() || node.size() != 3) fail(node, key, "expected a list of 3 numbers, got " + text(node));
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    v[i] = positive_entries ? positive(node[i], item) : number(node[i], item);
  }
  return v;
}

Eigen::VectorXd YamlReader::vector(const YAML::Node& node, const std::string& key) const {
  if (!node.IsDefined() || !node.IsSequence() || node.size() == 0) fail(node, key, "expected a list of numbers, got " + text(node));
  Eigen::VectorXd v(node.size());
  for (std::size_t i = 0; i < node.size(); ++i) v[i] = number(node[i], key + "[" + std::to_string(i) + "]");
  return v;
}

std::vector<std::string> YamlReader::strings(const YAML::Node& node, const std::string& key) const {
  if (!node.IsDefined() || !node.IsSequence() || node.size() == 0) fail(node, key, "expected a list of names, got " + text(node));
  std::vector<std::string> result;
  for (std::size_t i = 0; i < node.size(); ++i) result.push_back(string(node[i], key + "[" + std::to_string(i) + "]"));
  return result;
}

YAML::Node YamlReader::sequence(const YAML::Node& node, const std::string& key, bool optional) const {
  if (optional && (!node.IsDefined() || node.IsNull())) return YAML::Node(YAML::NodeType::Sequence);
  if (!node.IsDefined() || !node.IsSequence()) fail(node, key, "expected a list, got " + text(node));
  return node;
}

std::string YamlReader::relativePath(const std::string& path) const {
  const std::filesystem::path p(path);
  return p.is_absolute() ? path : (std::filesystem::path(directory_) / p).lexically_normal().string();
}

}  // namespace rhomp::scenario
