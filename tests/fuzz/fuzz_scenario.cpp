/// Fuzz target: bytes -> scenario file (includes and relative paths reach models/) -> Scenario,
/// every model built and every value checked. Loaded, or refused with one InputError.

#include <cstddef>
#include <cstdint>

#include "common/input_error.hpp"
#include "scenario/scenario.hpp"
#include "fuzz_input_directory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const rhomp::fuzz::InputDirectory directory;
  const std::string path = directory.write("fuzz-input.yaml", data, size);
  try {
    (void)rhomp::scenario::loadScenario(path);
  } catch (const rhomp::InputError&) {
  }
  return 0;
}
