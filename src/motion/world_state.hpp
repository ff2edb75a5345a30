#pragma once
/// @file
/// The state of the environment that MPs read: object poses and which objects are grasped, and
/// the conditions a responsibility (paper sec. II-A, r in [0, 1]) is made of.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rhomp::robot {
struct CollisionData;
}

namespace rhomp::motion {

struct WorldState {
  std::vector<Eigen::Isometry3d> object_pose;  ///< per environment object (CollisionModel order)
  std::vector<bool> grasped;                   ///< per object
  std::vector<int> carried_by;                 ///< per object: the link that holds it, -1 if none
  /// Per object (empty: none moves): its linear velocity in the world [m/s], and for how much
  /// longer a step moves it with that velocity [s] (a tracked hand: the Kalman filter's
  /// estimate over T_rho, then held; KinematicSimulator::step). A negative motion time: a hand
  /// not tracked yet (it does not move, and a prediction's eq. 12 sees no hand).
  std::vector<Eigen::Vector3d> object_velocity;
  std::vector<double> object_motion_time;
};

/// One clause of a responsibility: the product of all clauses is r.
struct ConditionClause {
  enum class Kind { Grasped, NotGrasped, Inside, Outside };
  Kind kind = Kind::Grasped;
  int object = -1;
  Eigen::Vector3d min = Eigen::Vector3d::Zero();  ///< Inside/Outside: axis-aligned box in the world
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  /// Inside/Outside blend over this distance [m] (a product of logistic edges), so r changes
  /// smoothly when an object crosses a region boundary.
  double softness = 0.01;
};

/// The collision model's objects where the world has them: poses and carrying links (sized alike).
void placeObjects(const WorldState& world, robot::CollisionData& collision);

/// r = product of the clauses, in [0, 1]; 1 for no clauses.
double evaluateCondition(const std::vector<ConditionClause>& clauses, const WorldState& world);

}  // namespace rhomp::motion
