#include "scenario/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "common/input_error.hpp"
#include "common/input_file.hpp"
#include "common/pose.hpp"
#include "motion/neuron_stability.hpp"
#include "scenario/hand_sensor.hpp"
#include "scenario/scene_file.hpp"
#include "scenario/yaml_reader.hpp"

namespace rhomp::scenario {

Eigen::Vector3d HandDisturbance::positionAt(double t) const {
  if (times.empty()) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (t <= times.front()) return positions.front();
  if (t >= times.back()) return positions.back();
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin());
  const double s = (t - times[i - 1]) / (times[i] - times[i - 1]);
  return (1.0 - s) * positions[i - 1] + s * positions[i];
}

Eigen::Vector3d HandDisturbance::sampleAt(double t) const {
  const auto after = std::upper_bound(times.begin(), times.end(), t + 1e-12);
  if (after == times.begin()) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  return positions[static_cast<std::size_t>(after - times.begin()) - 1];
}

bool HandDisturbance::inDropout(double t) const {
  return std::any_of(dropouts.begin(), dropouts.end(), [t](const auto& d) { return t >= d.first && t < d.second; });
}

namespace {

using motion::ConditionClause;
using motion::FrameRef;
using motion::NodeRef;

class Builder {
 public:
  Builder(YamlReader& reader, const LoadOptions& options, Scenario& scenario) : r_(reader), options_(options), s_(scenario) {}

  void build() {
    s_.warnings = r_.warnings();
    const YAML::Node& root = r_.root();
    r_.expectMap(root, "", {"name", "include", "robot", "scene", "objects", "human_hand", "collision", "graspables",
                            "target", "parameters", "mps", "replace_mps", "skills", "root", "reactions", "optimizer"});
    s_.name = r_.has(root, "name") ? r_.string(root["name"], "name") : std::string("scenario");
    readRobot(root["robot"]);
    readObjects(root);
    readParameters(root["parameters"]);
    readCollision(root["collision"], root["graspables"]);
    readMotion(root);
    resolveAttachments();
    readTargetAndReactions(root);
    readOptimizer(root);
    s_.rmrc = std::make_unique<control::Rmrc>(*s_.robot, *s_.collision, rmrc_, collision_cost_, joint_limits_);
    s_.simulator = std::make_unique<predict::KinematicSimulator>(*s_.robot, *s_.collision, *s_.motion, *s_.rmrc,
                                                                 s_.integrator, graspables_, s_.dt);
    if (s_.hand.present && s_.hand_object >= 0) {  // predictions compute eq. 12 from their world
      const risk::HandRiskParams hand = handRiskParams(s_);
      s_.simulator->setWorldRisk({s_.hand_object, hand.protected_objects, hand.risk, hand.horizon_steps});
    }
    const std::string unstable = motion::explicitStabilityWarning(*s_.motion, s_.integrator, s_.dt);
    if (!unstable.empty()) s_.warnings.push_back(r_.file() + ": " + unstable);
  }

 private:
  /// One number of a section: its key, the field it sets where the file gives it (the field's
  /// default stays otherwise) and the values it admits.
  enum class Admits { AnyNumber, NonNegative, Positive };
  struct NumberField {
    const char* name;
    double* value;
    Admits admits;
  };
  void readNumbers(const YAML::Node& n, const std::string& k, std::initializer_list<NumberField> fields) {
    for (const NumberField& f : fields) {
      if (!r_.has(n, f.name)) continue;
      const YAML::Node v = n[f.name];
      const std::string where = k + "." + f.name;
      *f.value = f.admits == Admits::Positive      ? r_.positive(v, where)
                 : f.admits == Admits::NonNegative ? r_.nonNegative(v, where)
                                                   : r_.number(v, where);
    }
  }

  // ---- robot ----------------------------------------------------------------------------------
  void readRobot(const YAML::Node& node) {
    r_.expectMap(node, "robot", {"urdf", "base", "initial", "package_paths", "frames", "joint_groups", "poses"});
    r_.setEnclosing(node);
    const std::string urdf = r_.relativePath(r_.string(node["urdf"], "robot.urdf"));
    Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
    if (r_.has(node, "base")) base = pose(node["base"], "robot.base");
    robot::UrdfReadOptions urdf_options;
    urdf_options.package_paths = options_.package_paths;
    if (r_.has(node, "package_paths"))
      for (const std::string& root : r_.strings(node["package_paths"], "robot.package_paths"))
        urdf_options.package_paths.push_back(r_.relativePath(root));
    s_.robot = std::make_unique<robot::RobotModel>(withKey(node["urdf"], "robot.urdf",
                                                           [&] { return robot::readUrdfFile(urdf, urdf_options); }),
                                                   base);
    readNames(node);
    s_.initial_q = s_.robot->homeConfiguration();
    if (r_.has(node, "initial")) {
      r_.expectMap(node["initial"], "robot.initial", jointNames());
      for (const auto& entry : node["initial"]) {
        const std::string joint = entry.first.Scalar();
        const int i = s_.robot->jointIndex(joint);
        const double value = r_.number(entry.second, "robot.initial." + joint);
        if (value < s_.robot->lowerLimits()[i] || value > s_.robot->upperLimits()[i])
          r_.fail(entry.second, "robot.initial." + joint, "outside the joint limits");
        s_.initial_q[i] = value;
      }
    }
  }

  /// robot.frames (name -> link, or {link, point, rpy}), robot.joint_groups (name -> joints) and
  /// robot.poses (name -> {joint: value}): the names a behaviour file uses, bound to this robot's
  /// links and joints, so that one behaviour serves several robots.
  void readNames(const YAML::Node& robot) {
    if (r_.has(robot, "frames")) {
      const YAML::Node frames = robot["frames"];
      if (!frames.IsMap()) r_.fail(frames, "robot.frames", "expected a map of name: link, got " + YamlReader::text(frames));
      for (const auto& entry : frames) {
        const std::string name = entry.first.Scalar(), key = "robot.frames." + name;
        NamedFrame frame;
        // (A YAML::Node is not reassigned: operator= writes into the node it refers to.)
        const YAML::Node link_node = entry.second.IsMap() ? entry.second["link"] : entry.second;
        if (entry.second.IsMap()) {  // {link, point, rpy}: a frame fixed to the link
          r_.expectMap(entry.second, key, {"link", "point", "rpy"});
          r_.setEnclosing(entry.second);
          if (r_.has(entry.second, "point")) frame.point = r_.vector3(entry.second["point"], key + ".point");
          if (r_.has(entry.second, "rpy"))
            frame.rotation = poseFromXyzRpy(Eigen::Vector3d::Zero(), r_.vector3(entry.second["rpy"], key + ".rpy")).linear();
        }
        frame.link = r_.string(link_node, entry.second.IsMap() ? key + ".link" : key);
        if (s_.robot->description().findLink(frame.link) < 0) r_.fail(link_node, key, "unknown link '" + frame.link + "'");
        if (s_.robot->description().findLink(name) >= 0 && name != frame.link)
          r_.fail(entry.first, key, "'" + name + "' is already a link of the robot; a frame name must not hide it");
        frames_[name] = frame;
      }
    }
    if (r_.has(robot, "joint_groups")) {
      const YAML::Node groups = robot["joint_groups"];
      if (!groups.IsMap()) r_.fail(groups, "robot.joint_groups", "expected a map of name: [joints], got " + YamlReader::text(groups));
      for (const auto& entry : groups) {
        const std::string name = entry.first.Scalar(), key = "robot.joint_groups." + name;
        if (jointNames().count(name)) r_.fail(entry.first, key, "'" + name + "' is already a joint of the robot");
        // An empty group stands for parts this robot lacks (the fingers of a hand that grasps by
        // attachment): lists that name it get no joints (replace_mps swaps the MPs that move them).
        const bool empty = entry.second.IsSequence() && entry.second.size() == 0;
        std::vector<std::string> joints = empty ? std::vector<std::string>{} : r_.strings(entry.second, key);
        for (const std::string& joint : joints)
          if (!jointNames().count(joint)) r_.fail(entry.second, key, "unknown joint '" + joint + "'");
        joint_groups_[name] = std::move(joints);
      }
    }
    if (r_.has(robot, "poses")) {
      const YAML::Node poses = robot["poses"];
      if (!poses.IsMap()) r_.fail(poses, "robot.poses", "expected a map of name: {joint: value}, got " + YamlReader::text(poses));
      for (const auto& entry : poses) {
        const std::string name = entry.first.Scalar(), key = "robot.poses." + name;
        r_.expectMap(entry.second, key, jointNames());
        std::map<std::string, double>& values = poses_[name];  // may be empty (see joint_groups)
        for (const auto& value : entry.second)
          values[value.first.Scalar()] = r_.number(value.second, key + "." + value.first.Scalar());
      }
    }
  }

