// The calibration's bus log readers: each line a reader skips is named to the caller's
// warning sink ("FILE:LINE: why") and counted, and the log is refused once read: a fit to a
// log with holes is not a fit to the log.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "sail/can/log.hpp"

namespace sail::calibration::detail {

struct BadLines {
  std::uint64_t count = 0;
  std::string first;  // "FILE:LINE: why" of the first one
};

// Lenient read options that pass every bad line to `warn` (when set) and into `bad`.
inline can::LogReadOptions naming_bad_lines(BadLines& bad, std::function<void(const std::string&)> warn) {
  can::LogReadOptions o;
  o.on_error = [&bad, warn = std::move(warn)](const can::LogError& e) {
    const std::string text = e.source + ":" + std::to_string(e.line) + ": " + e.message;
    if (bad.count++ == 0) bad.first = text;
    if (warn) warn(text);
  };
  return o;
}

// "FILE: 2 unreadable lines (the first: FILE:3: why)".
inline std::string bad_lines_text(const std::string& path, const BadLines& bad) {
  return path + ": " + std::to_string(bad.count) + " unreadable line" + (bad.count == 1 ? "" : "s") +
         " (the first: " + bad.first + ")";
}

}  // namespace sail::calibration::detail
