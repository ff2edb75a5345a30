#include "distributed/folder_units.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "distributed/study_folder.hpp"
#include "distributed/unit_text.hpp"

namespace rhomp::validation {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

Json readJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("'" + path + "': not found");
  Json json = Json::parse(in, nullptr, false);
  if (json.is_discarded() || !json.is_object()) throw InputError("'" + path + "': not a JSON object");
  return json;
}

/// study.json's content for `study`.
Json studyJson(const FolderStudy& study) {
  Json identity = Json::parse(study.identity);
  identity["study"] = study.kind;
  return {{"identity", identity},
          {"shard", {{"index", study.shard_index}, {"count", study.shard_count}}},
          {"units", study.unit_folders}};
}

std::string unitFolder(const FolderStudy& study, int unit) {
  return study.single ? study.out : study.out + "/" + study.unit_folders.at(static_cast<std::size_t>(unit));
}

/// Whether `folder` holds unit `unit` complete: its unit.json, naming that unit.
bool unitDone(const std::string& folder, int unit) {
  std::ifstream in(folder + "/unit.json");
  const Json json = Json::parse(in, nullptr, false);
  return json.is_object() && json.contains("unit") && json["unit"].is_number_integer() && json["unit"].get<int>() == unit;
}

/// A complete unit's folder put into place: its unit.json, then <folder>.partial renamed.
void finishUnit(const FolderStudy& study, int unit, int rank) {
  if (study.single) return;
  const std::string folder = unitFolder(study, unit), partial = folder + ".partial";
  std::ofstream file(partial + "/unit.json");
  if (!(file << Json{{"unit", unit}, {"rank", rank}}.dump() << "\n") || !file.flush())
    throw InputError("cannot write '" + partial + "/unit.json'");
  file.close();
  std::error_code ec;
  fs::remove_all(folder, ec);
  if (!ec) fs::rename(partial, folder, ec);
  if (ec) throw InputError("cannot move '" + partial + "' to '" + folder + "': " + ec.message());
}

/// InputError unless every unit folder name is one plain, distinct path component.
void checkUnitFolders(const std::vector<std::string>& names, const std::string& where) {
  std::set<std::string> seen;
  for (const std::string& name : names) {
    if (!isUnitFolderName(name))
      throw InputError(where + ": '" + name + "' cannot name a unit's folder (one path component, not . or .., no file of the study)");
    if (!seen.insert(name).second) throw InputError(where + ": two units share the folder '" + name + "'");
  }
}

}  // namespace

bool isUnitFolderName(const std::string& name) {
  static const std::set<std::string> study_files = {"study.json", "claims.json", "claims.md", "summary.json", "summary.md"};
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos && name.find('\\') == std::string::npos &&
         !study_files.count(name) && name.size() < 200;
}

std::string packFolder(const std::string& folder) {
  std::vector<std::string> files;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file()) files.push_back(fs::relative(it->path(), folder).string());
  if (ec) throw InputError("cannot list '" + folder + "': " + ec.message());
  std::sort(files.begin(), files.end());
  UnitTextWriter text;
  text(static_cast<long>(files.size()));
  for (const std::string& file : files) {
    std::ifstream in(folder + "/" + file, std::ios::binary);
    if (!in) throw InputError("cannot read '" + folder + "/" + file + "'");
    text(file)(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()));
  }
  return text.text();
}

void unpackFolder(const std::string& text, const std::string& folder) {
  UnitTextReader reader(text);
  long count = 0;
  reader(count);
  for (long i = 0; i < count; ++i) {
    std::string file, bytes;
    reader(file)(bytes);
    const fs::path relative(file);
    if (relative.is_absolute() || std::find(relative.begin(), relative.end(), "..") != relative.end())
      throw InputError("a folder unit's file '" + file + "' lies outside its folder");
    const fs::path path = fs::path(folder) / relative;
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (ec || !(out << bytes) || !out.flush()) throw InputError("cannot write '" + path.string() + "'");
  }
}

