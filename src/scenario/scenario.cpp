#include "scenario/scenario.hpp"

#include <cctype>
#include <stdexcept>

#include "scenario/scenario_builder.hpp"

namespace rhomp::scenario {

Eigen::Vector3d HandDisturbance::positionAt(double t) const {
  if (times.empty()) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (t <= times.front()) return positions.front();
  if (t >= times.back()) return positions.back();
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin());
  const double s = (t - times[i - 1]) / (times[i] - times[i - 1]);
  return (1.0 - s) * positions[i - 1] + s * positions[i];
}

Eigen::Vector3d HandDisturbance::sampleAt(double t) const {
  const auto after = std::upper_bound(times.begin(), times.end(), t + 1e-12);
  if (after == times.begin()) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  return positions[static_cast<std::size_t>(after - times.begin()) - 1];
}

bool HandDisturbance::inDropout(double t) const {
  return std::any_of(dropouts.begin(), dropouts.end(), [t](const auto& d) { return t >= d.first && t < d.second; });
}

namespace detail {

void Builder::build() {
  s_.warnings = r_.warnings();
  const YAML::Node& root = r_.root();
  r_.expectMap(root, "", keyNames("(top level)"));
  s_.name = r_.has(root, "name") ? r_.string(root["name"], "name") : std::string("scenario");
  // results/<name>: a name must not lead out of results/ (a/b is a subfolder of it).
  bool leaves_results = s_.name.empty() || s_.name.front() == '/';
  for (std::size_t start = 0; start <= s_.name.size() && !leaves_results;) {
    const std::size_t end = std::min(s_.name.find('/', start), s_.name.size());
    const std::string part = s_.name.substr(start, end - start);
    leaves_results = part == ".." || (part == "." && s_.name.size() == 1);
    start = end + 1;
  }
  if (leaves_results) r_.fail(root["name"], "name", "must name a folder under results/ (not empty, not absolute, no ..)");
  readRobot(root["robot"]);
  readObjects(root);
  readParameters(root["parameters"]);
  readCollision(root["collision"], root["graspables"]);
  readMotion(root);
  resolveAttachments();
  readTargetAndReactions(root);
  readOptimizer(root);
  s_.rmrc = std::make_unique<control::Rmrc>(*s_.robot, *s_.collision, rmrc_, collision_cost_, joint_limits_);
  s_.simulator = std::make_unique<predict::KinematicSimulator>(*s_.robot, *s_.collision, *s_.motion, *s_.rmrc,
                                                               s_.integrator, graspables_, s_.dt);
  if (s_.hand.present && s_.hand_object >= 0) {  // predictions compute eq. 12 from their world
    const risk::HandRiskParams hand = handRiskParams(s_);
    s_.simulator->setWorldRisk({s_.hand_object, hand.protected_objects, hand.risk, hand.horizon_steps});
  }
  const std::string unstable = motion::explicitStabilityWarning(*s_.motion, s_.integrator, s_.dt);
  if (!unstable.empty()) s_.warnings.push_back(r_.file() + ": " + unstable);
}

void Builder::readNumbers(const YAML::Node& n, const std::string& k, std::initializer_list<NumberField> fields) {
  // The section's table: the key path without list indexes (replace_mps[] are MPs).
  std::string path;
  for (std::size_t i = 0; i < k.size(); ++i) {
    path += k[i];
    if (k[i] == '[')
      while (i + 1 < k.size() && std::isdigit(static_cast<unsigned char>(k[i + 1]))) ++i;
  }
  if (path.rfind("replace_mps[]", 0) == 0) path.replace(0, 13, "mps[]");
  const KeySection& section = keySection(path.empty() ? "(top level)" : path);
  for (const NumberField& f : fields) {
    const auto info = std::find_if(section.keys.begin(), section.keys.end(), [&](const KeyInfo& i) { return i.key == f.name; });
    if (info == section.keys.end() || info->type != "number")
      throw std::logic_error("scenario keys: '" + path + "." + f.name + "' is not a number of its table");
    if (!r_.has(n, f.name)) continue;
    const YAML::Node v = n[f.name];
    const std::string where = k + "." + f.name;
    if (info->range.rfind(">= 0", 0) == 0)
      *f.value = r_.nonNegative(v, where);
    else if (info->range.rfind("> 0", 0) == 0)
      *f.value = r_.positive(v, where);
    else if (info->range.rfind("any", 0) == 0)
      *f.value = r_.number(v, where);
    else
      throw std::logic_error("scenario keys: '" + path + "." + f.name + "' has the range '" + std::string(info->range) +
                             "', not > 0, >= 0 or any");
  }
}

}  // namespace detail

Scenario loadScenario(const std::string& path, const LoadOptions& options) {
  YamlReader reader(path);
  Scenario scenario;
  scenario.file = path;
  detail::Builder(reader, options, scenario).build();
  return scenario;
}

horizon::HorizonConfig horizonConfig(const Scenario& scenario) {
  horizon::HorizonConfig config;
  config.simulator = scenario.simulator.get();
  config.collision = scenario.rmrc->collisionParams();
  config.optimizer = scenario.optimizer;
  config.receding_horizon = scenario.receding_horizon;
  config.horizon_steps = scenario.horizon_steps;
  config.block_steps = scenario.block_steps;
  config.dt = scenario.dt;
  config.source = scenario.file;
  return config;
}

std::unique_ptr<optimize::HorizonProblem> makeHorizonProblem(const Scenario& scenario, bool hard) {
  return horizon::makeHorizonProblem(horizonConfig(scenario), hard);
}

std::unique_ptr<optimize::HorizonProblem> makeHorizonProblem(const Scenario& scenario, const predict::Prediction& prior, bool hard) {
  std::unique_ptr<optimize::HorizonProblem> problem = makeHorizonProblem(scenario, hard);
  problem->setPrior(prior);
  return problem;
}

}  // namespace rhomp::scenario
