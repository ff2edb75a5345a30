#pragma once
/// @file
/// Numbers as the reports (summary.md, the run summary, messages) print them.

#include <cstdio>
#include <iomanip>
#include <sstream>
#include <string>

namespace rhomp {

/// `precision` significant digits (ostream's default notation).
inline std::string number(double value, int precision = 3) {
  std::ostringstream text;
  text << std::setprecision(precision) << value;
  return text.str();
}

/// `decimals` digits after the point.
inline std::string fixed(double value, int decimals) {
  std::ostringstream text;
  text << std::fixed << std::setprecision(decimals) << value;
  return text.str();
}

/// printf's conversion of up to three numbers (at most 255 characters).
inline std::string format(const char* pattern, double a, double b = 0.0, double c = 0.0) {
  char text[256];
  std::snprintf(text, sizeof text, pattern, a, b, c);
  return text;
}

}  // namespace rhomp
