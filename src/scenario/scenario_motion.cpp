/// @file
/// The scenario reader: the MPs (task maps, goals, conditions) and skills, the place target and the reactions.

#include "scenario/scenario_builder.hpp"

namespace rhomp::scenario::detail {

FrameRef Builder::frame(const YAML::Node& node, const std::string& key) {
  const std::string name = linkName(r_.string(node, key));
  if (name == "world") return {FrameRef::Kind::World, -1};
  if (const int o = objectIndex(name); o >= 0) return {FrameRef::Kind::Object, o};
  if (const int l = s_.robot->description().findLink(name); l >= 0) return {FrameRef::Kind::Link, l};
  r_.fail(node, key, "'" + name + "' is neither world, an object nor a link");
}

int Builder::link(const YAML::Node& node, const std::string& key) {
  const std::string name = linkName(r_.string(node, key));
  const int l = s_.robot->description().findLink(name);
  if (l < 0) r_.fail(node, key, "unknown link '" + name + "'");
  return l;
}

std::shared_ptr<const motion::TaskMap> Builder::task(const YAML::Node& mp, const std::string& key) {
  const YAML::Node t = mp["task"];
  const std::string k = key + ".task";
  if (!t.IsDefined() || !t.IsMap()) r_.fail(t, k, "expected a map with a type, got " + YamlReader::text(t));
  r_.setEnclosing(t);
  const std::string type = r_.string(t["type"], k + ".type");
  if (type == "position") {
    r_.expectMap(t, k, keyNames("mps[].task (type: position)"));
    const int moved = link(t["link"], k + ".link");
    const FrameRef reference = r_.has(t, "reference") ? frame(t["reference"], k + ".reference") : FrameRef{};
    if (reference.kind == FrameRef::Kind::Link && reference.index == moved)
      r_.fail(t["reference"], k + ".reference", "a link cannot move relative to itself");
    return std::make_shared<motion::PositionTaskMap>(moved, pointInLink(t["link"], k + ".link", t["point"], k + ".point"),
                                                     reference, r_.vector3(mp["goal"], key + ".goal"));
  }
  if (type == "orientation") {
    r_.expectMap(t, k, keyNames("mps[].task (type: orientation)"));
    // The goal is the named frame's orientation R_F; the link's is R_F R_LF^T (R_LF: the frame in its link).
    const Eigen::Matrix3d goal = poseFromXyzRpy(Eigen::Vector3d::Zero(), r_.vector3(mp["goal"], key + ".goal")).linear() *
                                 namedFrame(r_.string(t["link"], k + ".link")).rotation.transpose();
    return std::make_shared<motion::OrientationTaskMap>(
        link(t["link"], k + ".link"), r_.has(t, "reference") ? frame(t["reference"], k + ".reference") : FrameRef{}, goal);
  }
  if (type == "joints") {
    r_.expectMap(t, k, keyNames("mps[].task (type: joints)"));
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
    r_.expectMap(t, k, keyNames("mps[].task (type: gaze)"));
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
    r_.expectMap(t, k, keyNames("mps[].task (type: attachment)"));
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

Eigen::VectorXd Builder::jointGoal(const YAML::Node& node, const std::string& key, const std::vector<int>& joints) {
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

std::vector<ConditionClause> Builder::conditions(const YAML::Node& node, const std::string& key) {
  std::vector<ConditionClause> clauses;
  const YAML::Node list = r_.sequence(node, key, true);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    const YAML::Node c = list[i];
    r_.expectMap(c, item, keyNames("mps[].responsibility[]"));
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
      r_.expectMap(box, k, keyNames("box"));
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

void Builder::readMotion(const YAML::Node& root) {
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
    r_.expectMap(replace[i], key, keyNames("mps[]"));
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
    r_.expectMap(mp, key, keyNames("mps[]"));
    r_.setEnclosing(mp);
    motion::MovementPrimitive primitive;
    primitive.name = r_.string(mp["name"], key + ".name");
    if (!nodes.emplace(primitive.name, NodeRef{NodeRef::Kind::Mp, static_cast<int>(i)}).second)
      r_.fail(mp["name"], key + ".name", "'" + primitive.name + "' is defined twice");
    primitive.task = task(mp, key);
    r_.setEnclosing(mp);
    readNumbers(mp, key, {{"gain", &primitive.gain},
                          {"tracking_gain", &primitive.tracking_gain},
                          {"distance_scale", &primitive.distance_scale}});
    primitive.responsibility = conditions(mp["responsibility"], key + ".responsibility");
    mp_list.push_back(std::move(primitive));
  }
  std::vector<motion::Skill> skill_list;
  for (std::size_t i = 0; i < skills.size(); ++i) {
    const std::string key = "skills[" + std::to_string(i) + "]";
    r_.expectMap(skills[i], key, keyNames("skills[]"));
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
      r_.expectMap(children[c], item, keyNames("skills[].children[]"));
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

std::set<std::string> Builder::allNodeNames(const std::map<std::string, NodeRef>& nodes) {
  std::set<std::string> names;
  for (const auto& [name, ref] : nodes) names.insert(name);
  return names;
}

void Builder::readTargetAndReactions(const YAML::Node& root) {
  if (r_.has(root, "target")) {
    const YAML::Node t = root["target"];
    r_.expectMap(t, "target", keyNames("target"));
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

}  // namespace rhomp::scenario::detail
