#pragma once
/// @file
/// A work unit's result as text, for the ranks to send to rank 0 (distributed/work_units.hpp):
/// fields separated by spaces, numbers in hexadecimal floating point (every double, infinities
/// and NaN read back exactly), strings as <length>:<bytes>. Both classes take a field with
/// operator(), so that one function template lists a result's fields for writing and reading.

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace rhomp::validation {

class UnitTextWriter {
 public:
  UnitTextWriter& operator()(double value) {
    char field[64];
    std::snprintf(field, sizeof field, "%a ", value);
    text_ += field;
    return *this;
  }
  UnitTextWriter& operator()(long value) {
    text_ += std::to_string(value) + ' ';
    return *this;
  }
  UnitTextWriter& operator()(int value) { return (*this)(static_cast<long>(value)); }
  UnitTextWriter& operator()(bool value) { return (*this)(static_cast<long>(value)); }
  UnitTextWriter& operator()(const std::string& value) {
    text_ += std::to_string(value.size()) + ':' + value + ' ';
    return *this;
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

/// Reads what UnitTextWriter wrote, field by field in the same order (std::runtime_error where
/// the text ends early).
class UnitTextReader {
 public:
  explicit UnitTextReader(const std::string& text) : text_(text) {}
  UnitTextReader& operator()(double& value) {
    value = std::strtod(field().c_str(), nullptr);
    return *this;
  }
  UnitTextReader& operator()(long& value) {
    value = std::strtol(field().c_str(), nullptr, 10);
    return *this;
  }
  UnitTextReader& operator()(int& value) {
    value = static_cast<int>(std::strtol(field().c_str(), nullptr, 10));
    return *this;
  }
  UnitTextReader& operator()(bool& value) {
    value = std::strtol(field().c_str(), nullptr, 10) != 0;
    return *this;
  }
  UnitTextReader& operator()(std::string& value) {
    const std::size_t colon = text_.find(':', position_);
    if (colon == std::string::npos) throw std::runtime_error("a work unit's result is cut short");
    const std::size_t length = std::stoul(text_.substr(position_, colon - position_));
    if (colon + 1 + length >= text_.size()) throw std::runtime_error("a work unit's result is cut short");
    value = text_.substr(colon + 1, length);
    position_ = colon + 1 + length + 1;
    return *this;
  }

 private:
  std::string field() {
    const std::size_t end = text_.find(' ', position_);
    if (end == std::string::npos) throw std::runtime_error("a work unit's result is cut short");
    std::string value = text_.substr(position_, end - position_);
    position_ = end + 1;
    return value;
  }
  const std::string& text_;
  std::size_t position_ = 0;
};

}  // namespace rhomp::validation
