/// @file
/// `rhomp inspect` and `rhomp fk`.

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "common/input_error.hpp"
#include "robot/collision_model.hpp"
#include "robot/convex_hull.hpp"
#include "robot/mesh_loader.hpp"
#include "robot/robot_model.hpp"
#include "scenario/scene_file.hpp"

namespace rhomp::app {

namespace {

using json = nlohmann::ordered_json;

robot::RobotModel readRobot(const std::string& urdf, const std::vector<std::string>& package_paths) {
  robot::UrdfReadOptions options;
  options.package_paths = package_paths;
  robot::RobotModel robot = robot::RobotModel::fromUrdfFile(urdf, Eigen::Isometry3d::Identity(), options);
  printMessages(robot.description());
  return robot;
}

/// Parses "v1,v2,..." into finite numbers; `what` names the option in messages.
Eigen::VectorXd parseList(const std::string& text, const std::string& what) {
  std::vector<double> values;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');) {
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
    if (item.empty() || used != item.size() || !std::isfinite(value))
      throw InputError(what + ": '" + item + "' is not a finite number");
    values.push_back(value);
  }
  if (!text.empty() && text.back() == ',') throw InputError(what + ": trailing comma in '" + text + "'");
  return Eigen::Map<Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

json limitValue(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

json rows(const Eigen::Ref<const Eigen::MatrixXd>& matrix) {
  json result = json::array();
  for (Eigen::Index r = 0; r < matrix.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < matrix.cols(); ++c) row.push_back(matrix(r, c));
    result.push_back(row);
  }
  return result;
}

}  // namespace

void printMessages(const robot::RobotDescription& description) {
  for (const std::string& note : description.notes) std::cerr << "rhomp: note: " << note << "\n";
  for (const std::string& warning : description.warnings) std::cerr << "rhomp: warning: " << warning << "\n";
}

/// Each collision mesh's convex hull (simplified at `tolerance`) as DIR/<mesh file stem>.obj, in the
/// mesh file's own units (the URDF's scale still applies): a URDF can point at these instead.
void writeHulls(const robot::RobotDescription& description, const std::string& dir, double tolerance) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create the folder: " + ec.message());
  for (const robot::LinkDescription& link : description.links)
    for (const robot::CollisionElement& element : link.collisions) {
      if (element.shape.kind != robot::Shape::Kind::Mesh) continue;
      const std::string& file = element.shape.mesh_file;
      const robot::TriangleMesh hull = robot::convexHull(robot::loadTriangleMesh(file, Eigen::Vector3d::Ones()), file);
      const robot::SimplifiedHull simple = tolerance > 0.0 ? robot::simplifyHull(hull, tolerance, file) : robot::SimplifiedHull{hull, 0.0};
      const std::string out = (std::filesystem::path(dir) / std::filesystem::path(file).stem()).string() + ".obj";
      std::ostringstream comment;
      comment << "convex hull of " << std::filesystem::path(file).filename().string() << " (link " << link.name
              << "), points less than " << tolerance << " m outside left out: it lies inside the full hull, within "
              << simple.inflation << " m";
      robot::writeObjFile(simple.mesh, out, comment.str());
      std::cerr << "rhomp: wrote " << out << ": " << simple.mesh.vertices.size() << " vertices (full hull "
                << hull.vertices.size() << "), within " << simple.inflation * 1e3 << " mm of the full hull\n";
    }
}