std::vector<int> openFolderStudy(const FolderStudy& study, std::ostream& progress) {
  std::vector<int> todo;
  const int units = static_cast<int>(study.unit_folders.size());
  for (int i = study.shard_index; i < units; i += study.shard_count) todo.push_back(i);
  if (!study.single) checkUnitFolders(study.unit_folders, study.kind);
  if (!studyWorld().root() || study.single) return todo;
  std::error_code ec;
  fs::create_directories(study.out, ec);
  if (ec) throw InputError("--out: cannot create '" + study.out + "': " + ec.message());
  const Json wanted = studyJson(study);
  if (study.resume) {
    if (!fs::exists(study.out + "/study.json"))
      throw InputError("--resume " + study.out + ": no study.json there (a study of one " + study.kind +
                       " unit writes its files in place and has nothing to resume: run it again)");
    const Json stored = readJson(study.out + "/study.json");
    if (stored != wanted)
      throw InputError("--resume " + study.out + ": its study.json is of another study or shard (" + stored.dump() +
                       "), not of these options (" + wanted.dump() + ")");
  }
  // A unit folder of another shard or run is stale here; this shard's are kept when resuming.
  std::vector<int> left;
  for (int i = 0; i < units; ++i) {
    const std::string folder = unitFolder(study, i);
    fs::remove_all(folder + ".partial");
    const bool mine = i % study.shard_count == study.shard_index;
    if (mine && study.resume && unitDone(folder, i)) continue;
    fs::remove_all(folder);
    if (mine) left.push_back(i);
  }
  if (study.resume)
    progress << study.kind << ": resuming " << study.out << " with " << todo.size() - left.size() << " unit(s) done\n";
  else
    writeFileAtomically(study.out + "/study.json", wanted.dump(2) + "\n");
  return left;
}

WorkDistribution runFolderUnits(const StudyWorld& world, const FolderStudy& study, const std::vector<int>& todo,
                                const std::function<void(int, const std::string&)>& solveInto, const std::function<void(int, int)>& done) {
  auto target = [&](int unit) { return study.single ? study.out : unitFolder(study, unit) + ".partial"; };
  if (world.ranks == 1)
    return runWorkUnits(
        world, todo,
        [&](int unit) {
          solveInto(unit, target(unit));
          return std::string();
        },
        [&](int unit, int rank, const std::string&) {
          finishUnit(study, unit, rank);
          done(unit, rank);
        });
  return runWorkUnits(
      world, todo,
      [&](int unit) {
        const fs::path scratch = fs::temp_directory_path() /
                                 ("rhomp-" + std::to_string(::getpid()) + "-rank-" + std::to_string(world.rank) + "-unit-" + std::to_string(unit));
        fs::remove_all(scratch);
        struct RemoveOnExit {
          fs::path path;
          ~RemoveOnExit() {
            std::error_code ignored;
            fs::remove_all(path, ignored);
          }
        } scratch_folder{scratch};
        solveInto(unit, scratch.string());
        return packFolder(scratch.string());
      },
      [&](int unit, int rank, const std::string& text) {
        unpackFolder(text, target(unit));
        finishUnit(study, unit, rank);
        done(unit, rank);
      });
}

FolderStudyReport runFolderStudy(const FolderStudy& study, const std::function<void(int, const std::string&)>& solveInto,
                                 const std::string& single_json,
                                 const std::function<std::string(const FolderStudy&, const WorkDistribution*, int)>& overview,
                                 std::ostream& progress) {
  const StudyWorld& world = studyWorld();
  FolderStudyReport report;
  report.out = study.out;
  report.root = world.root();
  report.units = static_cast<int>(study.unit_folders.size());
  const std::vector<int> todo = openFolderStudy(study, progress);
  const WorkDistribution distribution = runFolderUnits(world, study, todo, solveInto, [&](int unit, int rank) {
    if (world.ranks > 1) progress << study.kind << ": " << study.unit_folders[static_cast<std::size_t>(unit)] << " done (rank " << rank << ")\n";
  });
  if (!world.root()) return report;
  if (study.single) {
    std::ifstream in(study.out + "/" + single_json);
    report.json.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    while (!report.json.empty() && report.json.back() == '\n') report.json.pop_back();
    if (!in || report.json.empty()) throw std::runtime_error(study.kind + ": '" + study.out + "/" + single_json + "' was not written");
  } else if (study.shard_count > 1) {  // the overview needs every unit: rhomp validate merge
    report.complete = false;
  } else {
    report.json = overview(study, &distribution, world.ranks);
  }
  return report;
}

