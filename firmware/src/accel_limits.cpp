#include "sail/firmware/accel_limits.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "check.hpp"

namespace sail::firmware {

AccelLimits::AccelLimits(AccelLimitsConfig cfg) : cfg_(cfg) {
  detail::require_finite(cfg_.u_min_mps2, "limits.u_min_mps2");
  detail::require_finite(cfg_.u_max_mps2, "limits.u_max_mps2");
  if (!(cfg_.u_min_mps2 <= 0.0 && 0.0 <= cfg_.u_max_mps2)) {
    throw std::invalid_argument("sail::firmware config: limits need u_min_mps2 <= 0 <= u_max_mps2");
  }
  detail::require_positive(cfg_.jerk_max_mps3, "limits.jerk_max_mps3");
}

void AccelLimits::reset(double u_mps2) {
  if (!std::isfinite(u_mps2)) {
    u_mps2 = 0.0;
  }
  last_ = std::clamp(u_mps2, cfg_.u_min_mps2, cfg_.u_max_mps2);
}

AccelLimitsOutputs AccelLimits::step(const AccelLimitsInputs& in, double dt_s) {
  AccelLimitsOutputs out;
  // A NaN input or an unusable dt never propagates: the previous output is held.
  if (std::isnan(in.u_nom_mps2) || std::isnan(in.u_safe_mps2) || !detail::usable_dt(dt_s)) {
    out.u_min_of_mps2 = last_;
    out.u_mps2 = last_;
    return out;
  }
  out.u_min_of_mps2 = std::min(in.u_nom_mps2, in.u_safe_mps2);
  const double clamped = std::clamp(out.u_min_of_mps2, cfg_.u_min_mps2, cfg_.u_max_mps2);
  out.clamped = clamped != out.u_min_of_mps2;
  const double step_max = cfg_.jerk_max_mps3 * dt_s;
  const double limited = std::clamp(clamped, last_ - step_max, last_ + step_max);
  out.jerk_limited = limited != clamped;
  last_ = limited;
  out.u_mps2 = limited;
  return out;
}

}  // namespace sail::firmware