  /// A link, or a robot.frames name: its link and the frame's offset in it.
  struct NamedFrame {
    std::string link;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();            ///< origin in the link frame [m]
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();     ///< axes in the link frame
  };
  NamedFrame namedFrame(const std::string& name) const {
    const auto it = frames_.find(name);
    return it == frames_.end() ? NamedFrame{name} : it->second;
  }
  std::string linkName(const std::string& name) const { return namedFrame(name).link; }

  /// A point given in the (named) frame at `node`, expressed in its link: p_L = p_F + R_F p.
  Eigen::Vector3d pointInLink(const YAML::Node& frame_node, const std::string& frame_key, const YAML::Node& point_node,
                              const std::string& point_key) {
    const NamedFrame frame = namedFrame(r_.string(frame_node, frame_key));
    const Eigen::Vector3d point = point_node.IsDefined() ? r_.vector3(point_node, point_key) : Eigen::Vector3d::Zero();
    return frame.point + frame.rotation * point;
  }

  /// A list of joint names or one name (robot.joint_groups names expanded), each checked; their q indices.
  std::vector<int> jointList(const YAML::Node& node, const std::string& key) {
    std::vector<int> joints;
    for (const std::string& name : node.IsScalar() ? std::vector<std::string>{node.Scalar()} : r_.strings(node, key)) {
      const auto group = joint_groups_.find(name);
      for (const std::string& joint : group == joint_groups_.end() ? std::vector<std::string>{name} : group->second) {
        if (!jointNames().count(joint)) r_.fail(node, key, "unknown joint '" + joint + "'");
        joints.push_back(s_.robot->jointIndex(joint));
      }
    }
    return joints;
  }

  /// Runs `read` (which reads a file named at `node`); its InputError gets this file, line and key.
  template <class Read>
  auto withKey(const YAML::Node& node, const std::string& key, Read read) -> decltype(read()) {
    try {
      return read();
    } catch (const InputError& error) {
      r_.fail(node, key, error.what());
    }
  }

  const std::set<std::string>& jointNames() {
    if (joint_names_.empty()) joint_names_.insert(s_.robot->jointNames().begin(), s_.robot->jointNames().end());
    return joint_names_;
  }

  Eigen::Isometry3d pose(const YAML::Node& node, const std::string& key) {
    r_.expectMap(node, key, {"position", "rpy"});
    r_.setEnclosing(node);
    return poseFromXyzRpy(r_.vector3(node["position"], key + ".position"),
                          r_.has(node, "rpy") ? r_.vector3(node["rpy"], key + ".rpy") : Eigen::Vector3d::Zero());
  }

  // ---- objects and the human hand ------------------------------------------------------------
  void readObjects(const YAML::Node& root) {
    if (r_.has(root, "scene"))
      objects_ = withKey(root["scene"], "scene", [&] { return readSceneFile(r_.relativePath(r_.string(root["scene"], "scene"))); });
    const YAML::Node inline_objects = r_.sequence(root["objects"], "objects", true);
    for (std::size_t i = 0; i < inline_objects.size(); ++i) {
      const std::string key = "objects[" + std::to_string(i) + "]";
      r_.setEnclosing(inline_objects[i]);
      objects_.push_back(readObject(r_, inline_objects[i], key));
    }
    if (r_.has(root, "human_hand")) readHand(root["human_hand"]);
    for (const robot::EnvironmentObject& object : objects_)
      if (object.name == "world" || s_.robot->description().findLink(object.name) >= 0)
        throw InputError(r_.file() + ": object '" + object.name + "' has the name of " +
                         (object.name == "world" ? "the world frame" : "a link") + "; frames are looked up by name");
    for (std::size_t o = 0; o < objects_.size(); ++o)
      for (std::size_t p = o + 1; p < objects_.size(); ++p)
        if (objects_[o].name == objects_[p].name)
          throw InputError(r_.file() + ": object '" + objects_[o].name + "' is defined twice (scene and scenario)");
  }

  void readHand(const YAML::Node& node) {
    const std::string key = "human_hand";
    r_.expectMap(node, key, {"name", "radius", "waypoints", "csv", "noise", "dropouts", "seed", "risk_objects"});
    r_.setEnclosing(node);
    HandDisturbance& hand = s_.hand;
    hand.present = true;
    const std::string name = r_.has(node, "name") ? r_.string(node["name"], key + ".name") : std::string("human_hand");
    readNumbers(node, key, {{"radius", &hand.radius, Admits::Positive}, {"noise", &hand.noise, Admits::NonNegative}});
    if (r_.has(node, "seed")) hand.seed = static_cast<unsigned>(r_.integer(node["seed"], key + ".seed"));
    if (r_.has(node, "waypoints") == r_.has(node, "csv"))
      r_.fail(node, key, "give either waypoints or csv (a file of t,x,y,z rows)");
    if (r_.has(node, "waypoints")) {
      const YAML::Node waypoints = r_.sequence(node["waypoints"], key + ".waypoints");
      for (std::size_t i = 0; i < waypoints.size(); ++i) {
        const std::string item = key + ".waypoints[" + std::to_string(i) + "]";
        r_.expectMap(waypoints[i], item, {"t", "position"});
        r_.setEnclosing(waypoints[i]);
        hand.times.push_back(r_.nonNegative(waypoints[i]["t"], item + ".t"));
        hand.positions.push_back(r_.vector3(waypoints[i]["position"], item + ".position"));
        if (i > 0 && !(hand.times[i] > hand.times[i - 1])) r_.fail(waypoints[i]["t"], item + ".t", "times must increase");
      }
    } else {
      withKey(node["csv"], key + ".csv", [&] { readHandCsv(r_.relativePath(r_.string(node["csv"], key + ".csv"))); });
    }
    if (hand.times.empty()) r_.fail(node, key, "the hand needs at least one waypoint or sample");
    const YAML::Node dropouts = r_.sequence(node["dropouts"], key + ".dropouts", true);
    for (std::size_t i = 0; i < dropouts.size(); ++i) {
      const std::string item = key + ".dropouts[" + std::to_string(i) + "]";
      if (!dropouts[i].IsSequence() || dropouts[i].size() != 2) r_.fail(dropouts[i], item, "expected [start, end] in seconds");
      const double a = r_.nonNegative(dropouts[i][0], item + "[0]"), b = r_.nonNegative(dropouts[i][1], item + "[1]");
      if (!(b > a)) r_.fail(dropouts[i], item, "the end must come after the start");
      hand.dropouts.emplace_back(a, b);
    }
    if (r_.has(node, "risk_objects"))
      for (const std::string& object : r_.strings(node["risk_objects"], key + ".risk_objects")) {
        const int index = objectIndex(object);
        if (index < 0) r_.fail(node["risk_objects"], key + ".risk_objects", "unknown object '" + object + "'");
        hand.risk_objects.push_back(index);
      }
    s_.hand_object = static_cast<int>(objects_.size());
    Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
    start.translation() = hand.positions.front().allFinite() ? hand.positions.front() : Eigen::Vector3d(10, 0, 0);
    objects_.push_back({name, robot::Shape::sphere(hand.radius), start});
  }

