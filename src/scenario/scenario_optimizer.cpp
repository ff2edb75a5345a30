/// @file
/// The scenario reader: section `optimizer` (the horizon problem of eq. 11 and the EKS).

#include "scenario/scenario_builder.hpp"

namespace rhomp::scenario::detail {

void Builder::readOptimizer(const YAML::Node& root) {
  OptimizerSettings& o = s_.optimizer;
  o.joint_limits = joint_limits_;
  const std::string key = "optimizer";
  const YAML::Node node = r_.has(root, "optimizer") ? root["optimizer"] : YAML::Node(YAML::NodeType::Map);
  r_.expectMap(node, key, keyNames("optimizer"));
  r_.setEnclosing(node);
  if (r_.has(node, "precision")) {
    const YAML::Node n = node["precision"];
    const std::string k = key + ".precision";
    r_.expectMap(n, k, keyNames("optimizer.precision"));
    r_.setEnclosing(n);
    optimize::PrecisionSchedule& p = o.precision;
    readNumbers(n, k, {{"transition_q", &p.transition_q}, {"transition_a", &p.transition_a},
                       {"task_start", &p.task_start},     {"task_end", &p.task_end},
                       {"prior_start", &p.prior_start},   {"prior_end", &p.prior_end},
                       {"start_clamp", &p.start_clamp},   {"collision", &p.collision},
                       {"joint_limit", &p.joint_limit}});
  }
  if (r_.has(node, "similarity")) {
    const YAML::Node n = node["similarity"];
    const std::string k = key + ".similarity";
    r_.expectMap(n, k, keyNames("optimizer.similarity"));
    r_.setEnclosing(n);
    const YAML::Node frames = r_.sequence(n["frames"], k + ".frames", true);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const std::string fk = k + ".frames[" + std::to_string(i) + "]";
      r_.expectMap(frames[i], fk, keyNames("optimizer.similarity.frames[]"));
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
    r_.expectMap(n, k, keyNames("optimizer.eks"));
    r_.setEnclosing(n);
    if (r_.has(n, "max_sweeps")) {
      o.eks.max_sweeps = r_.integer(n["max_sweeps"], k + ".max_sweeps");
      if (o.eks.max_sweeps <= 0) r_.fail(n["max_sweeps"], k + ".max_sweeps", "must be positive");
    }
    readNumbers(n, k, {{"initial_damping", &o.eks.initial_damping},
                       {"step_tolerance", &o.eks.step_tolerance},
                       {"relative_decrease_tolerance", &o.eks.relative_decrease_tolerance},
                       {"progress_tolerance", &o.eks.progress_tolerance},
                       {"relinearization_tolerance", &o.eks.relinearization_tolerance}});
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

}  // namespace rhomp::scenario::detail
