/// @file
/// URDF -> RobotDescription through urdfdom, with a tinyxml2 pre-pass for line-numbered XML
/// errors, the <capsule> extension and the document order of joints.

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include "common/input_error.hpp"
#include "common/input_file.hpp"
#include "robot/robot_description.hpp"

namespace fs = std::filesystem;

namespace rhomp::robot {

const char* toString(JointType type) {
  switch (type) {
    case JointType::Revolute: return "revolute";
    case JointType::Continuous: return "continuous";
    case JointType::Prismatic: return "prismatic";
    case JointType::Fixed: return "fixed";
  }
  return "?";
}

const char* toString(Shape::Kind kind) {
  switch (kind) {
    case Shape::Kind::Sphere: return "sphere";
    case Shape::Kind::Box: return "box";
    case Shape::Kind::Cylinder: return "cylinder";
    case Shape::Kind::Capsule: return "capsule";
    case Shape::Kind::Mesh: return "mesh";
  }
  return "?";
}

int RobotDescription::findLink(const std::string& link_name) const {
  for (std::size_t i = 0; i < links.size(); ++i)
    if (links[i].name == link_name) return static_cast<int>(i);
  return -1;
}

int RobotDescription::findJoint(const std::string& joint_name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == joint_name) return static_cast<int>(i);
  return -1;
}

RobotDescription::MimicMaster RobotDescription::resolveMimic(int joint) const {
  MimicMaster master{joint};
  while (const std::optional<Mimic>& mimic = joints[static_cast<std::size_t>(master.joint)].mimic) {
    master.offset += master.multiplier * mimic->offset;
    master.multiplier *= mimic->multiplier;
    master.joint = findJoint(mimic->joint);
  }
  return master;
}

namespace {

/// Collects what urdfdom says through console_bridge, so that a rejection becomes one message.
class CapturingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) errors.push_back(text);
  }
  std::vector<std::string> errors;
};

urdf::ModelInterfaceSharedPtr parseWithUrdfdom(const std::string& xml, std::vector<std::string>& errors) {
  static std::mutex console_mutex;  // console_bridge's handler is process-global
  std::lock_guard<std::mutex> lock(console_mutex);
  CapturingOutputHandler handler;
  console_bridge::useOutputHandler(&handler);
  const console_bridge::LogLevel previous_level = console_bridge::getLogLevel();
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_ERROR);
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  console_bridge::setLogLevel(previous_level);
  console_bridge::restorePreviousOutputHandler();
  errors = std::move(handler.errors);
  return model;
}

/// Pre-pass results: capsule collision elements (link name -> collision index -> shape), which
/// urdfdom does not know, and the document order of joints.
struct PrePass {
  std::map<std::string, std::map<int, Shape>> capsules;
  std::map<std::string, int> joint_order;
  std::string xml_for_urdfdom;
  bool world_link_added = false;  ///< joints named an undeclared parent 'world'
};

double parsePositiveAttribute(const tinyxml2::XMLElement* element, const char* attribute,
                              const std::string& where) {
  double value = 0.0;
  if (element->QueryDoubleAttribute(attribute, &value) != tinyxml2::XML_SUCCESS || !std::isfinite(value) ||
      value <= 0.0) {
    const char* text = element->Attribute(attribute);
    throw InputError(where + ": <" + element->Name() + "> attribute '" + attribute + "' must be a positive number, got '" +
                     (text ? text : "(missing)") + "'");
  }
  return value;
}