int folderUnitRank(const std::string& folder) {
  std::ifstream in(folder + "/unit.json");
  const Json unit = Json::parse(in, nullptr, false);
  return unit.is_object() && unit.contains("rank") && unit["rank"].is_number_integer() ? unit["rank"].get<int>() : -1;
}

FolderStudy mergeFolderStudies(const std::vector<std::string>& folders, const std::string& out, const std::string& kind) {
  if (folders.empty()) throw InputError("validate merge: name the shard folders to merge");
  FolderStudy merged;
  merged.kind = kind;
  merged.out = out;
  Json identity, units;
  std::map<int, std::string> found;  // unit -> the shard folder it came from
  std::vector<std::pair<std::string, std::pair<int, int>>> shards;  // folder, (K, N)
  for (const std::string& folder : folders) {
    const Json study = readJson(folder + "/study.json");
    const auto integer = [&](const char* key) {
      const Json& shard = study["shard"];
      if (!shard.contains(key) || !shard[key].is_number_integer())
        throw InputError("validate merge: '" + folder + "/study.json': shard." + key + " is not an integer");
      return shard[key].get<int>();
    };
    if (!study.contains("identity") || !study["identity"].is_object() || study["identity"].value("study", "") != kind ||
        !study.contains("shard") || !study["shard"].is_object() || !study.contains("units") || !study["units"].is_array())
      throw InputError("validate merge: '" + folder + "/study.json' is not of a " + kind + " study");
    const int index = integer("index"), count = integer("count");
    if (count < 1 || index < 0 || index >= count)
      throw InputError("validate merge: '" + folder + "/study.json': shard " + std::to_string(index) + "/" + std::to_string(count));
    shards.push_back({folder, {index, count}});
    if (identity.is_null()) {
      identity = study["identity"];
      units = study["units"];
      for (const Json& unit : units)
        if (!unit.is_string()) throw InputError("validate merge: '" + folder + "/study.json': a unit's folder is not a string");
      checkUnitFolders(units.get<std::vector<std::string>>(), "validate merge: '" + folder + "/study.json'");
    } else if (study["identity"] != identity || study["units"] != units) {
      throw InputError("validate merge: '" + folder + "' is of another study than '" + folders.front() + "' (study.json: " +
                       study["identity"].dump() + " against " + identity.dump() + ")");
    }
    for (int i = index; i < static_cast<int>(units.size()); i += count)  // only this shard's units count
      if (unitDone(folder + "/" + units[static_cast<std::size_t>(i)].get<std::string>(), i)) {
        if (found.count(i))
          throw InputError("validate merge: unit " + std::to_string(i) + " (" + units[static_cast<std::size_t>(i)].get<std::string>() +
                           ") is in both '" + found[i] + "' and '" + folder + "'");
        found[i] = folder;
      }
  }
  std::string missing;
  for (std::size_t i = 0; i < units.size(); ++i) {
    if (found.count(static_cast<int>(i))) continue;
    std::string where = "no folder of its shard";
    for (const auto& [folder, shard] : shards)
      if (static_cast<int>(i) % shard.second == shard.first)
        where = "shard " + std::to_string(shard.first) + "/" + std::to_string(shard.second) + ": rerun it with --resume " + folder;
    missing += (missing.empty() ? "" : "; ") + units[i].get<std::string>() + " (" + where + ")";
  }
  if (!missing.empty()) throw InputError("validate merge: units missing: " + missing);
  merged.unit_folders = units.get<std::vector<std::string>>();
  identity.erase("study");
  merged.identity = identity.dump();
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError("--out: cannot create '" + out + "': " + ec.message());
  for (const auto& [unit, folder] : found) {
    const std::string target = out + "/" + merged.unit_folders[static_cast<std::size_t>(unit)];
    if (fs::equivalent(folder + "/" + merged.unit_folders[static_cast<std::size_t>(unit)], target, ec)) continue;
    fs::remove_all(target, ec);
    fs::copy(folder + "/" + merged.unit_folders[static_cast<std::size_t>(unit)], target, fs::copy_options::recursive, ec);
    if (ec) throw InputError("validate merge: cannot copy '" + folder + "/" + merged.unit_folders[static_cast<std::size_t>(unit)] +
                             "' to '" + target + "': " + ec.message());
  }
  writeFileAtomically(out + "/study.json", studyJson(merged).dump(2) + "\n");
  return merged;
}

}  // namespace rhomp::validation