  void readHandCsv(const std::string& path) {
    checkInputFileSize(path, "human-hand CSV");
    std::ifstream stream(path);
    if (!stream) throw InputError(path + ": cannot read the human-hand CSV");
    std::string line;
    int number = 0;
    while (std::getline(stream, line)) {
      ++number;
      if (line.empty() || line[0] == '#' || std::isalpha(static_cast<unsigned char>(line[0]))) continue;  // header
      std::stringstream fields(line);
      std::vector<double> values;
      for (std::string field; std::getline(fields, field, ',');) {
        try {
          values.push_back(field.empty() || field == "nan" || field == "NaN" ? std::numeric_limits<double>::quiet_NaN()
                                                                              : std::stod(field));
        } catch (const std::exception&) {
          throw InputError(path + ":" + std::to_string(number) + ": '" + field + "' is not a number");
        }
      }
      if (values.size() != 4 || !std::isfinite(values[0]))
        throw InputError(path + ":" + std::to_string(number) + ": expected t,x,y,z");
      if (!s_.hand.times.empty() && !(values[0] > s_.hand.times.back()))
        throw InputError(path + ":" + std::to_string(number) + ": times must increase");
      s_.hand.times.push_back(values[0]);
      s_.hand.positions.emplace_back(values[1], values[2], values[3]);
    }
    s_.hand.samples_are_tracked = true;
  }

  int objectIndex(const std::string& name) const {
    for (std::size_t o = 0; o < objects_.size(); ++o)
      if (objects_[o].name == name) return static_cast<int>(o);
    return -1;
  }

  // ---- collision, grasping --------------------------------------------------------------------
  void readCollision(const YAML::Node& node, const YAML::Node& graspables) {
    robot::CollisionPairOptions options;
    if (r_.has(r_.root(), "collision")) {
      r_.expectMap(node, "collision",
                   {"enabled", "meshes", "hull_tolerance", "margin", "slope", "weight", "exclude", "touching_distance",
                    "ignore_objects", "smoothing"});
      r_.setEnclosing(node);
      if (r_.has(node, "enabled")) options.enabled = r_.boolean(node["enabled"], "collision.enabled");
      if (r_.has(node, "meshes")) {
        const std::string meshes = r_.string(node["meshes"], "collision.meshes");
        if (meshes != "convex_hull" && meshes != "exact")
          r_.fail(node["meshes"], "collision.meshes", "expected convex_hull or exact, got '" + meshes + "'");
        options.meshes = meshes == "exact" ? robot::MeshCollision::Exact : robot::MeshCollision::ConvexHull;
      }
      readNumbers(node, "collision", {{"hull_tolerance", &options.hull_tolerance, Admits::NonNegative},
                                      {"margin", &collision_cost_.margin, Admits::Positive},
                                      {"slope", &collision_cost_.slope, Admits::NonNegative},
                                      {"weight", &collision_cost_.weight, Admits::NonNegative},
                                      {"smoothing", &options.smoothing, Admits::NonNegative},
                                      {"touching_distance", &options.touching_distance, Admits::NonNegative}});
      const YAML::Node exclude = r_.sequence(node["exclude"], "collision.exclude", true);
      for (std::size_t i = 0; i < exclude.size(); ++i) {
        const std::string item = "collision.exclude[" + std::to_string(i) + "]";
        std::vector<std::string> names = r_.strings(exclude[i], item);
        if (names.size() != 2) r_.fail(exclude[i], item, "expected a pair [link or object, link or object]");
        for (std::string& name : names) name = linkName(name);
        for (const std::string& name : names)
          if (s_.robot->description().findLink(name) < 0 && objectIndex(name) < 0)
            r_.fail(exclude[i], item, "'" + name + "' is neither a link nor an object");
        options.excluded.emplace_back(names[0], names[1]);
      }
      // Objects in no pair: markers that MPs reach for or pass through (a goal point in the air).
      if (r_.has(node, "ignore_objects"))
        for (const std::string& name : r_.strings(node["ignore_objects"], "collision.ignore_objects")) {
          if (objectIndex(name) < 0) r_.fail(node["ignore_objects"], "collision.ignore_objects", "unknown object '" + name + "'");
          options.objects_without_pairs.push_back(name);
        }
    }
    if (s_.hand_object >= 0) options.objects_without_pairs.push_back(objects_[s_.hand_object].name);
    readGraspables(graspables, options);
    options.home = s_.initial_q;
    options.prune_beyond = collision_cost_.margin;  // pairs that never come within the margin never cost
    s_.collision = std::make_unique<robot::CollisionModel>(*s_.robot, objects_, options);
    const bool robot_has_shapes = std::any_of(s_.collision->shapes().begin(), s_.collision->shapes().end(),
                                              [](const robot::CollisionShape& shape) { return shape.link >= 0; });
    if (options.enabled && !robot_has_shapes)
      r_.fail(node, "collision",
              "robot '" + s_.robot->description().name + "' (" + s_.robot->description().source +
                  ") has no collision geometry, so nothing would keep it from colliding; give its links <collision> "
                  "shapes (resolve its meshes), or say collision: {enabled: false} to run without collision avoidance");
  }

