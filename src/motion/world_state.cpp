#include "motion/world_state.hpp"

#include "common/logistic.hpp"
#include "robot/collision_model.hpp"

namespace rhomp::motion {

void placeObjects(const WorldState& world, robot::CollisionData& collision) {
  for (std::size_t o = 0; o < world.object_pose.size(); ++o) {
    collision.object_pose[o] = world.object_pose[o];
    collision.object_carrier[o] = world.carried_by[o];
  }
}

double evaluateCondition(const std::vector<ConditionClause>& clauses, const WorldState& world) {
  double r = 1.0;
  for (const ConditionClause& clause : clauses) {
    switch (clause.kind) {
      case ConditionClause::Kind::Grasped: r *= world.grasped[clause.object] ? 1.0 : 0.0; break;
      case ConditionClause::Kind::NotGrasped: r *= world.grasped[clause.object] ? 0.0 : 1.0; break;
      case ConditionClause::Kind::Inside:
      case ConditionClause::Kind::Outside: {
        const Eigen::Vector3d p = world.object_pose[clause.object].translation();
        double inside = 1.0;
        for (int i = 0; i < 3; ++i)
          inside *= logistic((p[i] - clause.min[i]) / clause.softness) * logistic((clause.max[i] - p[i]) / clause.softness);
        r *= clause.kind == ConditionClause::Kind::Inside ? inside : 1.0 - inside;
        break;
      }
    }
  }
  return r;
}

}  // namespace rhomp::motion
