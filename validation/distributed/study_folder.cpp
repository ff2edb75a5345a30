#include "distributed/study_folder.hpp"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"

namespace rhomp::validation {

std::string fileHash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "'");
  std::uint64_t hash = 1469598103934665603ULL;
  for (char c; in.get(c);) hash = (hash ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  std::ostringstream text;
  text << std::hex << std::setw(16) << std::setfill('0') << hash;
  return text.str();
}

void writeFileAtomically(const std::string& path, const std::string& text) {
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary);
    out << text;
    if (!out) throw InputError("cannot write '" + partial + "'");
  }
  std::filesystem::rename(partial, path);
}

std::string studyKind(const std::string& folder) {
  const std::string path = folder + "/study.json";
  std::ifstream in(path);
  if (!in) throw InputError("'" + path + "': not found (is '" + folder + "' the folder of a study?)");
  try {
    const nlohmann::json study = nlohmann::json::parse(in);
    if (study.is_object() && study.contains("identity") && study["identity"].is_object() && study["identity"].contains("study") &&
        study["identity"]["study"].is_string())
      return study["identity"]["study"].get<std::string>();
  } catch (const nlohmann::json::exception& error) {
    throw InputError("'" + path + "': not JSON (" + std::string(error.what()) + ")");
  }
  throw InputError("'" + path + "': not the study.json of a study (no identity.study)");
}

}  // namespace rhomp::validation
