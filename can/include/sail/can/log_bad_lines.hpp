// Reading a log whose every skipped line is named: each line a lenient reader skips goes to
// the caller's warning sink as "FILE:LINE: why" and is counted, so a garbage line never
// vanishes; what the caller does with a log that had any is its own (sail-bench report and
// sail-calibrate refuse it, sail-bench replay fails its diff).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "sail/can/log.hpp"

namespace sail::can {

struct BadLines {
  std::uint64_t count = 0;
  std::string first;  // "FILE:LINE: why" of the first one
};

// Lenient read options that pass every bad line to `warn` (when set) and into `bad`, which
// must outlive the reader.
inline LogReadOptions naming_bad_lines(BadLines& bad, std::function<void(const std::string&)> warn) {
  LogReadOptions o;
  o.on_error = [&bad, warn = std::move(warn)](const LogError& e) {
    const std::string text = error_position(e) + ": " + e.message;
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

}  // namespace sail::can
