// Checks for the programs' numeric options. CLI11's PositiveNumber, NonNegativeNumber and
// Range let "nan" through (every comparison with NaN is false) and take "inf", so
// `--duration nan` ran forever and `--window 1e-20` never ended a loop; these refuse both
// and bound the value where a larger one would overflow a cast or mean nothing.
#pragma once

#include <CLI/CLI.hpp>

namespace sail::cli {

// A finite number in [lo, hi]: "--duration: expected a finite number in [0, 1e+06], got nan".
CLI::Validator finite_in(double lo, double hi);
// A finite number in (lo, hi], for periods and lengths that must be more than lo.
CLI::Validator finite_above(double lo, double hi);

// The bound of simulated or wall-clock seconds an option takes: 1e6 s is 11.6 days, far
// beyond any run, and its nanoseconds stay inside int64.
inline constexpr double kMaxSeconds = 1e6;

}  // namespace sail::cli