  /// Also excludes the pairs between a graspable object and its hand and finger links, and pairs
  /// the object with the other objects (it is carriable).
  void readGraspables(const YAML::Node& node, robot::CollisionPairOptions& options) {
    const YAML::Node list = r_.sequence(node, "graspables", true);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string key = "graspables[" + std::to_string(i) + "]";
      const YAML::Node g = list[i];
      r_.expectMap(g, key, {"object", "hand", "grasp_point", "object_point", "joints", "closed_below", "open_above",
                            "attach_mp", "release_mp", "attach_distance"});
      r_.setEnclosing(g);
      predict::Graspable graspable;
      const std::string object = r_.string(g["object"], key + ".object");
      graspable.object = objectIndex(object);
      if (graspable.object < 0) r_.fail(g["object"], key + ".object", "unknown object '" + object + "'");
      const std::string hand = linkName(r_.string(g["hand"], key + ".hand"));
      graspable.hand_link = s_.robot->description().findLink(hand);
      if (graspable.hand_link < 0) r_.fail(g["hand"], key + ".hand", "unknown link '" + hand + "'");
      graspable.grasp_point = pointInLink(g["hand"], key + ".hand", g["grasp_point"], key + ".grasp_point");
      if (r_.has(g, "object_point")) graspable.object_point = r_.vector3(g["object_point"], key + ".object_point");
      const bool fingers = r_.has(g, "joints"), attachment = r_.has(g, "attach_mp") || r_.has(g, "release_mp");
      if (fingers == attachment)
        r_.fail(g, key, "give either joints (a hand with fingers) or attach_mp and release_mp (a grasp by attachment)");
      if (attachment) {  // resolved once the MPs are read (resolveAttachments)
        if (!r_.has(g, "attach_mp") || !r_.has(g, "release_mp")) r_.fail(g, key, "a grasp by attachment needs attach_mp and release_mp");
        pending_attachments_.push_back({graspables_.size(), g["attach_mp"], g["release_mp"], key});
      }
      if (fingers)
        for (const int joint : jointList(g["joints"], key + ".joints")) {
          graspable.grasp_joints.push_back(joint);
          const int child = s_.robot->description().joints[s_.robot->jointDescriptionIndex(joint)].child_link;
          options.excluded.emplace_back(s_.robot->description().links[child].name, object);
        }
      options.excluded.emplace_back(hand, object);
      options.carriable_objects.push_back(object);
      if (r_.has(g, "closed_below")) graspable.closed_below = r_.number(g["closed_below"], key + ".closed_below");
      if (r_.has(g, "open_above")) graspable.open_above = r_.number(g["open_above"], key + ".open_above");
      if (!(graspable.closed_below < graspable.open_above))
        r_.fail(g, key, "closed_below must be below open_above, or the object is grasped and released every step");
      for (const predict::Graspable& other : graspables_)
        if (other.object == graspable.object) r_.fail(g["object"], key + ".object", "'" + object + "' is graspable twice");
      if (r_.has(g, "attach_distance")) graspable.attach_distance = r_.positive(g["attach_distance"], key + ".attach_distance");
      graspables_.push_back(graspable);
    }
  }

  /// parameters.plant.divergence (plant::DivergenceLimits).
  void readDivergence(const YAML::Node& d, const std::string& dk, plant::DivergenceLimits& limits) {
    r_.expectMap(d, dk, {"limit_violation", "tracking_error", "effort_ratio", "saturation_warning_steps"});
    r_.setEnclosing(d);
    readNumbers(d, dk, {{"limit_violation", &limits.limit_violation, Admits::Positive},
                        {"tracking_error", &limits.tracking_error, Admits::Positive},
                        {"effort_ratio", &limits.effort_ratio, Admits::Positive}});
    if (r_.has(d, "saturation_warning_steps")) {
      limits.saturation_warning_steps = r_.integer(d["saturation_warning_steps"], dk + ".saturation_warning_steps");
      if (limits.saturation_warning_steps <= 0)
        r_.fail(d["saturation_warning_steps"], dk + ".saturation_warning_steps", "must be a positive number of steps");
    }
  }

  struct PendingAttachment {
    std::size_t graspable;
    YAML::Node attach, release;
    std::string key;
  };

  /// graspables[i].attach_mp / release_mp: MP names, known once the MPs are read.
  void resolveAttachments() {
    for (const PendingAttachment& p : pending_attachments_) {
      predict::Graspable& g = graspables_[p.graspable];
      auto mp = [&](const YAML::Node& node, const std::string& key) {
        const std::string name = r_.string(node, key);
        const int index = s_.motion->findMp(name);
        if (index < 0) r_.fail(node, key, "unknown MP '" + name + "'");
        return index;
      };
      g.attach_mp = mp(p.attach, p.key + ".attach_mp");
      g.release_mp = mp(p.release, p.key + ".release_mp");
      if (g.attach_mp == g.release_mp) r_.fail(p.release, p.key + ".release_mp", "must differ from attach_mp");
    }
  }

