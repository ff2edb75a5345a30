/// @file
/// The scenario reader: section `parameters` (timing, integrator, RMRC, joint limits, neurons, risk, tracker, disturbance, receding horizon, plant).

#include "scenario/scenario_builder.hpp"

namespace rhomp::scenario::detail {

void Builder::readParameters(const YAML::Node& node) {
  if (!r_.has(r_.root(), "parameters")) return;
  const std::string key = "parameters";
  r_.expectMap(node, key, keyNames("parameters"));
  r_.setEnclosing(node);
  readNumbers(node, key, {{"dt", &s_.dt}, {"duration", &s_.duration}});
  if (s_.duration < s_.dt)
    r_.fail(node, key + ".duration",
            "shorter than one control step (dt = " + std::to_string(s_.dt) + " s): the run would be empty");
  constexpr double kMaxSteps = 1e7;
  if (s_.duration / s_.dt > kMaxSteps)
    r_.fail(node, key + ".duration", "more than 1e7 control steps of dt (duration / dt = " + std::to_string(s_.duration / s_.dt) + ")");
  if (r_.has(node, "block_steps")) s_.block_steps = r_.integer(node["block_steps"], key + ".block_steps");
  if (r_.has(node, "horizon_steps")) s_.horizon_steps = r_.integer(node["horizon_steps"], key + ".horizon_steps");
  if (s_.block_steps <= 0 || s_.horizon_steps < s_.block_steps)
    r_.fail(node, key, "block_steps must be positive and at most horizon_steps");
  if (r_.has(node, "integrator")) {
    const YAML::Node n = node["integrator"];
    const std::string k = key + ".integrator";
    r_.expectMap(n, k, keyNames("parameters.integrator"));
    r_.setEnclosing(n);
    if (r_.has(n, "method")) {
      try {
        s_.integrator.method = ode::parseMethod(r_.string(n["method"], k + ".method"));
      } catch (const std::invalid_argument& error) {
        r_.fail(n["method"], k + ".method", error.what());
      }
    }
    readNumbers(n, k, {{"relative_tolerance", &s_.integrator.relative_tolerance},
                       {"absolute_tolerance", &s_.integrator.absolute_tolerance},
                       {"step", &s_.integrator.fixed_step}});
    if (r_.has(n, "max_steps")) {
      s_.integrator.max_steps = r_.integer(n["max_steps"], k + ".max_steps");
      if (s_.integrator.max_steps <= 0) r_.fail(n["max_steps"], k + ".max_steps", "must be positive");
    }
    if (r_.has(n, "order")) {
      s_.integrator.order = r_.integer(n["order"], k + ".order");
      const ode::Method method = s_.integrator.method;
      if (method != ode::Method::ArkodeErk && method != ode::Method::ArkodeDirk)
        r_.fail(n["order"], k + ".order", std::string("only ARKODE's methods take an order, not ") + ode::toString(method));
      if (!ode::validOrder(method, s_.integrator.order))
        r_.fail(n["order"], k + ".order", std::string("must be ") + ode::ordersOf(method) + " for " + ode::toString(method));
    }
  }
  if (r_.has(node, "rmrc")) {
    const YAML::Node n = node["rmrc"];
    const std::string k = key + ".rmrc";
    r_.expectMap(n, k, keyNames("parameters.rmrc"));
    r_.setEnclosing(n);
    readNumbers(n, k, {{"lambda", &rmrc_.lambda},
                       {"alpha", &rmrc_.alpha},
                       {"collision_weight", &rmrc_.collision_weight},
                       {"joint_limit_weight", &rmrc_.joint_limit_weight}});
  }
  if (r_.has(node, "neuron")) {
    const YAML::Node n = node["neuron"];
    const std::string k = key + ".neuron";
    r_.expectMap(n, k, keyNames("parameters.neuron"));
    r_.setEnclosing(n);
    readNumbers(n, k, {{"tau", &neuron_.tau},
                       {"kappa", &neuron_.kappa},
                       {"slope", &neuron_.slope},
                       {"h", &neuron_.h},
                       {"w0", &neuron_.w0}});
  }
  if (r_.has(node, "risk")) {
    const YAML::Node n = node["risk"];
    const std::string k = key + ".risk";
    r_.expectMap(n, k, keyNames("parameters.risk"));
    r_.setEnclosing(n);
    readNumbers(n, k, {{"alpha", &s_.risk.alpha}, {"beta", &s_.risk.beta}});
    if (r_.has(n, "horizon")) {
      const double steps = r_.positive(n["horizon"], k + ".horizon") / s_.dt;
      if (steps > 1e5) r_.fail(n["horizon"], k + ".horizon", "longer than 1e5 control steps");
      s_.risk_horizon_steps = std::max(1, static_cast<int>(std::lround(steps)));
    }
  }
  if (r_.has(node, "disturbance")) {
    const YAML::Node n = node["disturbance"];
    const std::string k = key + ".disturbance";
    r_.expectMap(n, k, keyNames("parameters.disturbance"));
    r_.setEnclosing(n);
    risk::DisturbanceParams& d = s_.disturbance;
    readNumbers(n, k, {{"onset_risk", &d.onset_risk},
                       {"release_risk", &d.release_risk},
                       {"release_time", &d.release_time},
                       {"release_speed", &d.release_speed},
                       {"held_risk", &d.held_risk}});
    if (d.held_risk > 1.0) r_.fail(n["held_risk"], k + ".held_risk", "must be in [0, 1]");
    if (d.onset_risk >= 1.0) r_.fail(n, k + ".onset_risk", "must be below 1 (the risk of eq. 12 never exceeds 1)");
    if (d.release_risk > d.onset_risk) r_.fail(n, k + ".release_risk", "must not exceed onset_risk");
  }
  if (r_.has(node, "receding_horizon")) {
    const YAML::Node n = node["receding_horizon"];
    const std::string k = key + ".receding_horizon";
    r_.expectMap(n, k, keyNames("parameters.receding_horizon"));
    r_.setEnclosing(n);
    horizon::RecedingHorizonSettings& h = s_.receding_horizon;
    readNumbers(n, k, {{"modeled_reaction_ms", &h.modeled_reaction_ms}});
    if (r_.has(n, "deadline_margin_steps")) {
      h.deadline_margin_steps = r_.integer(n["deadline_margin_steps"], k + ".deadline_margin_steps");
      if (h.deadline_margin_steps < 0 || h.deadline_margin_steps >= s_.block_steps)
        r_.fail(n["deadline_margin_steps"], k + ".deadline_margin_steps", "must be in [0, block_steps)");
    }
    if (r_.has(n, "resume_steps")) {
      h.resume_steps = r_.integer(n["resume_steps"], k + ".resume_steps");
      if (h.resume_steps < 0 || h.resume_steps > s_.block_steps)
        r_.fail(n["resume_steps"], k + ".resume_steps", "must be in [0, block_steps] (0: block_steps / 4)");
    }
    if (r_.has(n, "join_blend_steps")) {
      h.join_blend_steps = r_.integer(n["join_blend_steps"], k + ".join_blend_steps");
      if (h.join_blend_steps < 0 || h.join_blend_steps > s_.horizon_steps)
        r_.fail(n["join_blend_steps"], k + ".join_blend_steps", "must be in [0, horizon_steps] (0: no blend)");
    }
  }
  if (r_.has(node, "plant")) {
    const YAML::Node n = node["plant"];
    const std::string k = key + ".plant";
    r_.expectMap(n, k, keyNames("parameters.plant"));
    r_.setEnclosing(n);
    plant::PlantSettings& p = s_.plant;
    readNumbers(n, k, {{"servo_rate_hz", &p.servo_rate_hz},
                       {"natural_frequency_hz", &p.natural_frequency_hz},
                       {"damping_ratio", &p.damping_ratio},
                       {"integrator_accuracy", &p.integrator_accuracy}});
    if (r_.has(n, "divergence")) readDivergence(n["divergence"], k + ".divergence", p.divergence);
    try {
      p.validate();
    } catch (const InputError& error) {
      r_.fail(n, k, error.what());
    }
  }
  if (r_.has(node, "tracker")) {
    const YAML::Node n = node["tracker"];
    const std::string k = key + ".tracker";
    r_.expectMap(n, k, keyNames("parameters.tracker"));
    r_.setEnclosing(n);
    readNumbers(n, k, {{"acceleration_noise", &s_.tracker.acceleration_noise},
                       {"measurement_noise", &s_.tracker.measurement_noise},
                       {"initial_velocity_std", &s_.tracker.initial_velocity_std}});
  }
  if (r_.has(node, "joint_limits")) {
    const YAML::Node n = node["joint_limits"];
    const std::string k = key + ".joint_limits";
    r_.expectMap(n, k, keyNames("parameters.joint_limits"));
    r_.setEnclosing(n);
    if (r_.has(n, "shape")) {
      const std::string shape = r_.string(n["shape"], k + ".shape");
      if (shape != "border" && shape != "centered") r_.fail(n["shape"], k + ".shape", "expected border or centered");
      joint_limits_.shape = shape == "border" ? robot::JointLimitCostParams::Shape::Border : robot::JointLimitCostParams::Shape::Centered;
    }
    readNumbers(n, k, {{"margin_fraction", &joint_limits_.margin_fraction},
                       {"weight", &joint_limits_.weight}});
    if (joint_limits_.margin_fraction > 0.5) r_.fail(n["margin_fraction"], k + ".margin_fraction", "must be at most 0.5 (of the joint range)");
  }
}

void Builder::readDivergence(const YAML::Node& d, const std::string& dk, plant::DivergenceLimits& limits) {
  r_.expectMap(d, dk, keyNames("parameters.plant.divergence"));
  r_.setEnclosing(d);
  readNumbers(d, dk, {{"limit_violation", &limits.limit_violation},
                      {"tracking_error", &limits.tracking_error},
                      {"effort_ratio", &limits.effort_ratio}});
  if (r_.has(d, "saturation_warning_steps")) {
    limits.saturation_warning_steps = r_.integer(d["saturation_warning_steps"], dk + ".saturation_warning_steps");
    if (limits.saturation_warning_steps <= 0)
      r_.fail(d["saturation_warning_steps"], dk + ".saturation_warning_steps", "must be a positive number of steps");
  }
}

}  // namespace rhomp::scenario::detail
