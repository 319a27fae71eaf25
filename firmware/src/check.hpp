#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

namespace sail::firmware::detail {

// Config checks: a bad parameter is a programming/config error, reported at construction.
inline void require_positive(double x, const char* name) {
  if (!(std::isfinite(x) && x > 0.0)) {
    throw std::invalid_argument(std::string("sail::firmware config: ") + name + " must be finite and > 0");
  }
}

inline void require_non_negative(double x, const char* name) {
  if (!(std::isfinite(x) && x >= 0.0)) {
    throw std::invalid_argument(std::string("sail::firmware config: ") + name + " must be finite and >= 0");
  }
}

inline void require_finite(double x, const char* name) {
  if (!std::isfinite(x)) {
    throw std::invalid_argument(std::string("sail::firmware config: ") + name + " must be finite");
  }
}

// A usable step length: finite and strictly positive.
inline bool usable_dt(double dt) { return std::isfinite(dt) && dt > 0.0; }

}  // namespace sail::firmware::detail