PrePass prePass(const std::string& xml, const std::string& source) {
  tinyxml2::XMLDocument document;
  if (document.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    throw InputError(source + ":" + std::to_string(document.ErrorLineNum()) + ": malformed XML: " +
                     document.ErrorStr());
  }
  tinyxml2::XMLElement* robot = document.FirstChildElement("robot");
  if (!robot) throw InputError(source + ": not a URDF: the root element must be <robot>");

  PrePass result;
  int joint_index = 0;
  bool world_is_parent = false, world_is_declared = false;
  for (auto* joint = robot->FirstChildElement("joint"); joint; joint = joint->NextSiblingElement("joint")) {
    if (const char* name = joint->Attribute("name")) result.joint_order.emplace(name, joint_index++);
    const auto* parent = joint->FirstChildElement("parent");
    const char* parent_link = parent ? parent->Attribute("link") : nullptr;
    if (parent_link && std::string(parent_link) == "world") world_is_parent = true;
  }
  for (auto* link = robot->FirstChildElement("link"); link; link = link->NextSiblingElement("link"))
    if (const char* name = link->Attribute("name"); name && std::string(name) == "world") world_is_declared = true;
  if (world_is_parent && !world_is_declared) {  // Drake, Gazebo and Simbody read it as the world frame
    tinyxml2::XMLElement* world = document.NewElement("link");
    world->SetAttribute("name", "world");
    robot->InsertFirstChild(world);
    result.world_link_added = true;
  }
  for (auto* link = robot->FirstChildElement("link"); link; link = link->NextSiblingElement("link")) {
    const char* link_name = link->Attribute("name");
    if (!link_name) continue;  // urdfdom reports it
    int collision_index = 0;
    for (auto* collision = link->FirstChildElement("collision"); collision;
         collision = collision->NextSiblingElement("collision"), ++collision_index) {
      auto* geometry = collision->FirstChildElement("geometry");
      auto* capsule = geometry ? geometry->FirstChildElement() : nullptr;
      if (!capsule || std::string(capsule->Name()) != "capsule") continue;
      const std::string where = source + ":" + std::to_string(capsule->GetLineNum()) + ": link '" + link_name + "'";
      const double radius = parsePositiveAttribute(capsule, "radius", where);
      const double length = parsePositiveAttribute(capsule, "length", where);
      result.capsules[link_name][collision_index] = Shape::capsule(radius, length);
      capsule->SetName("cylinder");  // urdfdom sees a cylinder; we restore the capsule
    }
  }
  tinyxml2::XMLPrinter printer;
  document.Print(&printer);
  result.xml_for_urdfdom = printer.CStr();
  return result;
}

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond rotation(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  transform.linear() = rotation.normalized().toRotationMatrix();
  transform.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return transform;
}

/// Resolves a mesh reference to an existing file, or returns an empty string.
std::string resolveMeshPath(const std::string& uri, const fs::path& base_directory,
                            const std::vector<std::string>& package_paths) {
  auto existing = [](const fs::path& candidate) -> std::string {
    std::error_code ec;
    return fs::is_regular_file(candidate, ec) ? candidate.lexically_normal().string() : std::string();
  };
  const std::string package_prefix = "package://";
  const std::string file_prefix = "file://";
  if (uri.rfind(package_prefix, 0) == 0) {
    // "package:///name/..." (an extra slash, as in Talos' URDF) names the same package.
    const std::string rest = uri.substr(std::min(uri.find_first_not_of('/', package_prefix.size()), uri.size()));
    const std::size_t slash = rest.find('/');
    if (slash == std::string::npos) return {};
    const std::string package = rest.substr(0, slash);
    const std::string inside = rest.substr(slash + 1);
    // Roots hold packages as ROOT/<package>, or are the package itself (named like it).
    std::vector<fs::path> roots(package_paths.begin(), package_paths.end());
    auto addSearchPath = [&roots](const char* variable, const char* below) {
      const char* value = std::getenv(variable);
      if (!value) return;
      std::stringstream stream(value);
      for (std::string item; std::getline(stream, item, ':');)
        if (!item.empty()) roots.push_back(fs::path(item) / below);
    };
    addSearchPath("ROS_PACKAGE_PATH", "");
    addSearchPath("AMENT_PREFIX_PATH", "share");  // ROS 2: <prefix>/share/<package>
    // The URDF's folder and its parents: <package>/urdf/x.urdf, or packages side by side.
    std::error_code ec;
    for (fs::path ancestor = fs::absolute(base_directory.empty() ? fs::path(".") : base_directory, ec).lexically_normal();
         !ancestor.empty(); ancestor = ancestor.parent_path()) {
      roots.push_back(ancestor);
      if (ancestor == ancestor.parent_path()) break;
    }
    for (const fs::path& root : roots) {
      if (root.filename() == package)
        if (auto found = existing(root / inside); !found.empty()) return found;
      if (auto found = existing(root / package / inside); !found.empty()) return found;
    }
    return {};
  }
  if (uri.rfind(file_prefix, 0) == 0) return existing(uri.substr(file_prefix.size()));
  const fs::path path(uri);
  return existing(path.is_absolute() ? path : base_directory / path);
}

class DescriptionBuilder {
 public:
  DescriptionBuilder(const urdf::ModelInterface& model, PrePass pre_pass, std::string source,
                     fs::path base_directory, const UrdfReadOptions& options)
      : model_(model), pre_pass_(std::move(pre_pass)), base_directory_(std::move(base_directory)), options_(options) {
    description_.name = model.getName();
    description_.source = std::move(source);
  }