  // ---- parameters -----------------------------------------------------------------------------
  void readParameters(const YAML::Node& node) {
    if (!r_.has(r_.root(), "parameters")) return;
    const std::string key = "parameters";
    r_.expectMap(node, key, {"dt", "duration", "block_steps", "horizon_steps", "integrator", "rmrc", "neuron", "risk",
                             "tracker", "joint_limits", "disturbance", "receding_horizon", "plant"});
    r_.setEnclosing(node);
    readNumbers(node, key, {{"dt", &s_.dt, Admits::Positive}, {"duration", &s_.duration, Admits::Positive}});
    if (s_.duration < s_.dt)
      r_.fail(node, key + ".duration",
              "shorter than one control step (dt = " + std::to_string(s_.dt) + " s): the run would be empty");
    constexpr double kMaxSteps = 1e7;
    if (s_.duration / s_.dt > kMaxSteps)
      r_.fail(node, key + ".duration", "more than 1e7 control steps of dt (duration / dt = " + std::to_string(s_.duration / s_.dt) + ")");
    if (r_.has(node, "block_steps")) s_.block_steps = r_.integer(node["block_steps"], key + ".block_steps");
    if (r_.has(node, "horizon_steps")) s_.horizon_steps = r_.integer(node["horizon_steps"], key + ".horizon_steps");
    if (s_.block_steps <= 0 || s_.horizon_steps < s_.block_steps)
      r_.fail(node, key, "block_steps must be positive and at most horizon_steps");
    if (r_.has(node, "integrator")) {
      const YAML::Node n = node["integrator"];
      const std::string k = key + ".integrator";
      r_.expectMap(n, k, {"method", "relative_tolerance", "absolute_tolerance", "step", "max_steps"});
      r_.setEnclosing(n);
      if (r_.has(n, "method")) {
        try {
          s_.integrator.method = ode::parseMethod(r_.string(n["method"], k + ".method"));
        } catch (const std::invalid_argument& error) {
          r_.fail(n["method"], k + ".method", error.what());
        }
      }
      readNumbers(n, k, {{"relative_tolerance", &s_.integrator.relative_tolerance, Admits::Positive},
                         {"absolute_tolerance", &s_.integrator.absolute_tolerance, Admits::Positive},
                         {"step", &s_.integrator.fixed_step, Admits::NonNegative}});
      if (r_.has(n, "max_steps")) {
        s_.integrator.max_steps = r_.integer(n["max_steps"], k + ".max_steps");
        if (s_.integrator.max_steps <= 0) r_.fail(n["max_steps"], k + ".max_steps", "must be positive");
      }
    }
    if (r_.has(node, "rmrc")) {
      const YAML::Node n = node["rmrc"];
      const std::string k = key + ".rmrc";
      r_.expectMap(n, k, {"lambda", "alpha", "collision_weight", "joint_limit_weight"});
      r_.setEnclosing(n);
      readNumbers(n, k, {{"lambda", &rmrc_.lambda, Admits::Positive},
                         {"alpha", &rmrc_.alpha, Admits::NonNegative},
                         {"collision_weight", &rmrc_.collision_weight, Admits::NonNegative},
                         {"joint_limit_weight", &rmrc_.joint_limit_weight, Admits::NonNegative}});
    }
    if (r_.has(node, "neuron")) {
      const YAML::Node n = node["neuron"];
      const std::string k = key + ".neuron";
      r_.expectMap(n, k, {"tau", "kappa", "slope", "h", "w0"});
      r_.setEnclosing(n);
      readNumbers(n, k, {{"tau", &neuron_.tau, Admits::Positive},
                         {"kappa", &neuron_.kappa, Admits::NonNegative},
                         {"slope", &neuron_.slope, Admits::Positive},
                         {"h", &neuron_.h, Admits::AnyNumber},
                         {"w0", &neuron_.w0, Admits::AnyNumber}});
    }
    if (r_.has(node, "risk")) {
      const YAML::Node n = node["risk"];
      const std::string k = key + ".risk";
      r_.expectMap(n, k, {"alpha", "beta", "horizon"});
      r_.setEnclosing(n);
      readNumbers(n, k, {{"alpha", &s_.risk.alpha, Admits::Positive}, {"beta", &s_.risk.beta, Admits::Positive}});
      if (r_.has(n, "horizon")) {
        const double steps = r_.positive(n["horizon"], k + ".horizon") / s_.dt;
        if (steps > 1e5) r_.fail(n["horizon"], k + ".horizon", "longer than 1e5 control steps");
        s_.risk_horizon_steps = std::max(1, static_cast<int>(std::lround(steps)));
      }
    }
    if (r_.has(node, "disturbance")) {
      const YAML::Node n = node["disturbance"];
      const std::string k = key + ".disturbance";
      r_.expectMap(n, k, {"onset_risk", "release_risk", "release_time", "release_speed", "held_risk"});
      r_.setEnclosing(n);
      risk::DisturbanceParams& d = s_.disturbance;
      readNumbers(n, k, {{"onset_risk", &d.onset_risk, Admits::Positive},
                         {"release_risk", &d.release_risk, Admits::NonNegative},
                         {"release_time", &d.release_time, Admits::NonNegative},
                         {"release_speed", &d.release_speed, Admits::NonNegative},
                         {"held_risk", &d.held_risk, Admits::NonNegative}});
      if (d.held_risk > 1.0) r_.fail(n["held_risk"], k + ".held_risk", "must be in [0, 1]");
      if (d.onset_risk >= 1.0) r_.fail(n, k + ".onset_risk", "must be below 1 (the risk of eq. 12 never exceeds 1)");
      if (d.release_risk > d.onset_risk) r_.fail(n, k + ".release_risk", "must not exceed onset_risk");
    }
    if (r_.has(node, "receding_horizon")) {
      const YAML::Node n = node["receding_horizon"];
      const std::string k = key + ".receding_horizon";
      r_.expectMap(n, k, {"modeled_reaction_ms", "deadline_margin_steps", "resume_steps", "join_blend_steps"});
      r_.setEnclosing(n);
      horizon::RecedingHorizonSettings& h = s_.receding_horizon;
      readNumbers(n, k, {{"modeled_reaction_ms", &h.modeled_reaction_ms, Admits::NonNegative}});
      if (r_.has(n, "deadline_margin_steps")) {
        h.deadline_margin_steps = r_.integer(n["deadline_margin_steps"], k + ".deadline_margin_steps");
        if (h.deadline_margin_steps < 0 || h.deadline_margin_steps >= s_.block_steps)
          r_.fail(n["deadline_margin_steps"], k + ".deadline_margin_steps", "must be in [0, block_steps)");
      }
      if (r_.has(n, "resume_steps")) {
        h.resume_steps = r_.integer(n["resume_steps"], k + ".resume_steps");
        if (h.resume_steps < 0 || h.resume_steps > s_.block_steps)
          r_.fail(n["resume_steps"], k + ".resume_steps", "must be in [0, block_steps] (0: block_steps / 4)");
      }
      if (r_.has(n, "join_blend_steps")) {
        h.join_blend_steps = r_.integer(n["join_blend_steps"], k + ".join_blend_steps");
        if (h.join_blend_steps < 0 || h.join_blend_steps > s_.horizon_steps)
          r_.fail(n["join_blend_steps"], k + ".join_blend_steps", "must be in [0, horizon_steps] (0: no blend)");
      }
    }
    if (r_.has(node, "plant")) {
      const YAML::Node n = node["plant"];
      const std::string k = key + ".plant";
      r_.expectMap(n, k, {"servo_rate_hz", "natural_frequency_hz", "damping_ratio", "integrator_accuracy", "divergence"});
      r_.setEnclosing(n);
      plant::PlantSettings& p = s_.plant;
      readNumbers(n, k, {{"servo_rate_hz", &p.servo_rate_hz, Admits::Positive},
                         {"natural_frequency_hz", &p.natural_frequency_hz, Admits::Positive},
                         {"damping_ratio", &p.damping_ratio, Admits::NonNegative},
                         {"integrator_accuracy", &p.integrator_accuracy, Admits::Positive}});
      if (r_.has(n, "divergence")) readDivergence(n["divergence"], k + ".divergence", p.divergence);
      try {
        p.validate();
      } catch (const InputError& error) {
        r_.fail(n, k, error.what());
      }
    }
    if (r_.has(node, "tracker")) {
      const YAML::Node n = node["tracker"];
      const std::string k = key + ".tracker";
      r_.expectMap(n, k, {"acceleration_noise", "measurement_noise", "initial_velocity_std"});
      r_.setEnclosing(n);
      readNumbers(n, k, {{"acceleration_noise", &s_.tracker.acceleration_noise, Admits::Positive},
                         {"measurement_noise", &s_.tracker.measurement_noise, Admits::Positive},
                         {"initial_velocity_std", &s_.tracker.initial_velocity_std, Admits::Positive}});
    }
    if (r_.has(node, "joint_limits")) {
      const YAML::Node n = node["joint_limits"];
      const std::string k = key + ".joint_limits";
      r_.expectMap(n, k, {"shape", "margin_fraction", "weight"});
      r_.setEnclosing(n);
      if (r_.has(n, "shape")) {
        const std::string shape = r_.string(n["shape"], k + ".shape");
        if (shape != "border" && shape != "centered") r_.fail(n["shape"], k + ".shape", "expected border or centered");
        joint_limits_.shape = shape == "border" ? robot::JointLimitCostParams::Shape::Border : robot::JointLimitCostParams::Shape::Centered;
      }
      readNumbers(n, k, {{"margin_fraction", &joint_limits_.margin_fraction, Admits::Positive},
                         {"weight", &joint_limits_.weight, Admits::NonNegative}});
    }
  }

