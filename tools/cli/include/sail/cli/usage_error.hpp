// The exception for a usage problem, apart from exit.hpp so that code which only throws
// it does not parse CLI11.
#pragma once

#include <stdexcept>

namespace sail::cli {

// A usage problem the user can fix by changing the command line: exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace sail::cli
