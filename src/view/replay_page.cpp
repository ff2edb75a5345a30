#include "view/replay_page.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/data_directory.hpp"
#include "common/input_error.hpp"
#include "common/stopwatch.hpp"
#include "robot/collision_model.hpp"
#include "robot/robot_model.hpp"
#include "scenario/scenario.hpp"


namespace rhomp::view {
namespace {

using Json = nlohmann::json;
constexpr double kMaxFramesPerSecond = 25.0;

std::string readFile(const std::string& path, const std::string& hint) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read" + hint);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

double round4(double x) { return std::isfinite(x) ? std::round(x * 1e4) / 1e4 : 0.0; }

void appendPose(Json& out, const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond r(pose.linear());
  for (const double v : {pose.translation().x(), pose.translation().y(), pose.translation().z(), r.w(), r.x(), r.y(), r.z()})
    out.push_back(round4(v));
}

Json shapeJson(const robot::CollisionShape& s) {
  Json part;
  part["name"] = s.name;
  Eigen::Isometry3d origin = s.origin;
  switch (s.shape.kind) {
    case robot::Shape::Kind::Sphere: part["kind"] = "sphere"; part["radius"] = s.shape.radius; break;
    case robot::Shape::Kind::Box:
      part["kind"] = "box";
      part["size"] = {s.shape.box_size.x(), s.shape.box_size.y(), s.shape.box_size.z()};
      break;
    case robot::Shape::Kind::Cylinder:
    case robot::Shape::Kind::Capsule:
      part["kind"] = s.shape.kind == robot::Shape::Kind::Cylinder ? "cylinder" : "capsule";
      part["radius"] = s.shape.radius;
      part["length"] = s.shape.length;
      break;
    case robot::Shape::Kind::Mesh: {  // the triangles collision uses (the hull or the mesh), 0.1 mm
      part["kind"] = "mesh";
      part["vertices"] = Json::array();
      part["triangles"] = Json::array();
      for (const Eigen::Vector3d& v : s.triangles->vertices)
        for (int i = 0; i < 3; ++i) part["vertices"].push_back(round4(v[i]));
      for (const Eigen::Vector3i& t : s.triangles->triangles)
        for (int i = 0; i < 3; ++i) part["triangles"].push_back(t[i]);
      break;
    }
  }
  part["origin"] = Json::array();
  appendPose(part["origin"], origin);
  return part;
}

/// run.csv: header and the rows, kept as text until a column is asked for.
struct Csv {
  std::vector<std::string> header;
  std::unordered_map<std::string, int> column;
  std::vector<std::vector<std::string_view>> rows;
  std::string text;

