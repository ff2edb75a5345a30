#pragma once
/// @file
/// The scenario reader's inside (scenario.cpp, and one scenario_<section>.cpp per part of the
/// file: robot and scene, the human hand, parameters, optimizer, MPs and skills): a Builder reads
/// the merged YAML tree section by section into a Scenario, each value checked where it is read
/// (an InputError names the file, line and key). Not part of the API: only those files include it.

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
#include "scenario/scenario.hpp"
#include "scenario/scenario_keys.hpp"
#include "scenario/yaml_reader.hpp"

namespace rhomp::scenario::detail {

using motion::ConditionClause;
using motion::FrameRef;
using motion::NodeRef;

class Builder {
 public:
  Builder(YamlReader& reader, const LoadOptions& options, Scenario& scenario) : r_(reader), options_(options), s_(scenario) {}

  void build();

 private:
  /// One number of a section: its key, the field it sets where the file gives it (the field's
  /// default stays otherwise) and the values it admits.
  struct NumberField {
    const char* name;
    double* value;
  };
  /// The plain numbers of the map `n` at key path `k`, each checked against its range in the
  /// section's key table (scenario_keys.hpp: "> 0", ">= 0" or "any").
  void readNumbers(const YAML::Node& n, const std::string& k, std::initializer_list<NumberField> fields);

  // ---- robot ----------------------------------------------------------------------------------
  void readRobot(const YAML::Node& node);

  /// robot.frames (name -> link, or {link, point, rpy}), robot.joint_groups (name -> joints) and
  /// robot.poses (name -> {joint: value}): the names a behaviour file uses, bound to this robot's
  /// links and joints, so that one behaviour serves several robots.
  void readNames(const YAML::Node& robot);

  /// A link, or a robot.frames name: its link and the frame's offset in it.
  struct NamedFrame {
    std::string link;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();            ///< origin in the link frame [m]
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();     ///< axes in the link frame
  };
  NamedFrame namedFrame(const std::string& name) const;
  std::string linkName(const std::string& name) const { return namedFrame(name).link; }

  /// A point given in the (named) frame at `node`, expressed in its link: p_L = p_F + R_F p.
  Eigen::Vector3d pointInLink(const YAML::Node& frame_node, const std::string& frame_key, const YAML::Node& point_node,
                              const std::string& point_key);

  /// A list of joint names or one name (robot.joint_groups names expanded), each checked; their q indices.
  std::vector<int> jointList(const YAML::Node& node, const std::string& key);

  /// Runs `read` (which reads a file named at `node`); its InputError gets this file, line and key.
  template <class Read>
  auto withKey(const YAML::Node& node, const std::string& key, Read read) -> decltype(read()) {
    try {
      return read();
    } catch (const InputError& error) {
      r_.fail(node, key, error.what());
    }
  }

  const std::set<std::string>& jointNames();

  Eigen::Isometry3d pose(const YAML::Node& node, const std::string& key);

  // ---- objects and the human hand ------------------------------------------------------------
  void readObjects(const YAML::Node& root);

  void readHand(const YAML::Node& node);

  void readHandCsv(const std::string& path);

  int objectIndex(const std::string& name) const;

  // ---- collision, grasping --------------------------------------------------------------------
  void readCollision(const YAML::Node& node, const YAML::Node& graspables);

  /// Also excludes the pairs between a graspable object and its hand and finger links, and pairs
  /// the object with the other objects (it is carriable).
  void readGraspables(const YAML::Node& node, robot::CollisionPairOptions& options);

  /// parameters.plant.divergence (plant::DivergenceLimits).
  void readDivergence(const YAML::Node& d, const std::string& dk, plant::DivergenceLimits& limits);

  struct PendingAttachment {
    std::size_t graspable;
    YAML::Node attach, release;
    std::string key;
  };

  /// graspables[i].attach_mp / release_mp: MP names, known once the MPs are read.
  void resolveAttachments();

  // ---- parameters -----------------------------------------------------------------------------
  void readParameters(const YAML::Node& node);

  // ---- optimizer ------------------------------------------------------------------------------
  void readOptimizer(const YAML::Node& root);

  // ---- MPs and skills -------------------------------------------------------------------------
  FrameRef frame(const YAML::Node& node, const std::string& key);

  int link(const YAML::Node& node, const std::string& key);

  std::shared_ptr<const motion::TaskMap> task(const YAML::Node& mp, const std::string& key);

  /// A joint MP's goal: one value per joint, or the name of a robot.poses entry that sets them all.
  Eigen::VectorXd jointGoal(const YAML::Node& node, const std::string& key, const std::vector<int>& joints);

  std::vector<ConditionClause> conditions(const YAML::Node& node, const std::string& key);

  void readMotion(const YAML::Node& root);

  static std::set<std::string> allNodeNames(const std::map<std::string, NodeRef>& nodes);

  void readTargetAndReactions(const YAML::Node& root);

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

}  // namespace rhomp::scenario::detail
