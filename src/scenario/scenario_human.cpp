/// @file
/// The scenario reader: the scripted human hand (waypoints or a CSV of samples, noise, dropouts).

#include "scenario/scenario_builder.hpp"

namespace rhomp::scenario::detail {

void Builder::readHand(const YAML::Node& node) {
  const std::string key = "human_hand";
  r_.expectMap(node, key, keyNames("human_hand"));
  r_.setEnclosing(node);
  HandDisturbance& hand = s_.hand;
  hand.present = true;
  const std::string name = r_.has(node, "name") ? r_.string(node["name"], key + ".name") : std::string("human_hand");
  readNumbers(node, key, {{"radius", &hand.radius}, {"noise", &hand.noise}});
  if (r_.has(node, "seed")) hand.seed = static_cast<unsigned>(r_.integer(node["seed"], key + ".seed"));
  if (r_.has(node, "waypoints") == r_.has(node, "csv"))
    r_.fail(node, key, "give either waypoints or csv (a file of t,x,y,z rows)");
  if (r_.has(node, "waypoints")) {
    const YAML::Node waypoints = r_.sequence(node["waypoints"], key + ".waypoints");
    for (std::size_t i = 0; i < waypoints.size(); ++i) {
      const std::string item = key + ".waypoints[" + std::to_string(i) + "]";
      r_.expectMap(waypoints[i], item, keyNames("human_hand.waypoints[]"));
      r_.setEnclosing(waypoints[i]);
      hand.times.push_back(r_.nonNegative(waypoints[i]["t"], item + ".t"));
      hand.positions.push_back(r_.vector3(waypoints[i]["position"], item + ".position"));
      if (i > 0 && !(hand.times[i] > hand.times[i - 1])) r_.fail(waypoints[i]["t"], item + ".t", "times must increase");
    }
  } else {
    withKey(node["csv"], key + ".csv", [&] { readHandCsv(r_.relativePath(r_.string(node["csv"], key + ".csv"))); });
  }
  if (hand.times.empty()) r_.fail(node, key, "the hand needs at least one waypoint or sample");
  const YAML::Node dropouts = r_.sequence(node["dropouts"], key + ".dropouts", true);
  for (std::size_t i = 0; i < dropouts.size(); ++i) {
    const std::string item = key + ".dropouts[" + std::to_string(i) + "]";
    if (!dropouts[i].IsSequence() || dropouts[i].size() != 2) r_.fail(dropouts[i], item, "expected [start, end] in seconds");
    const double a = r_.nonNegative(dropouts[i][0], item + "[0]"), b = r_.nonNegative(dropouts[i][1], item + "[1]");
    if (!(b > a)) r_.fail(dropouts[i], item, "the end must come after the start");
    hand.dropouts.emplace_back(a, b);
  }
  if (r_.has(node, "risk_objects"))
    for (const std::string& object : r_.strings(node["risk_objects"], key + ".risk_objects")) {
      const int index = objectIndex(object);
      if (index < 0) r_.fail(node["risk_objects"], key + ".risk_objects", "unknown object '" + object + "'");
      hand.risk_objects.push_back(index);
    }
  s_.hand_object = static_cast<int>(objects_.size());
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.translation() = hand.positions.front().allFinite() ? hand.positions.front() : Eigen::Vector3d(10, 0, 0);
  objects_.push_back({name, robot::Shape::sphere(hand.radius), start});
}

void Builder::readHandCsv(const std::string& path) {
  checkInputFileSize(path, "human-hand CSV");
  std::ifstream stream(path);
  if (!stream) throw InputError(path + ": cannot read the human-hand CSV");
  std::string line;
  int number = 0;
  while (std::getline(stream, line)) {
    ++number;
    if (line.empty() || line[0] == '#' || std::isalpha(static_cast<unsigned char>(line[0]))) continue;  // header
    std::stringstream fields(line);
    std::vector<double> values;
    for (std::string field; std::getline(fields, field, ',');) {
      try {
        values.push_back(field.empty() || field == "nan" || field == "NaN" ? std::numeric_limits<double>::quiet_NaN()
                                                                            : std::stod(field));
      } catch (const std::exception&) {
        throw InputError(path + ":" + std::to_string(number) + ": '" + field + "' is not a number");
      }
    }
    if (values.size() != 4 || !std::isfinite(values[0]))
      throw InputError(path + ":" + std::to_string(number) + ": expected t,x,y,z");
    if (!s_.hand.times.empty() && !(values[0] > s_.hand.times.back()))
      throw InputError(path + ":" + std::to_string(number) + ": times must increase");
    s_.hand.times.push_back(values[0]);
    s_.hand.positions.emplace_back(values[1], values[2], values[3]);
  }
  s_.hand.samples_are_tracked = true;
}

}  // namespace rhomp::scenario::detail
