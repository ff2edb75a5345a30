/// Fuzz target: bytes -> URDF -> robot model -> collision model (the path of `rhomp inspect`).
/// Every input must either load or be refused with one InputError; anything else (a crash, a
/// sanitizer report, another exception, a hang) is a finding.

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/input_error.hpp"
#include "robot/collision_model.hpp"
#include "robot/robot_description.hpp"
#include "robot/robot_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    const rhomp::robot::RobotModel robot(rhomp::robot::readUrdfString(xml, "fuzz.urdf", RHOMP_SOURCE_DIR "/models/robots"));
    const rhomp::robot::CollisionModel collision(robot, {}, {});
    (void)collision;
  } catch (const rhomp::InputError&) {
  }
  return 0;
}
