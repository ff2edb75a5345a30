#pragma once
/// @file
/// The one exception type for bad user input (Drake's first error tier): it names the file, the
/// field and the value, so the command can print it as one line and exit non-zero.

#include <stdexcept>
#include <string>

namespace rhomp {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace rhomp