  int find(const std::string& name) const {
    const auto it = column.find(name);
    return it == column.end() ? -1 : it->second;
  }
};

void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

Csv readCsv(const std::string& path) {
  Csv csv;
  csv.text = readFile(path, "");
  std::string_view all(csv.text);
  std::vector<std::string_view> fields;
  bool first = true;
  while (!all.empty()) {
    std::size_t end = all.find('\n');
    std::string_view line = all.substr(0, end);
    all.remove_prefix(end == std::string_view::npos ? all.size() : end + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) continue;
    split(line, fields);
    if (first) {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        csv.header.emplace_back(fields[i]);
        csv.column[csv.header.back()] = static_cast<int>(i);
      }
      first = false;
    } else {
      if (fields.size() != csv.header.size())
        throw InputError(path + ": row " + std::to_string(csv.rows.size() + 2) + " has " + std::to_string(fields.size()) +
                         " fields, the header " + std::to_string(csv.header.size()));
      csv.rows.push_back(fields);
    }
  }
  if (csv.header.empty() || csv.find("t") < 0) throw InputError(path + ": no header with a column t");
  return csv;
}

double number(std::string_view field) {
  if (field.empty()) return std::nan("");
  const std::string s(field);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end == s.c_str() ? std::nan("") : v;
}

ReplayPageInfo write(const std::string& run_dir, const scenario::Scenario* given) {
  const auto start = std::chrono::steady_clock::now();
  const std::string summary_path = run_dir + "/summary.json";
  const std::string csv_path = run_dir + "/run.csv";
  if (!std::filesystem::exists(csv_path)) throw InputError(csv_path + ": no such file (not a run folder of rhomp run)");
  if (!std::filesystem::exists(summary_path))
    throw InputError(summary_path + ": no such file (not a run folder of rhomp run)");
  Json summary;
  try {
    summary = Json::parse(readFile(summary_path, ""));
  } catch (const Json::exception& error) {
    throw InputError(summary_path + ": not JSON: " + error.what());
  }
  std::unique_ptr<scenario::Scenario> loaded;
  if (!given) {
    if (!summary.contains("scenario_file") || !summary["scenario_file"].is_string())
      throw InputError(summary_path + ": no scenario_file");
    loaded = std::make_unique<scenario::Scenario>(scenario::loadScenario(summary["scenario_file"].get<std::string>()));
    given = loaded.get();
  }
  const scenario::Scenario& sc = *given;
  const robot::RobotModel& robot = *sc.robot;
  const robot::CollisionModel& collision = *sc.collision;
  const Csv csv = readCsv(csv_path);

  ReplayPageInfo info;
  info.path = run_dir + "/view.html";
  info.steps = static_cast<int>(csv.rows.size());

  // Geometry: the robot's links with shapes, their parts; the objects and theirs.
  Json data;
  data["scenario"] = sc.name;
  data["mode"] = summary.value("mode", std::string());
  data["plant"] = summary.value("plant", std::string());
  data["dt"] = sc.dt;
  std::vector<int> links;  // robot link indices drawn
  std::map<int, int> link_slot;
  Json robot_parts = Json::array();
  Json objects = Json::array();
  for (std::size_t o = 0; o < collision.environment().size(); ++o)
    objects.push_back({{"name", collision.environment()[o].name}, {"parts", Json::array()}});
  for (const robot::CollisionShape& shape : collision.shapes()) {
    Json part = shapeJson(shape);
    if (shape.link >= 0) {
      if (!link_slot.count(shape.link)) {
        link_slot[shape.link] = static_cast<int>(links.size());
        links.push_back(shape.link);
      }
      part["link"] = link_slot[shape.link];
      robot_parts.push_back(part);
    } else if (shape.object >= 0) {
      objects[shape.object]["parts"].push_back(part);
    }
  }
  Json link_names = Json::array();
  for (const int l : links) link_names.push_back(robot.description().links[l].name);
  data["robot"] = {{"name", robot.description().name}, {"links", link_names}, {"parts", robot_parts}};
  data["objects"] = objects;
  info.robot_parts = static_cast<int>(robot_parts.size());
  info.objects = static_cast<int>(objects.size());

  // Columns.
  const auto columns = [&](const std::string& prefix, bool required) {
    std::vector<int> out;
    for (const std::string& joint : robot.jointNames()) {
      const int c = csv.find(prefix + joint);
      if (c < 0) {
        if (required) throw InputError(csv_path + ": no column " + prefix + joint + " for the robot of " + sc.file);
        return std::vector<int>();
      }
      out.push_back(c);
    }
    return out;
  };
  const std::vector<int> q_col = columns("q_", true);
  const std::vector<int> prior_col = columns("prior_q_", false);
  info.has_prior = !prior_col.empty();
  std::vector<std::vector<int>> object_col(collision.environment().size());
  for (std::size_t o = 0; o < object_col.size(); ++o)
    for (const char* field : {"_x", "_y", "_z", "_qw", "_qx", "_qy", "_qz"}) {
      const int c = csv.find(collision.environment()[o].name + field);
      if (c < 0) {
        object_col[o].clear();
        break;
      }
      object_col[o].push_back(c);
    }
  const int t_col = csv.find("t"), risk_col = csv.find("risk"), reaction_col = csv.find("active_reaction");
  std::vector<std::pair<std::string, int>> skill_col;
  for (std::size_t c = 0; c < csv.header.size(); ++c)
    if (csv.header[c].rfind("a_skill_", 0) == 0) skill_col.emplace_back(csv.header[c].substr(8), static_cast<int>(c));

  // Frames: every stride-th row, at most ~25 per second of run time.
  const int stride = std::max(1, static_cast<int>(std::ceil(1.0 / (kMaxFramesPerSecond * sc.dt) - 1e-9)));
  robot::KinematicsData kin = robot.createData();
  Eigen::VectorXd q(robot.dof());
  Json t = Json::array(), executed = Json::array(), prior = Json::array(), object_poses = Json::array();
  Json risk = Json::array(), reaction = Json::array();
  std::vector<Json> skills(skill_col.size(), Json::array());
  std::vector<std::string> reaction_names{"none"};
  const auto poses = [&](const std::vector<int>& col, const std::vector<std::string_view>& row) {
    for (int i = 0; i < robot.dof(); ++i) {
      q[i] = number(row[col[i]]);
      if (!std::isfinite(q[i])) return Json(nullptr);
    }
    robot.calcKinematics(kin, q);
    Json out = Json::array();
    for (const int l : links) appendPose(out, kin.link_pose[l]);
    return out;
  };
  for (std::size_t r = 0; r < csv.rows.size(); r += stride) {
    const auto& row = csv.rows[r];
    t.push_back(round4(number(row[t_col])));
    executed.push_back(poses(q_col, row));
    if (info.has_prior) prior.push_back(poses(prior_col, row));
    Json obj = Json::array();
    for (std::size_t o = 0; o < object_col.size(); ++o) {
      if (object_col[o].empty()) {
        appendPose(obj, collision.environment()[o].pose);
      } else {
        for (const int c : object_col[o]) obj.push_back(round4(number(row[c])));
      }
    }
    object_poses.push_back(obj);
    risk.push_back(risk_col >= 0 ? round4(number(row[risk_col])) : 0.0);
    for (std::size_t s = 0; s < skill_col.size(); ++s) skills[s].push_back(round4(number(row[skill_col[s].second])));
    const std::string name = reaction_col >= 0 ? std::string(row[reaction_col]) : "none";
    std::size_t index = 0;
    while (index < reaction_names.size() && reaction_names[index] != name) ++index;
    if (index == reaction_names.size()) reaction_names.push_back(name);
    reaction.push_back(index);
  }
  info.frames = static_cast<int>(t.size());
  data["frames"] = {{"t", t}, {"executed", executed}, {"prior", info.has_prior ? prior : Json(nullptr)}, {"objects", object_poses}};
  Json skill_series = Json::array();
  for (std::size_t s = 0; s < skill_col.size(); ++s) skill_series.push_back({{"name", skill_col[s].first}, {"a", skills[s]}});
  data["timeline"] = {{"risk", risk}, {"skills", skill_series}, {"reaction", reaction}, {"reactions", reaction_names}};

  // The page: the template with the stylesheet, three.js, the data and the page's code.
  const std::string web = dataPath("web");
  std::string page = readFile(web + "/replay.html", " (the replay page's template)");
  const std::string three = readFile(dataPath("three.min.js"), ": three.js not found there: run scripts/build.sh (it installs three with npm ci)");
  std::string json = data.dump();
  for (std::size_t p = json.find("</"); p != std::string::npos; p = json.find("</", p + 2)) json.replace(p, 2, "<\\/");
  const std::string title = sc.name + " (" + data["mode"].get<std::string>() + ")";
  const std::vector<std::pair<std::string, std::string>> parts{
      {"@RHOMP_TITLE@", title},
      {"/*@RHOMP_CSS@*/", readFile(web + "/replay.css", " (the replay page's stylesheet)")},
      {"/*@RHOMP_THREE@*/", three},
      {"@RHOMP_DATA@", json},
      {"/*@RHOMP_JS@*/", readFile(web + "/replay.js", " (the replay page's code)")}};
  std::string out;
  out.reserve(page.size() + three.size() + json.size() + 65536);
  std::size_t pos = 0;
  for (const auto& [marker, content] : parts) {
    const std::size_t at = page.find(marker, pos);
    if (at == std::string::npos) throw InputError(web + "/replay.html: no marker " + marker);
    out.append(page, pos, at - pos);
    out.append(content);
    pos = at + marker.size();
  }
  out.append(page, pos, std::string::npos);
  const std::string tmp = info.path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary);
    if (!file) throw InputError(tmp + ": cannot write");
    file << out;
    if (!file) throw InputError(tmp + ": cannot write");
  }
  std::filesystem::rename(tmp, info.path);
  info.seconds = secondsSince(start);
  return info;
}

}  // namespace

ReplayPageInfo writeReplayPage(const std::string& run_dir) { return write(run_dir, nullptr); }

ReplayPageInfo writeReplayPage(const std::string& run_dir, const scenario::Scenario& scenario) {
  return write(run_dir, &scenario);
}

bool writeReplayPageOrWarn(const std::string& run_dir, const scenario::Scenario& scenario) noexcept {
  try {
    write(run_dir, &scenario);
    return true;
  } catch (const std::exception& error) {
    std::cerr << "warning: " << run_dir << "/view.html not written: " << error.what() << "\n";
  } catch (...) {
    std::cerr << "warning: " << run_dir << "/view.html not written\n";
  }
  return false;
}

}  // namespace rhomp::view
