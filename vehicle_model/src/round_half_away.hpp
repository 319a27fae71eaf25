// std::round without a libm call.
#pragma once

#include <cmath>
#include <cstdint>

namespace sail::vehicle_model {

// Exactly std::round (halves away from zero, the sign of zero kept, NaN and values of 2^52
// and more returned as they are), inline: without SSE4.1 (the baseline the project builds
// for) GCC calls libm for std::round, and the plant rounds several values a step.
inline double round_half_away(double x) {
  if (!(std::fabs(x) < 4503599627370496.0)) return x;  // NaN, or already an integer
  const double t = static_cast<double>(static_cast<std::int64_t>(x));  // truncated
  const double frac = x - t;                                           // exact
  const double r = t + static_cast<double>(frac >= 0.5) - static_cast<double>(frac <= -0.5);
  return std::copysign(r, x);
}

}  // namespace sail::vehicle_model