int runInspect(const InspectOptions& options) {
  const robot::RobotModel robot = readRobot(options.urdf, options.package_paths);
  if (!options.write_hulls.empty()) writeHulls(robot.description(), options.write_hulls, options.hull_tolerance);
  std::vector<robot::EnvironmentObject> environment;
  if (!options.scene.empty()) environment = scenario::readSceneFile(options.scene);
  robot::CollisionPairOptions pair_options;
  pair_options.prune_beyond = options.prune_beyond;
  const robot::CollisionModel collision(robot, environment, pair_options);
  const robot::RobotDescription& description = robot.description();

  std::vector<int> shapes_per_link(description.links.size(), 0);
  for (const robot::CollisionShape& shape : collision.shapes())
    if (shape.link >= 0) ++shapes_per_link[shape.link];

  if (options.json) {
    json out;
    out["robot"] = description.name;
    out["dof"] = robot.dof();
    out["joints"] = json::array();
    for (int i = 0; i < robot.dof(); ++i) {
      const robot::JointDescription& joint = description.joints[robot.jointDescriptionIndex(i)];
      out["joints"].push_back({{"name", joint.name},
                               {"type", robot::toString(joint.type)},
                               {"lower", limitValue(joint.lower)},
                               {"upper", limitValue(joint.upper)},
                               {"velocity", joint.velocity},
                               {"effort", joint.effort}});
    }
    out["links"] = json::array();
    for (std::size_t l = 0; l < description.links.size(); ++l)
      out["links"].push_back({{"name", description.links[l].name},
                              {"mass", description.links[l].mass},
                              {"collision_shapes", shapes_per_link[l]}});
    out["total_mass"] = robot.totalMass();
    out["collision_pairs"] = collision.pairs().size();
    out["self_collision_pairs"] = collision.numSelfPairs();
    out["environment_collision_pairs"] = collision.pairs().size() - collision.numSelfPairs();
    out["pruned_self_pairs"] = collision.numPrunedPairs();
    std::cout << out.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
    return 0;
  }

  std::cout << "robot " << description.name << " (" << options.urdf << ")\n"
            << "dof " << robot.dof() << ", links " << description.links.size() << ", total mass " << std::fixed
            << std::setprecision(3) << robot.totalMass() << " kg\n\n";
  std::cout << std::left << std::setw(28) << "joint" << std::setw(12) << "type" << std::right << std::setw(10) << "lower"
            << std::setw(10) << "upper" << std::setw(10) << "velocity" << std::setw(10) << "effort" << "\n";
  for (int i = 0; i < robot.dof(); ++i) {
    const robot::JointDescription& joint = description.joints[robot.jointDescriptionIndex(i)];
    std::cout << std::left << std::setw(28) << joint.name << std::setw(12) << robot::toString(joint.type) << std::right
              << std::setw(10) << joint.lower << std::setw(10) << joint.upper << std::setw(10) << joint.velocity
              << std::setw(10) << joint.effort << "\n";
  }
  std::cout << "\n" << std::left << std::setw(28) << "link" << std::right << std::setw(10) << "mass" << std::setw(12)
            << "collision" << "\n";
  for (std::size_t l = 0; l < description.links.size(); ++l)
    std::cout << std::left << std::setw(28) << description.links[l].name << std::right << std::setw(10)
              << description.links[l].mass << std::setw(12) << shapes_per_link[l] << "\n";
  std::cout << "\ncollision pairs " << collision.pairs().size() << " (self " << collision.numSelfPairs()
            << ", environment " << collision.pairs().size() - collision.numSelfPairs() << ")";
  if (options.prune_beyond > 0.0)
    std::cout << "; " << collision.numPrunedPairs() << " more self pairs pruned: they cannot come within "
              << options.prune_beyond << " m anywhere in the joint ranges";
  std::cout << "\n";
  if (options.pairs) {
    robot::KinematicsData kinematics = robot.createData();
    robot::CollisionData distances = collision.createData();
    collision.calcDistances(kinematics, distances);
    std::cout << "\n" << std::left << std::setw(44) << "pair" << std::right << std::setw(16) << "distance at home" << "\n";
    for (std::size_t p = 0; p < collision.pairs().size(); ++p)
      std::cout << std::left << std::setw(44) << collision.pairName(static_cast<int>(p)) << std::right << std::setw(16)
                << distances.pair[p].distance << "\n";
  }
  return 0;
}

int runFk(const FkOptions& options) {
  const robot::RobotModel robot = readRobot(options.urdf, options.package_paths);
  const Eigen::VectorXd q = parseList(options.q, "--q");
  if (q.size() != robot.dof())
    throw InputError("--q: expected " + std::to_string(robot.dof()) + " values (the movable joints of " + options.urdf +
                     "), got " + std::to_string(q.size()));
  const int link = robot.linkIndex(options.link);
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  if (!options.point.empty()) {
    const Eigen::VectorXd values = parseList(options.point, "--point");
    if (values.size() != 3) throw InputError("--point: expected x,y,z, got '" + options.point + "'");
    point = values;
  }
  robot::KinematicsData data = robot.createData();
  robot.calcKinematics(data, q);
  const Eigen::Vector3d position = robot.pointPosition(data, link, point);
  const Eigen::Quaterniond rotation(robot.linkPose(data, link).linear());
  robot::Jacobian6 jacobian(6, robot.dof());
  robot.calcFrameJacobian(data, link, position, jacobian);

  json out;
  out["link"] = options.link;
  out["joints"] = robot.jointNames();
  out["position"] = {position.x(), position.y(), position.z()};
  out["quaternion"] = {rotation.w(), rotation.x(), rotation.y(), rotation.z()};
  out["jacobian_linear"] = rows(jacobian.topRows<3>());
  out["jacobian_angular"] = rows(jacobian.bottomRows<3>());
  std::cout << out.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
  return 0;
}

}  // namespace rhomp::app