  // ---- optimizer ------------------------------------------------------------------------------
  void readOptimizer(const YAML::Node& root) {
    OptimizerSettings& o = s_.optimizer;
    o.joint_limits = joint_limits_;
    const std::string key = "optimizer";
    const YAML::Node node = r_.has(root, "optimizer") ? root["optimizer"] : YAML::Node(YAML::NodeType::Map);
    r_.expectMap(node, key, {"precision", "similarity", "eks", "transition_derivative"});
    r_.setEnclosing(node);
    if (r_.has(node, "precision")) {
      const YAML::Node n = node["precision"];
      const std::string k = key + ".precision";
      r_.expectMap(n, k, {"transition_q", "transition_a", "task_start", "task_end", "prior_start", "prior_end", "start_clamp",
                          "collision", "joint_limit"});
      r_.setEnclosing(n);
      optimize::PrecisionSchedule& p = o.precision;
      readNumbers(n, k, {{"transition_q", &p.transition_q, Admits::Positive}, {"transition_a", &p.transition_a, Admits::Positive},
                         {"task_start", &p.task_start, Admits::Positive},     {"task_end", &p.task_end, Admits::Positive},
                         {"prior_start", &p.prior_start, Admits::Positive},   {"prior_end", &p.prior_end, Admits::Positive},
                         {"start_clamp", &p.start_clamp, Admits::Positive},   {"collision", &p.collision, Admits::Positive},
                         {"joint_limit", &p.joint_limit, Admits::Positive}});
    }
    if (r_.has(node, "similarity")) {
      const YAML::Node n = node["similarity"];
      const std::string k = key + ".similarity";
      r_.expectMap(n, k, {"frames", "joints"});
      r_.setEnclosing(n);
      const YAML::Node frames = r_.sequence(n["frames"], k + ".frames", true);
      for (std::size_t i = 0; i < frames.size(); ++i) {
        const std::string fk = k + ".frames[" + std::to_string(i) + "]";
        r_.expectMap(frames[i], fk, {"link", "point"});
        const std::string link = linkName(r_.string(frames[i]["link"], fk + ".link"));
        const int index = s_.robot->description().findLink(link);
        if (index < 0) r_.fail(frames[i]["link"], fk + ".link", "unknown link '" + link + "'");
        o.similarity.frames.emplace_back(index, pointInLink(frames[i]["link"], fk + ".link", frames[i]["point"], fk + ".point"));
      }
      if (r_.has(n, "joints")) o.similarity.joints = jointList(n["joints"], k + ".joints");
    } else {
      for (const predict::Graspable& g : graspables_) {
        o.similarity.frames.emplace_back(g.hand_link, g.grasp_point);
        for (const int j : g.grasp_joints)
          if (std::find(o.similarity.joints.begin(), o.similarity.joints.end(), j) == o.similarity.joints.end())
            o.similarity.joints.push_back(j);
      }
    }
    if (r_.has(node, "transition_derivative")) {
      const std::string value = r_.string(node["transition_derivative"], key + ".transition_derivative");
      if (value == "exact")
        o.transition_derivative = optimize::TransitionDerivative::Exact;
      else if (value == "finite_differences")
        o.transition_derivative = optimize::TransitionDerivative::FiniteDifferences;
      else
        r_.fail(node["transition_derivative"], key + ".transition_derivative", "must be exact or finite_differences, got '" + value + "'");
    }
    if (r_.has(node, "eks")) {
      const YAML::Node n = node["eks"];
      const std::string k = key + ".eks";
      r_.expectMap(n, k, {"max_sweeps", "initial_damping", "step_tolerance", "relative_decrease_tolerance", "progress_tolerance",
                          "relinearization_tolerance", "threads", "transition_curvature", "cost_curvature", "rollout"});
      r_.setEnclosing(n);
      if (r_.has(n, "max_sweeps")) {
        o.eks.max_sweeps = r_.integer(n["max_sweeps"], k + ".max_sweeps");
        if (o.eks.max_sweeps <= 0) r_.fail(n["max_sweeps"], k + ".max_sweeps", "must be positive");
      }
      readNumbers(n, k, {{"initial_damping", &o.eks.initial_damping, Admits::NonNegative},
                         {"step_tolerance", &o.eks.step_tolerance, Admits::Positive},
                         {"relative_decrease_tolerance", &o.eks.relative_decrease_tolerance, Admits::Positive},
                         {"progress_tolerance", &o.eks.progress_tolerance, Admits::NonNegative},
                         {"relinearization_tolerance", &o.eks.relinearization_tolerance, Admits::NonNegative}});
      if (r_.has(n, "transition_curvature"))
        o.eks.transition_curvature = r_.boolean(n["transition_curvature"], k + ".transition_curvature");
      if (r_.has(n, "cost_curvature")) o.eks.cost_curvature = r_.boolean(n["cost_curvature"], k + ".cost_curvature");
      if (r_.has(n, "rollout")) o.eks.rollout = r_.boolean(n["rollout"], k + ".rollout");
      if (r_.has(n, "threads")) {
        o.eks.threads = r_.integer(n["threads"], k + ".threads");
        if (o.eks.threads < 0) r_.fail(n["threads"], k + ".threads", "must be 0 (one per core) or positive");
      }
    }
  }

  // ---- MPs and skills -------------------------------------------------------------------------
  FrameRef frame(const YAML::Node& node, const std::string& key) {
    const std::string name = linkName(r_.string(node, key));
    if (name == "world") return {FrameRef::Kind::World, -1};
    if (const int o = objectIndex(name); o >= 0) return {FrameRef::Kind::Object, o};
    if (const int l = s_.robot->description().findLink(name); l >= 0) return {FrameRef::Kind::Link, l};
    r_.fail(node, key, "'" + name + "' is neither world, an object nor a link");
  }

  int link(const YAML::Node& node, const std::string& key) {
    const std::string name = linkName(r_.string(node, key));
    const int l = s_.robot->description().findLink(name);
    if (l < 0) r_.fail(node, key, "unknown link '" + name + "'");
    return l;
  }

  std::shared_ptr<const motion::TaskMap> task(const YAML::Node& mp, const std::string& key) {
    const YAML::Node t = mp["task"];
    const std::string k = key + ".task";
    if (!t.IsDefined() || !t.IsMap()) r_.fail(t, k, "expected a map with a type, got " + YamlReader::text(t));
    r_.setEnclosing(t);
    const std::string type = r_.string(t["type"], k + ".type");
    if (type == "position") {
      r_.expectMap(t, k, {"type", "link", "point", "reference"});
      const int moved = link(t["link"], k + ".link");
      const FrameRef reference = r_.has(t, "reference") ? frame(t["reference"], k + ".reference") : FrameRef{};
      if (reference.kind == FrameRef::Kind::Link && reference.index == moved)
        r_.fail(t["reference"], k + ".reference", "a link cannot move relative to itself");
      return std::make_shared<motion::PositionTaskMap>(moved, pointInLink(t["link"], k + ".link", t["point"], k + ".point"),
                                                       reference, r_.vector3(mp["goal"], key + ".goal"));
    }
    if (type == "orientation") {
      r_.expectMap(t, k, {"type", "link", "reference"});
      // The goal is the named frame's orientation R_F; the link's is R_F R_LF^T (R_LF: the frame in its link).
      const Eigen::Matrix3d goal = poseFromXyzRpy(Eigen::Vector3d::Zero(), r_.vector3(mp["goal"], key + ".goal")).linear() *
                                   namedFrame(r_.string(t["link"], k + ".link")).rotation.transpose();
      return std::make_shared<motion::OrientationTaskMap>(
          link(t["link"], k + ".link"), r_.has(t, "reference") ? frame(t["reference"], k + ".reference") : FrameRef{}, goal);
    }
    if (type == "joints") {
      r_.expectMap(t, k, {"type", "joints"});
      std::vector<int> joints = jointList(t["joints"], k + ".joints");
      std::vector<bool> wrapped;  // continuous joints: the error is taken modulo 2 pi
      for (const int joint : joints)
        wrapped.push_back(!std::isfinite(s_.robot->lowerLimits()[joint]) && !std::isfinite(s_.robot->upperLimits()[joint]));
      const Eigen::VectorXd goal = jointGoal(mp["goal"], key + ".goal", joints);
      if (goal.size() != static_cast<Eigen::Index>(joints.size()))
        r_.fail(mp["goal"], key + ".goal", "expected " + std::to_string(joints.size()) + " values, one per joint");
      return std::make_shared<motion::JointTaskMap>(std::move(joints), goal, std::move(wrapped));
    }
    if (type == "gaze") {
      r_.expectMap(t, k, {"type", "link", "axis", "target"});
      const NamedFrame eye = namedFrame(r_.string(t["link"], k + ".link"));
      if (!eye.point.isZero())
        r_.fail(t["link"], k + ".link", "a gaze turns an axis through the link's origin; this frame has a point");
      const Eigen::Vector3d axis = eye.rotation *
                                   (r_.has(t, "axis") ? r_.vector3(t["axis"], k + ".axis") : Eigen::Vector3d::UnitX());
      if (axis.norm() < 1e-9) r_.fail(t["axis"], k + ".axis", "must be non-zero");
      return std::make_shared<motion::GazeTaskMap>(link(t["link"], k + ".link"), axis, frame(t["target"], k + ".target"),
                                                   r_.has(mp, "goal") ? r_.vector3(mp["goal"], key + ".goal") : Eigen::Vector3d::Zero());
    }
    if (type == "attachment") {
      r_.expectMap(t, k, {"type", "object"});
      const std::string object = r_.string(t["object"], k + ".object");
      const int index = objectIndex(object);
      if (index < 0) r_.fail(t["object"], k + ".object", "unknown object '" + object + "'");
      const std::string goal = r_.string(mp["goal"], key + ".goal");
      if (goal != "attached" && goal != "released")
        r_.fail(mp["goal"], key + ".goal", "expected attached or released, got " + YamlReader::text(mp["goal"]));
      return std::make_shared<motion::AttachmentTaskMap>(index, goal == "attached");
    }
    r_.fail(t["type"], k + ".type", "expected position, orientation, joints, gaze or attachment, got " + YamlReader::text(t["type"]));
  }

