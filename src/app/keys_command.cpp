/// @file
/// `rhomp keys`: the scenario format's key reference, from the reader's own tables.

#include <iostream>

#include "app/commands.hpp"
#include "scenario/scenario_keys.hpp"

namespace rhomp::app {

int runKeys() {
  std::cout << scenario::keyReference();
  return 0;
}

}  // namespace rhomp::app