  RobotDescription build() {
    const urdf::LinkConstSharedPtr root = model_.getRoot();
    if (!root) throw InputError(description_.source + ": the URDF has no root link");
    addTree(*root);
    resolveMimics();
    reportMissingMeshes();
    if (pre_pass_.world_link_added)
      description_.notes.push_back(description_.source +
                                   ": parent link 'world' is not declared; it is taken as the world frame");
    return std::move(description_);
  }

 private:
  std::string where(const std::string& kind, const std::string& name) const {
    return description_.source + ": " + kind + " '" + name + "'";
  }

  /// Depth first from the root, children in document order; joint i is the parent joint of the
  /// link it reaches. Iterative, so that long chains cannot overflow the stack; a link reached
  /// twice (a kinematic loop or a second parent) is an error.
  void addTree(const urdf::Link& root) {
    struct Pending {
      const urdf::Link* link;
      const urdf::Joint* joint;  ///< nullptr for the root
      int parent_link;
    };
    std::vector<Pending> stack{{&root, nullptr, -1}};
    std::set<std::string> visited;
    while (!stack.empty()) {
      const Pending item = stack.back();
      stack.pop_back();
      if (!visited.insert(item.link->name).second)
        throw InputError(where("link", item.link->name) + ": reached a second time through joint '" +
                         (item.joint ? item.joint->name : std::string("?")) + "' (a kinematic loop or a second parent)");
      const int link_index = static_cast<int>(description_.links.size());
      int parent_joint = -1;
      if (item.joint) {
        parent_joint = static_cast<int>(description_.joints.size());
        description_.joints.push_back(makeJoint(*item.joint, item.parent_link));
        description_.joints.back().child_link = link_index;
      }
      description_.links.push_back(makeLink(*item.link, parent_joint));

      std::vector<urdf::JointSharedPtr> children = item.link->child_joints;
      std::stable_sort(children.begin(), children.end(), [this](const auto& a, const auto& b) {
        return documentIndex(a->name) > documentIndex(b->name);  // reversed: the stack pops the first
      });
      for (const urdf::JointSharedPtr& joint : children) {
        const auto child = model_.links_.find(joint->child_link_name);
        if (child == model_.links_.end())
          throw InputError(where("joint", joint->name) + ": child link '" + joint->child_link_name + "' does not exist");
        stack.push_back({child->second.get(), joint.get(), link_index});
      }
    }
  }

  int documentIndex(const std::string& joint_name) const {
    const auto it = pre_pass_.joint_order.find(joint_name);
    return it == pre_pass_.joint_order.end() ? 1 << 30 : it->second;
  }

  JointDescription makeJoint(const urdf::Joint& joint, int parent_link) const {
    JointDescription result;
    result.name = joint.name;
    result.parent_link = parent_link;
    result.origin = toIsometry(joint.parent_to_joint_origin_transform);
    if (!result.origin.matrix().allFinite() || !(result.origin.translation().cwiseAbs().maxCoeff() < 1e6))
      throw InputError(where("joint", joint.name) + ": <origin> must be finite and within 1e6 m");
    switch (joint.type) {
      case urdf::Joint::REVOLUTE: result.type = JointType::Revolute; break;
      case urdf::Joint::CONTINUOUS: result.type = JointType::Continuous; break;
      case urdf::Joint::PRISMATIC: result.type = JointType::Prismatic; break;
      case urdf::Joint::FIXED: result.type = JointType::Fixed; break;
      case urdf::Joint::FLOATING:
        throw InputError(where("joint", joint.name) +
                         ": type 'floating' is not supported (rhomp robots have a fixed base; give the base pose instead)");
      case urdf::Joint::PLANAR:
        throw InputError(where("joint", joint.name) + ": type 'planar' is not supported");
      default:
        throw InputError(where("joint", joint.name) + ": unknown joint type");
    }
    if (result.type == JointType::Fixed) return result;

    result.axis = Eigen::Vector3d(joint.axis.x, joint.axis.y, joint.axis.z);
    const double largest = result.axis.cwiseAbs().maxCoeff();  // scale first: no overflow in the norm
    if (!result.axis.allFinite() || !(largest > 0.0))
      throw InputError(where("joint", joint.name) + ": <axis> must be a finite, non-zero vector");
    result.axis = (result.axis / largest).normalized();

    if (result.type == JointType::Continuous) {
      result.lower = -std::numeric_limits<double>::infinity();
      result.upper = std::numeric_limits<double>::infinity();
    }
    if (joint.limits) {
      if (result.type != JointType::Continuous) {
        result.lower = joint.limits->lower;
        result.upper = joint.limits->upper;
      }
      result.velocity = joint.limits->velocity;
      result.effort = joint.limits->effort;
    }
    if (!(result.lower <= result.upper))
      throw InputError(where("joint", joint.name) + ": lower limit " + std::to_string(result.lower) +
                       " is above upper limit " + std::to_string(result.upper));
    if (!(result.velocity >= 0.0) || !(result.effort >= 0.0))
      throw InputError(where("joint", joint.name) + ": velocity and effort limits must be non-negative");
    if (joint.mimic) result.mimic = Mimic{joint.mimic->joint_name, joint.mimic->multiplier, joint.mimic->offset};
    return result;
  }

