/// @file
/// The scenario reader: the robot (its URDF, named frames, joint groups and poses), the scene objects, collision and the graspables.

#include "scenario/scenario_builder.hpp"

namespace rhomp::scenario::detail {

void Builder::readRobot(const YAML::Node& node) {
  r_.expectMap(node, "robot", keyNames("robot"));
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

void Builder::readNames(const YAML::Node& robot) {
  if (r_.has(robot, "frames")) {
    const YAML::Node frames = robot["frames"];
    if (!frames.IsMap()) r_.fail(frames, "robot.frames", "expected a map of name: link, got " + YamlReader::text(frames));
    for (const auto& entry : frames) {
      const std::string name = entry.first.Scalar(), key = "robot.frames." + name;
      NamedFrame frame;
      // (A YAML::Node is not reassigned: operator= writes into the node it refers to.)
      const YAML::Node link_node = entry.second.IsMap() ? entry.second["link"] : entry.second;
      if (entry.second.IsMap()) {  // {link, point, rpy}: a frame fixed to the link
        r_.expectMap(entry.second, key, keyNames("robot.frames.NAME"));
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

Builder::NamedFrame Builder::namedFrame(const std::string& name) const {
  const auto it = frames_.find(name);
  return it == frames_.end() ? NamedFrame{name} : it->second;
}

Eigen::Vector3d Builder::pointInLink(const YAML::Node& frame_node, const std::string& frame_key, const YAML::Node& point_node,
                                     const std::string& point_key) {
  const NamedFrame frame = namedFrame(r_.string(frame_node, frame_key));
  const Eigen::Vector3d point = point_node.IsDefined() ? r_.vector3(point_node, point_key) : Eigen::Vector3d::Zero();
  return frame.point + frame.rotation * point;
}

std::vector<int> Builder::jointList(const YAML::Node& node, const std::string& key) {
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

const std::set<std::string>& Builder::jointNames() {
  if (joint_names_.empty()) joint_names_.insert(s_.robot->jointNames().begin(), s_.robot->jointNames().end());
  return joint_names_;
}

Eigen::Isometry3d Builder::pose(const YAML::Node& node, const std::string& key) {
  r_.expectMap(node, key, keyNames("robot.base"));
  r_.setEnclosing(node);
  return poseFromXyzRpy(r_.vector3(node["position"], key + ".position"),
                        r_.has(node, "rpy") ? r_.vector3(node["rpy"], key + ".rpy") : Eigen::Vector3d::Zero());
}

void Builder::readObjects(const YAML::Node& root) {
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

int Builder::objectIndex(const std::string& name) const {
  for (std::size_t o = 0; o < objects_.size(); ++o)
    if (objects_[o].name == name) return static_cast<int>(o);
  return -1;
}

void Builder::readCollision(const YAML::Node& node, const YAML::Node& graspables) {
  robot::CollisionPairOptions options;
  if (r_.has(r_.root(), "collision")) {
    r_.expectMap(node, "collision", keyNames("collision"));
    r_.setEnclosing(node);
    if (r_.has(node, "enabled")) options.enabled = r_.boolean(node["enabled"], "collision.enabled");
    if (r_.has(node, "meshes")) {
      const std::string meshes = r_.string(node["meshes"], "collision.meshes");
      if (meshes != "convex_hull" && meshes != "exact")
        r_.fail(node["meshes"], "collision.meshes", "expected convex_hull or exact, got '" + meshes + "'");
      options.meshes = meshes == "exact" ? robot::MeshCollision::Exact : robot::MeshCollision::ConvexHull;
    }
    readNumbers(node, "collision", {{"hull_tolerance", &options.hull_tolerance},
                                    {"margin", &collision_cost_.margin},
                                    {"slope", &collision_cost_.slope},
                                    {"weight", &collision_cost_.weight},
                                    {"smoothing", &options.smoothing},
                                    {"touching_distance", &options.touching_distance}});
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

void Builder::readGraspables(const YAML::Node& node, robot::CollisionPairOptions& options) {
  const YAML::Node list = r_.sequence(node, "graspables", true);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string key = "graspables[" + std::to_string(i) + "]";
    const YAML::Node g = list[i];
    r_.expectMap(g, key, keyNames("graspables[]"));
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

void Builder::resolveAttachments() {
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

}  // namespace rhomp::scenario::detail
