#pragma once
/// @file
/// A robot as plain data, independent of any parser or physics engine: the kinematic tree with
/// inertias, joint limits and collision shapes. `readUrdfFile` fills it from a URDF; `RobotModel`
/// builds the Simbody system from it.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "robot/shape.hpp"

namespace rhomp::robot {

enum class JointType { Revolute, Continuous, Prismatic, Fixed };

const char* toString(JointType type);

/// q_this = multiplier * q_master + offset (URDF <mimic>).
struct Mimic {
  std::string joint;
  double multiplier = 1.0;
  double offset = 0.0;
};

struct JointDescription {
  std::string name;
  JointType type = JointType::Fixed;
  int parent_link = -1;                   ///< index into RobotDescription::links
  int child_link = -1;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< parent link frame -> joint frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();           ///< unit axis in the joint (= child) frame
  double lower = 0.0, upper = 0.0;        ///< position limits; -inf/+inf for continuous joints
  double velocity = 0.0, effort = 0.0;    ///< 0 where the URDF gives none
  std::optional<Mimic> mimic;
};

struct CollisionElement {
  std::string name;
  Shape shape;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< link frame -> shape frame
};

struct LinkDescription {
  std::string name;
  int parent_joint = -1;                  ///< index into RobotDescription::joints, -1 for the root
  /// Links without <inertial> have has_inertial = false, mass 0 and zero inertia (see RobotModel).
  bool has_inertial = false;
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();           ///< in the link frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();       ///< about the com, link-frame axes
  std::vector<CollisionElement> collisions;
};

/// Links are ordered parent before child (depth first, children in document order); joints are
/// ordered likewise, so movable joints appear in the order users see them.
struct RobotDescription {
  std::string name;
  std::string source;                     ///< file name for messages
  std::vector<LinkDescription> links;
  std::vector<JointDescription> joints;
  std::vector<std::string> warnings;      ///< each to be shown once (e.g. unresolved mesh paths)
  std::vector<std::string> notes;         ///< conventions applied (e.g. an undeclared 'world' parent)

  int findLink(const std::string& name) const;   ///< -1 if absent
  int findJoint(const std::string& name) const;  ///< -1 if absent
  /// The independent joint that drives `joint` through its chain of mimic masters (checked
  /// acyclic by the reader), q_joint = multiplier q_master + offset; the joint itself if it mimics none.
  struct MimicMaster {
    int joint = -1;
    double multiplier = 1.0, offset = 0.0;
  };
  MimicMaster resolveMimic(int joint) const;
};

/// The most links a URDF may have (a humanoid has 30 to 60; the state of the horizon problem
/// and its collision pairs grow with them): more is an InputError before the file is parsed.
constexpr std::size_t kMaxUrdfLinks = 1000;

/// Options for reading a URDF.
struct UrdfReadOptions {
  /// Roots searched first for package://NAME/...: each holds NAME/ or is NAME itself. Then
  /// ROS_PACKAGE_PATH's entries, AMENT_PREFIX_PATH's entries /share, and the URDF's folder and
  /// its parents (the <NAME>/urdf/x.urdf + <NAME>/meshes layout, or packages side by side).
  std::vector<std::string> package_paths;
};

/// Reads a URDF file through urdfdom. Beyond the standard it accepts `<capsule radius length>`
/// as collision geometry (length = distance between the cap centres, axis z, as in SDF and Drake).
/// Throws InputError naming the file and the element on: missing file, malformed XML, a URDF
/// urdfdom rejects, floating or planar joints, mimic joints that refer to an unknown or fixed
/// joint or form a cycle, a collision mesh that exists but cannot be read.
/// Visual meshes are never loaded; collision meshes whose path cannot be resolved leave the link
/// without that shape and produce one warning (and one per link left without any geometry).
/// A joint whose parent is an undeclared link 'world' is attached to the world frame (a note).
RobotDescription readUrdfFile(const std::string& path, const UrdfReadOptions& options = {});

/// The same from a string; `source_name` names it in messages, `base_directory` resolves
/// relative mesh paths.
RobotDescription readUrdfString(const std::string& xml, const std::string& source_name,
                                const std::string& base_directory = ".",
                                const UrdfReadOptions& options = {});

}  // namespace rhomp::robot