  LinkDescription makeLink(const urdf::Link& link, int parent_joint) {
    LinkDescription result;
    result.name = link.name;
    result.parent_joint = parent_joint;
    if (link.inertial) {
      const urdf::Inertial& inertial = *link.inertial;
      const Eigen::Isometry3d frame = toIsometry(inertial.origin);
      Eigen::Matrix3d inertia;
      inertia << inertial.ixx, inertial.ixy, inertial.ixz, inertial.ixy, inertial.iyy, inertial.iyz, inertial.ixz,
          inertial.iyz, inertial.izz;
      const Eigen::Vector3d com(inertial.origin.position.x, inertial.origin.position.y, inertial.origin.position.z);
      if (!std::isfinite(inertial.mass) || inertial.mass < 0.0 || inertial.mass > 1e9 || !inertia.allFinite() ||
          !(inertia.cwiseAbs().maxCoeff() < 1e12) || !(com.cwiseAbs().maxCoeff() < 1e6))
        throw InputError(where("link", link.name) +
                         ": <inertial> needs a mass in [0, 1e9] kg, finite inertia below 1e12 kg m^2 and an origin within 1e6 m");
      result.has_inertial = true;
      result.mass = inertial.mass;
      result.com = frame.translation();
      result.inertia = frame.linear() * inertia * frame.linear().transpose();
    }
    const auto capsules = pre_pass_.capsules.find(link.name);
    for (std::size_t i = 0; i < link.collision_array.size(); ++i) {
      const urdf::Collision& collision = *link.collision_array[i];
      CollisionElement element;
      element.name = collision.name;
      element.origin = toIsometry(collision.origin);
      if (capsules != pre_pass_.capsules.end() && capsules->second.count(static_cast<int>(i))) {
        element.shape = capsules->second.at(static_cast<int>(i));
      } else if (!makeShape(*collision.geometry, link.name, element.shape)) {
        continue;  // unresolved mesh, counted for the warning
      }
      result.collisions.push_back(std::move(element));
    }
    if (!link.collision_array.empty() && result.collisions.empty()) links_without_geometry_.push_back(link.name);
    for (const urdf::VisualSharedPtr& visual : link.visual_array) {
      if (visual && visual->geometry && visual->geometry->type == urdf::Geometry::MESH) {
        const auto& mesh = static_cast<const urdf::Mesh&>(*visual->geometry);
        if (resolveMeshPath(mesh.filename, base_directory_, options_.package_paths).empty())
          noteMissingMesh(mesh.filename, /*collision=*/false);
      }
    }
    return result;
  }

