/// @file
/// The Simbody multibody system of a RobotModel. Compiled without NDEBUG (rhomp_simbody).

#include <algorithm>
#include <cmath>

#include "common/input_error.hpp"
#include "robot/robot_model_impl.hpp"
#include "robot/simbody_access.hpp"

namespace rhomp::robot {

namespace {

SimTK::Transform toSimbody(const Eigen::Isometry3d& pose) {
  SimTK::Mat33 rotation;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rotation(i, j) = pose.linear()(i, j);
  const Eigen::Vector3d& p = pose.translation();
  return SimTK::Transform(SimTK::Rotation(rotation), SimTK::Vec3(p.x(), p.y(), p.z()));
}

SimTK::UnitVec3 toSimbodyAxis(const Eigen::Vector3d& axis) { return SimTK::UnitVec3(axis.x(), axis.y(), axis.z()); }

/// Simbody mass properties about the body origin. Returns false (and a valid stand-in) when the
/// URDF inertia is not physically valid.
bool massProperties(const LinkDescription& link, SimTK::MassProperties& result) {
  constexpr double kNegligibleMass = 1e-6;  // links without <inertial>
  if (!link.has_inertial || link.mass <= 0.0) {
    result = SimTK::MassProperties(kNegligibleMass, SimTK::Vec3(0), SimTK::Inertia(0.4 * kNegligibleMass * 1e-4));
    return true;
  }
  const Eigen::Matrix3d& I = link.inertia;
  const SimTK::SymMat33 inertia_com(I(0, 0), I(1, 0), I(1, 1), I(2, 0), I(2, 1), I(2, 2));
  const SimTK::Vec3 com(link.com.x(), link.com.y(), link.com.z());
  const bool valid = SimTK::Inertia::isValidInertiaMatrix(inertia_com);
  const double stand_in = std::max(std::abs(I.trace()) / 3.0, 1e-9);
  const SimTK::Inertia about_com = valid ? SimTK::Inertia(inertia_com) : SimTK::Inertia(stand_in);
  result = SimTK::MassProperties(link.mass, com, about_com.shiftFromMassCenter(-com, link.mass));
  return valid;
}

}  // namespace

void SimbodySystemDeleter::operator()(SimbodySystem* system) const { delete system; }

namespace {
std::unique_ptr<SimbodySystem, SimbodySystemDeleter> buildSimbodySystemOrThrow(RobotModel::Impl& m);
}  // namespace

std::unique_ptr<SimbodySystem, SimbodySystemDeleter> buildSimbodySystem(RobotModel::Impl& m) {
  try {
    return buildSimbodySystemOrThrow(m);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& error) {  // Simbody's messages span several lines: keep the first
    std::string message = error.what();
    message = message.substr(0, message.find('\n'));
    throw InputError(m.description.source + ": Simbody rejected the robot: " + message);
  }
}

namespace {

std::unique_ptr<SimbodySystem, SimbodySystemDeleter> buildSimbodySystemOrThrow(RobotModel::Impl& m) {
  std::unique_ptr<SimbodySystem, SimbodySystemDeleter> result(new SimbodySystem);
  SimbodySystem& s = *result;
  const RobotDescription& d = m.description;
  // A Pin turns about z and a Slider moves along x of its mobilizer frames, so the inboard frame
  // F = origin * R_axis and the outboard frame M = R_axis map that direction onto the URDF axis.
  s.link_body.resize(d.links.size());
  for (std::size_t l = 0; l < d.links.size(); ++l) {
    const LinkDescription& link = d.links[l];
    SimTK::MassProperties mass_properties;
    if (!massProperties(link, mass_properties))
      m.description.warnings.push_back(d.source + ": link '" + link.name +
                                       "': inertia is not physically valid; Simbody uses a sphere of equal trace");
    const SimTK::Body::Rigid body(mass_properties);
    if (link.parent_joint < 0) {
      s.link_body[l] = SimTK::MobilizedBody::Weld(s.matter.Ground(), toSimbody(m.base_pose), body, SimTK::Transform())
                           .getMobilizedBodyIndex();
      continue;
    }
    const JointDescription& joint = d.joints[link.parent_joint];
    SimTK::MobilizedBody& parent = s.matter.updMobilizedBody(s.link_body[joint.parent_link]);
    const SimTK::Transform X_P_joint = toSimbody(joint.origin);
    switch (joint.type) {
      case JointType::Fixed:
        s.link_body[l] = SimTK::MobilizedBody::Weld(parent, X_P_joint, body, SimTK::Transform()).getMobilizedBodyIndex();
        break;
      case JointType::Revolute:
      case JointType::Continuous: {
        const SimTK::Transform X_axis(SimTK::Rotation(toSimbodyAxis(joint.axis), SimTK::ZAxis));
        s.link_body[l] = SimTK::MobilizedBody::Pin(parent, X_P_joint * X_axis, body, X_axis).getMobilizedBodyIndex();
        break;
      }
      case JointType::Prismatic: {
        const SimTK::Transform X_axis(SimTK::Rotation(toSimbodyAxis(joint.axis), SimTK::XAxis));
        s.link_body[l] = SimTK::MobilizedBody::Slider(parent, X_P_joint * X_axis, body, X_axis).getMobilizedBodyIndex();
        break;
      }
    }
  }
  SimTK::Force::Gravity(s.forces, s.matter, SimTK::UnitVec3(0, 0, -1), 9.81);
  // Mimic joints: q_mimic - multiplier q_master - offset = 0 (a holonomic coordinate coupler).
  for (const RobotModel::Impl::Movable& entry : m.movable) {
    const RobotModel::Impl::Movable& master = m.movable[m.independent[entry.owner]];
    if (&master == &entry) continue;
    SimTK::Vector coefficients(3);
    coefficients[0] = 1.0;
    coefficients[1] = -entry.multiplier;
    coefficients[2] = -entry.offset;
    SimTK::Constraint::CoordinateCoupler(
        s.matter, new SimTK::Function::Linear(coefficients),
        std::vector<SimTK::MobilizedBodyIndex>{s.link_body[entry.child_link], s.link_body[master.child_link]},
        std::vector<SimTK::MobilizerQIndex>{SimTK::MobilizerQIndex(0), SimTK::MobilizerQIndex(0)});
  }

  s.system.realizeTopology();
  s.default_state = s.system.getDefaultState();
  s.system.realizeModel(s.default_state);
  for (const RobotModel::Impl::Movable& entry : m.movable) {
    const SimTK::MobilizedBody& body = s.matter.getMobilizedBody(s.link_body[entry.child_link]);
    s.movable_q.push_back(body.getFirstQIndex(s.default_state));
    s.movable_u.push_back(body.getFirstUIndex(s.default_state));
    s.default_state.updQ()[s.movable_q.back()] = entry.offset;
  }
  return result;
}

}  // namespace

const SimbodySystem& simbodySystem(const RobotModel& robot) { return *robot.impl().simbody; }

SimTK::State simbodyStateAt(const RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q) {
  const RobotModel::Impl& m = robot.impl();
  if (q.size() != robot.dof() || !q.allFinite())
    throw InputError("simbodyStateAt: expected " + std::to_string(robot.dof()) + " finite joint values");
  SimTK::State state = m.simbody->default_state;
  for (std::size_t k = 0; k < m.movable.size(); ++k)
    state.updQ()[m.simbody->movable_q[k]] = m.movable[k].multiplier * q[m.movable[k].owner] + m.movable[k].offset;
  m.simbody->system.realize(state, SimTK::Stage::Position);
  return state;
}

}  // namespace rhomp::robot
