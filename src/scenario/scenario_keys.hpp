#pragma once
/// @file
/// The scenario format's key tables: per map of a scenario (or scene) file, every key the reader
/// accepts with its type, range, default, unit and meaning. The reader takes its key lists and the
/// ranges of its plain numbers from these tables, and they generate the key reference of
/// models/scenarios/README.md (keyReference; ctest ScenarioReference.*), so that the reader and
/// its documentation cannot drift.

#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace rhomp::scenario {

struct KeyInfo {
  std::string_view key;
  std::string_view type;   ///< number, integer, bool, string, name(s), file, [x, y, z], map, list
  /// A plain number's "> 0", ">= 0" or "any" (the reader checks these from the table); otherwise
  /// the values admitted, as the reader checks them.
  std::string_view range;
  std::string_view default_value;  ///< "required", or what an absent key means
  std::string_view unit;
  std::string_view meaning;
};

struct KeySection {
  std::string_view path;  ///< e.g. "parameters.rmrc", "mps[]", "mps[].task (type: gaze)"
  std::string_view what;
  std::vector<KeyInfo> keys;
};

/// Every section, in the order of the reference.
const std::vector<KeySection>& keySections();

/// The section at `path`; std::logic_error if there is none (a reader's mistake, not the user's).
const KeySection& keySection(std::string_view path);

/// The keys of the section at `path` (YamlReader::expectMap's list).
std::set<std::string> keyNames(std::string_view path);

/// The key reference in Markdown: a table per section.
std::string keyReference();

}  // namespace rhomp::scenario