  bool makeShape(const urdf::Geometry& geometry, const std::string& link_name, Shape& shape) {
    switch (geometry.type) {
      case urdf::Geometry::SPHERE:
        shape = Shape::sphere(static_cast<const urdf::Sphere&>(geometry).radius);
        break;
      case urdf::Geometry::BOX: {
        const auto& dim = static_cast<const urdf::Box&>(geometry).dim;
        shape = Shape::box(Eigen::Vector3d(dim.x, dim.y, dim.z));
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
        shape = Shape::cylinder(cylinder.radius, cylinder.length);
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& mesh = static_cast<const urdf::Mesh&>(geometry);
        shape.kind = Shape::Kind::Mesh;
        shape.mesh_file = resolveMeshPath(mesh.filename, base_directory_, options_.package_paths);
        shape.mesh_scale = Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z);
        // A negative factor mirrors the mesh (left and right parts from one file, as in Talos' URDF).
        if (!shape.mesh_scale.allFinite() || !(shape.mesh_scale.array() != 0.0).all())
          throw InputError(where("link", link_name) + ": mesh scale must be finite and non-zero, got " + std::to_string(mesh.scale.x) +
                           " " + std::to_string(mesh.scale.y) + " " + std::to_string(mesh.scale.z));
        if (shape.mesh_file.empty()) {
          noteMissingMesh(mesh.filename, /*collision=*/true);
          return false;
        }
        return true;
      }
    }
    const bool positive = shape.kind == Shape::Kind::Box ? (shape.box_size.array() > 0.0).all() : shape.radius > 0.0;
    const bool length_ok = shape.kind != Shape::Kind::Cylinder || shape.length > 0.0;
    if (!positive || !length_ok || !shape.box_size.allFinite() || !std::isfinite(shape.radius) ||
        !std::isfinite(shape.length))
      throw InputError(where("link", link_name) + ": " + toString(shape.kind) +
                       " collision geometry must have positive, finite dimensions");
    return true;
  }

  void noteMissingMesh(const std::string& uri, bool collision) {
    if (missing_meshes_ == 0) first_missing_mesh_ = uri;
    ++missing_meshes_;
    if (collision) ++missing_collision_meshes_;
  }

  void reportMissingMeshes() {
    if (missing_meshes_ == 0) return;
    std::ostringstream message;
    message << description_.source << ": " << missing_meshes_ << " mesh file(s) not found (first: "
            << first_missing_mesh_ << "); visual meshes are not used";
    if (missing_collision_meshes_ > 0)
      message << ", and the " << missing_collision_meshes_
              << " collision mesh(es) among them are left out (add the package root with ROS_PACKAGE_PATH, "
                 "robot.package_paths or --package-path)";
    description_.warnings.push_back(message.str());
    if (links_without_geometry_.empty()) return;
    std::ostringstream links;
    links << description_.source << ": link" << (links_without_geometry_.size() > 1 ? "s " : " ");
    for (std::size_t i = 0; i < links_without_geometry_.size(); ++i) links << (i ? ", '" : "'") << links_without_geometry_[i] << "'";
    links << (links_without_geometry_.size() > 1 ? " have" : " has")
          << " no collision geometry left (their meshes were not found): nothing keeps them from colliding";
    description_.warnings.push_back(links.str());
  }

  /// Mimic joints must follow a movable, non-circular chain of masters.
  void resolveMimics() const {
    for (const JointDescription& joint : description_.joints) {
      const JointDescription* current = &joint;
      for (std::size_t hops = 0; current->mimic; ++hops) {
        const int master = description_.findJoint(current->mimic->joint);
        if (master < 0)
          throw InputError(where("joint", current->name) + ": <mimic> refers to unknown joint '" + current->mimic->joint + "'");
        current = &description_.joints[master];
        if (current->type == JointType::Fixed)
          throw InputError(where("joint", joint.name) + ": <mimic> refers to fixed joint '" + current->name + "'");
        if (hops > description_.joints.size())
          throw InputError(where("joint", joint.name) + ": <mimic> joints form a cycle");
      }
    }
  }

  const urdf::ModelInterface& model_;
  PrePass pre_pass_;
  fs::path base_directory_;
  const UrdfReadOptions& options_;
  RobotDescription description_;
  int missing_meshes_ = 0;
  int missing_collision_meshes_ = 0;
  std::string first_missing_mesh_;
  std::vector<std::string> links_without_geometry_;
};

}  // namespace

RobotDescription readUrdfString(const std::string& xml, const std::string& source_name,
                                const std::string& base_directory, const UrdfReadOptions& options) {
  // Counted before any parsing: a chain of 10^6 links would take urdfdom and the n^2 pair list
  // minutes and gigabytes.
  std::size_t links = 0;
  for (std::size_t at = xml.find("<link"); at != std::string::npos; at = xml.find("<link", at + 5)) ++links;
  if (links > kMaxUrdfLinks)
    throw InputError(source_name + ": " + std::to_string(links) + " <link> elements; rhomp reads robots of up to " +
                     std::to_string(kMaxUrdfLinks) + " links");
  PrePass pre_pass = prePass(xml, source_name);
  std::vector<std::string> errors;
  const urdf::ModelInterfaceSharedPtr model = parseWithUrdfdom(pre_pass.xml_for_urdfdom, errors);
  if (!model || !errors.empty()) {  // urdfdom also drops bad elements with only a message
    std::string reason = errors.empty() ? std::string("urdfdom rejected it") : errors.front();
    for (std::size_t i = 1; i < errors.size() && i < 3; ++i) reason += "; " + errors[i];
    throw InputError(source_name + ": invalid URDF: " + reason);
  }
  return DescriptionBuilder(*model, std::move(pre_pass), source_name, base_directory, options).build();
}

RobotDescription readUrdfFile(const std::string& path, const UrdfReadOptions& options) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": URDF file not found");
  checkInputFileSize(path, "URDF file");
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw InputError(path + ": cannot open URDF file");
  std::ostringstream content;
  content << stream.rdbuf();
  const fs::path directory = fs::path(path).parent_path();
  return readUrdfString(content.str(), path, directory.empty() ? "." : directory.string(), options);
}

}  // namespace rhomp::robot