  /// A joint MP's goal: one value per joint, or the name of a robot.poses entry that sets them all.
  Eigen::VectorXd jointGoal(const YAML::Node& node, const std::string& key, const std::vector<int>& joints) {
    if (!node.IsScalar()) return r_.vector(node, key);
    if (!poses_.count(node.Scalar())) r_.fail(node, key, "expected a list of joint values or a robot.poses name, got " + YamlReader::text(node));
    const std::map<std::string, double>& values = poses_.at(node.Scalar());
    Eigen::VectorXd goal(joints.size());
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const std::string& joint = s_.robot->jointNames()[joints[j]];
      const auto value = values.find(joint);
      if (value == values.end()) r_.fail(node, key, "pose '" + node.Scalar() + "' gives no value for joint '" + joint + "'");
      goal[static_cast<Eigen::Index>(j)] = value->second;
    }
    return goal;
  }

  std::vector<ConditionClause> conditions(const YAML::Node& node, const std::string& key) {
    std::vector<ConditionClause> clauses;
    const YAML::Node list = r_.sequence(node, key, true);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string item = key + "[" + std::to_string(i) + "]";
      const YAML::Node c = list[i];
      r_.expectMap(c, item, {"object", "grasped", "inside", "outside", "softness"});
      r_.setEnclosing(c);
      const std::string object = r_.string(c["object"], item + ".object");
      ConditionClause clause;
      clause.object = objectIndex(object);
      if (clause.object < 0) r_.fail(c["object"], item + ".object", "unknown object '" + object + "'");
      if (r_.has(c, "softness")) clause.softness = r_.positive(c["softness"], item + ".softness");
      const int given = r_.has(c, "grasped") + r_.has(c, "inside") + r_.has(c, "outside");
      if (given != 1) r_.fail(c, item, "give exactly one of grasped, inside, outside");
      if (r_.has(c, "grasped")) {
        clause.kind = r_.boolean(c["grasped"], item + ".grasped") ? ConditionClause::Kind::Grasped : ConditionClause::Kind::NotGrasped;
      } else {
        const bool inside = r_.has(c, "inside");
        const YAML::Node box = c[inside ? "inside" : "outside"];
        const std::string k = item + (inside ? ".inside" : ".outside");
        r_.expectMap(box, k, {"min", "max"});
        r_.setEnclosing(box);
        clause.kind = inside ? ConditionClause::Kind::Inside : ConditionClause::Kind::Outside;
        clause.min = r_.vector3(box["min"], k + ".min");
        clause.max = r_.vector3(box["max"], k + ".max");
        if (!(clause.max.array() > clause.min.array()).all()) r_.fail(box, k, "max must exceed min on every axis");
      }
      clauses.push_back(clause);
    }
    return clauses;
  }

  void readMotion(const YAML::Node& root) {
    const YAML::Node mps = r_.sequence(root["mps"], "mps");
    const YAML::Node skills = r_.sequence(root["skills"], "skills");
    if (skills.size() == 0) r_.fail(skills, "skills", "a scenario needs at least one skill");
    // replace_mps: MPs that take the place of the (included) MPs of the same name, so that a robot
    // file can change how one step is done (e.g. a hand that grasps by attachment) and keep the rest.
    auto nameOf = [](const YAML::Node& mp) {
      return mp.IsMap() && mp["name"].IsDefined() && mp["name"].IsScalar() ? mp["name"].Scalar() : std::string();
    };
    std::map<std::string, std::pair<YAML::Node, std::string>> replacements;
    const YAML::Node replace = r_.sequence(root["replace_mps"], "replace_mps", true);
    for (std::size_t i = 0; i < replace.size(); ++i) {
      const std::string key = "replace_mps[" + std::to_string(i) + "]";
      r_.expectMap(replace[i], key, {"name", "task", "goal", "gain", "tracking_gain", "distance_scale", "responsibility"});
      const std::string name = r_.string(replace[i]["name"], key + ".name");
      if (std::none_of(mps.begin(), mps.end(), [&](const YAML::Node& mp) { return nameOf(mp) == name; }))
        r_.fail(replace[i]["name"], key + ".name", "no MP '" + name + "' to replace");
      if (!replacements.emplace(name, std::make_pair(replace[i], key)).second)
        r_.fail(replace[i]["name"], key + ".name", "'" + name + "' is replaced twice");
    }
    std::map<std::string, NodeRef> nodes;
    std::vector<motion::MovementPrimitive> mp_list;
    for (std::size_t i = 0; i < mps.size(); ++i) {
      const auto replacement = replacements.find(nameOf(mps[i]));
      const auto& [mp, key] = replacement != replacements.end()
                                  ? replacement->second
                                  : std::make_pair(YAML::Node(mps[i]), "mps[" + std::to_string(i) + "]");
      r_.expectMap(mp, key, {"name", "task", "goal", "gain", "tracking_gain", "distance_scale", "responsibility"});
      r_.setEnclosing(mp);
      motion::MovementPrimitive primitive;
      primitive.name = r_.string(mp["name"], key + ".name");
      if (!nodes.emplace(primitive.name, NodeRef{NodeRef::Kind::Mp, static_cast<int>(i)}).second)
        r_.fail(mp["name"], key + ".name", "'" + primitive.name + "' is defined twice");
      primitive.task = task(mp, key);
      r_.setEnclosing(mp);
      readNumbers(mp, key, {{"gain", &primitive.gain, Admits::Positive},
                            {"tracking_gain", &primitive.tracking_gain, Admits::Positive},
                            {"distance_scale", &primitive.distance_scale, Admits::Positive}});
      primitive.responsibility = conditions(mp["responsibility"], key + ".responsibility");
      mp_list.push_back(std::move(primitive));
    }
    std::vector<motion::Skill> skill_list;
    for (std::size_t i = 0; i < skills.size(); ++i) {
      const std::string key = "skills[" + std::to_string(i) + "]";
      r_.expectMap(skills[i], key, {"name", "goal", "responsibility", "children"});
      r_.setEnclosing(skills[i]);
      motion::Skill skill;
      skill.name = r_.string(skills[i]["name"], key + ".name");
      if (!nodes.emplace(skill.name, NodeRef{NodeRef::Kind::Skill, static_cast<int>(i)}).second)
        r_.fail(skills[i]["name"], key + ".name", "'" + skill.name + "' is defined twice");
      skill_list.push_back(std::move(skill));
    }
    auto node = [&](const YAML::Node& n, const std::string& key) {
      const std::string name = r_.string(n, key);
      const auto it = nodes.find(name);
      if (it == nodes.end()) r_.fail(n, key, "unknown MP or skill '" + name + "'");
      return it->second;
    };
    std::vector<motion::Neuron> neurons;
    for (std::size_t i = 0; i < skills.size(); ++i) {
      const std::string key = "skills[" + std::to_string(i) + "]";
      const YAML::Node skill = skills[i];
      skill_list[i].responsibility = conditions(skill["responsibility"], key + ".responsibility");
      const YAML::Node children = r_.sequence(skill["children"], key + ".children");
      if (children.size() == 0) r_.fail(skill["children"], key + ".children", "a skill drives at least one MP or skill");
      std::map<std::string, int> neuron_of_child;
      const int first = static_cast<int>(neurons.size());
      for (std::size_t c = 0; c < children.size(); ++c) {
        const std::string item = key + ".children[" + std::to_string(c) + "]";
        r_.expectMap(children[c], item, {"node", "excitation", "inhibition", "goal_distance", "responsibility",
                                         "prediction_error", "risk"});
        r_.setEnclosing(children[c]);
        motion::Neuron neuron;
        neuron.parent = static_cast<int>(i);
        neuron.child = node(children[c]["node"], item + ".node");
        if (!neuron_of_child.emplace(children[c]["node"].Scalar(), static_cast<int>(neurons.size())).second)
          r_.fail(children[c]["node"], item + ".node", "a skill drives each node once");
        const YAML::Node& n = children[c];
        if (r_.has(n, "excitation")) neuron.excitation = r_.number(n["excitation"], item + ".excitation");
        if (r_.has(n, "responsibility")) neuron.responsibility = r_.number(n["responsibility"], item + ".responsibility");
        if (r_.has(n, "prediction_error")) neuron.prediction_error = r_.number(n["prediction_error"], item + ".prediction_error");
        if (r_.has(n, "risk")) neuron.risk = r_.number(n["risk"], item + ".risk");
        if (r_.has(n, "goal_distance")) {
          r_.expectMap(n["goal_distance"], item + ".goal_distance", allNodeNames(nodes));
          for (const auto& entry : n["goal_distance"])
            neuron.goal_distance.emplace_back(nodes.at(entry.first.Scalar()),
                                              r_.number(entry.second, item + ".goal_distance." + entry.first.Scalar()));
        }
        neurons.push_back(std::move(neuron));
      }
      // Inhibition names siblings: resolved once all children of the skill are known.
      for (std::size_t c = 0; c < children.size(); ++c) {
        const YAML::Node& n = children[c];
        if (!r_.has(n, "inhibition")) continue;
        const std::string item = key + ".children[" + std::to_string(c) + "].inhibition";
        std::set<std::string> siblings;  // k != i (eq. 6)
        for (const auto& [name, index] : neuron_of_child)
          if (name != n["node"].Scalar()) siblings.insert(name);
        r_.expectMap(n["inhibition"], item, siblings);
        for (const auto& entry : n["inhibition"])
          neurons[first + c].inhibition.emplace_back(neuron_of_child.at(entry.first.Scalar()),
                                                     r_.number(entry.second, item + "." + entry.first.Scalar()));
      }
      if (r_.has(skill, "goal")) {
        const std::string goal = r_.string(skill["goal"], key + ".goal");
        if (!neuron_of_child.count(goal)) r_.fail(skill["goal"], key + ".goal", "'" + goal + "' is not a child of this skill");
        skill_list[i].goal_neuron = neuron_of_child.at(goal);
      }
    }
    int root_skill = 0;
    if (r_.has(root, "root")) {
      const NodeRef ref = node(root["root"], "root");
      if (ref.kind != NodeRef::Kind::Skill) r_.fail(root["root"], "root", "the root must be a skill");
      root_skill = ref.index;
    }
    try {
      s_.motion = std::make_unique<motion::MotionModel>(std::move(mp_list), std::move(skill_list), std::move(neurons), root_skill,
                                                        neuron_, s_.robot->dof());
    } catch (const InputError& error) {
      throw InputError(r_.file() + ": " + error.what());
    }
  }

  static std::set<std::string> allNodeNames(const std::map<std::string, NodeRef>& nodes) {
    std::set<std::string> names;
    for (const auto& [name, ref] : nodes) names.insert(name);
    return names;
  }

  void readTargetAndReactions(const YAML::Node& root) {
    if (r_.has(root, "target")) {
      const YAML::Node t = root["target"];
      r_.expectMap(t, "target", {"object", "position"});
      r_.setEnclosing(t);
      PlaceTarget target;
      const std::string object = r_.string(t["object"], "target.object");
      target.object = objectIndex(object);
      if (target.object < 0) r_.fail(t["object"], "target.object", "unknown object '" + object + "'");
      target.position = r_.vector3(t["position"], "target.position");
      s_.target = target;
    }
    if (r_.has(root, "reactions")) {
      for (const std::string& name : r_.strings(root["reactions"], "reactions")) {
        const int skill = s_.motion->findSkill(name);
        if (skill < 0) r_.fail(root["reactions"], "reactions", "unknown skill '" + name + "'");
        s_.reaction_skills.push_back(skill);
      }
    }
  }

  YamlReader& r_;
  const LoadOptions& options_;
  Scenario& s_;
  std::set<std::string> joint_names_;
  std::map<std::string, NamedFrame> frames_;                           ///< robot.frames
  std::map<std::string, std::map<std::string, double>> poses_;         ///< robot.poses
  std::map<std::string, std::vector<std::string>> joint_groups_;       ///< robot.joint_groups
  std::vector<robot::EnvironmentObject> objects_;
  std::vector<predict::Graspable> graspables_;
  std::vector<PendingAttachment> pending_attachments_;
  robot::CollisionCostParams collision_cost_;
  robot::JointLimitCostParams joint_limits_;
  control::RmrcParams rmrc_;
  motion::NeuronParams neuron_;
};

}  // namespace

Scenario loadScenario(const std::string& path, const LoadOptions& options) {
  YamlReader reader(path);
  Scenario scenario;
  scenario.file = path;
  Builder(reader, options, scenario).build();
  return scenario;
}

horizon::HorizonConfig horizonConfig(const Scenario& scenario) {
  horizon::HorizonConfig config;
  config.simulator = scenario.simulator.get();
  config.collision = scenario.rmrc->collisionParams();
  config.optimizer = scenario.optimizer;
  config.receding_horizon = scenario.receding_horizon;
  config.horizon_steps = scenario.horizon_steps;
  config.block_steps = scenario.block_steps;
  config.dt = scenario.dt;
  config.source = scenario.file;
  return config;
}

std::unique_ptr<optimize::HorizonProblem> makeHorizonProblem(const Scenario& scenario, bool hard) {
  return horizon::makeHorizonProblem(horizonConfig(scenario), hard);
}

std::unique_ptr<optimize::HorizonProblem> makeHorizonProblem(const Scenario& scenario, const predict::Prediction& prior, bool hard) {
  std::unique_ptr<optimize::HorizonProblem> problem = makeHorizonProblem(scenario, hard);
  problem->setPrior(prior);
  return problem;
}

}  // namespace rhomp::scenario
