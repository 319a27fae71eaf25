// Helpers the log tests share: a scratch directory, writing and reading whole files,
// payloads as hex, and reading a log to the end with every reported error kept.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "sail/can/log.hpp"
#include "test_support.hpp"

namespace sail::can::test {

using sail::test::slurp;
using sail::test::TempDir;

// `name` inside the test program's scratch directory (made on first use, removed at exit).
inline std::string temp_path(const std::string& name) {
  static TempDir dir;
  return dir / name;
}

// Writes `content` to `name` in the scratch directory; returns the path.
inline std::string write_file(const std::string& name, const std::string& content) {
  std::string path = temp_path(name);
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

// The payload as two hex digits a byte, upper or lower case.
inline std::string payload_hex(const Frame& f, bool upper) {
  std::string s;
  char b[4];
  for (std::size_t i = 0; i < f.len; ++i) {
    std::snprintf(b, sizeof b, upper ? "%02X" : "%02x", f.data[i]);
    s += b;
  }
  return s;
}

struct ReadResult {
  std::vector<Frame> frames;
  std::vector<LogError> errors;
  LogReadStats stats;
};

// Reads `path` to the end, collecting the errors the reader reports. With `expected`,
// also checks the format the reader took: opts.format when set, else `expected`.
inline ReadResult read_all(const std::string& path, LogReadOptions opts = {},
                           std::optional<LogFormat> expected = std::nullopt) {
  ReadResult r;
  opts.on_error = [&](const LogError& e) { r.errors.push_back(e); };
  auto reader = open_log_reader(path, opts);
  if (expected) {
    EXPECT_EQ(reader->format(), opts.format.value_or(*expected));
  }
  while (auto f = reader->next()) r.frames.push_back(*f);
  r.stats = reader->stats();
  return r;
}

}  // namespace sail::can::test
