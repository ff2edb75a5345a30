/// Fuzz target: bytes -> scene file -> environment objects. Read, or refused with one InputError.

#include <cstddef>
#include <cstdint>

#include "common/input_error.hpp"
#include "scenario/scene_file.hpp"
#include "fuzz_input_directory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const rhomp::fuzz::InputDirectory directory;
  const std::string path = directory.write("fuzz-scene.yaml", data, size);
  try {
    (void)rhomp::scenario::readSceneFile(path);
  } catch (const rhomp::InputError&) {
  }
  return 0;
}
