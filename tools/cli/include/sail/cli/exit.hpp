// The programs' exit codes: 0 success, 1 a runtime failure, 2 a usage error (a bad option
// or bad input the user can fix), with the reason on stderr as "PROGRAM: reason".
#pragma once

#include <functional>
#include <optional>
#include <stdexcept>

#include <CLI/CLI.hpp>

#include "sail/cli/usage_error.hpp"

namespace sail::cli {

// Parses the command line. When the program should end here, the exit code: 0 after
// --help or --version, 2 after a usage error (CLI11 has printed either); else nullopt.
std::optional<int> parse(CLI::App& app, int argc, char** argv);

struct RunOptions {
  // The exit code of any other exception: 1, a runtime failure; sail-bench and
  // sail-calibrate take every failure for bad input, 2.
  int failure_code = 1;
  // Flush stdout before the message, so that what the work printed precedes it.
  bool flush_stdout = false;
};

// Runs the program's work and returns its exit code. What it throws ends it with
// "PROGRAM: what" on stderr and 2 for UsageError and std::invalid_argument (bad input),
// options.failure_code for any other exception.
int run(const char* program, const std::function<int()>& work, const RunOptions& options = {});

}  // namespace sail::cli
