#include "sail/firmware/ramp.hpp"

#include <cmath>

#include "check.hpp"

namespace sail::firmware {

std::string_view to_string(RampState s) noexcept {
  switch (s) {
    case RampState::uninitialized: return "uninitialized";
    case RampState::tracking: return "tracking";
    case RampState::rising: return "rising";
    case RampState::falling: return "falling";
    case RampState::holding: return "holding";
  }
  return "unknown";
}

Ramp::Ramp(RampConfig cfg) : cfg_(cfg) {
  detail::require_positive(cfg_.up_rate_mps2, "ramp.up_rate_mps2");
  detail::require_positive(cfg_.down_rate_mps2, "ramp.down_rate_mps2");
  detail::require_non_negative(cfg_.output_period_s, "ramp.output_period_s");
}

void Ramp::reset(double value_mps) {
  if (!std::isfinite(value_mps)) {
    return;
  }
  value_ = value_mps;
  initialized_ = true;
  moved_s_ = t_s_;
  last_target_ = value_mps;
  held_state_ = RampState::tracking;
}

RampOutputs Ramp::step(const RampInputs& in, double dt_s) {
  RampOutputs out;
  if (!std::isfinite(in.target_mps)) {
    out.value_mps = value_;
    out.state = initialized_ ? RampState::holding : RampState::uninitialized;
    return out;
  }
  if (!initialized_) {
    reset(in.target_mps);
    out.value_mps = value_;
    out.state = RampState::tracking;
    return out;
  }
  if (!detail::usable_dt(dt_s)) {
    out.value_mps = value_;
    out.state = RampState::holding;
    return out;
  }
  if (cfg_.output_period_s <= 0.0) return advance(in.target_mps, dt_s);
  // Sample and hold: move on the grid (1 us of slack for the sum of dt) or on a new target.
  t_s_ += dt_s;
  const bool tick = t_s_ >= next_tick_s_ - 1e-6;
  if (tick) {
    next_tick_s_ += cfg_.output_period_s;
    if (next_tick_s_ <= t_s_) next_tick_s_ = t_s_ + cfg_.output_period_s;
  }
  if (!tick && in.target_mps == last_target_) {
    out.value_mps = value_;
    out.state = held_state_;
    return out;
  }
  last_target_ = in.target_mps;
  const double elapsed = t_s_ - moved_s_;
  moved_s_ = t_s_;
  out = advance(in.target_mps, elapsed);
  held_state_ = out.state;
  return out;
}

RampOutputs Ramp::advance(double target_mps, double dt_s) {
  RampOutputs out;
  const double max_up = cfg_.up_rate_mps2 * dt_s;
  const double max_down = cfg_.down_rate_mps2 * dt_s;
  const double delta = target_mps - value_;
  if (delta > max_up) {
    value_ += max_up;
    out.state = RampState::rising;
  } else if (delta < -max_down) {
    value_ -= max_down;
    out.state = RampState::falling;
  } else {
    value_ = target_mps;
    out.state = RampState::tracking;
  }
  out.value_mps = value_;
  return out;
}

}  // namespace sail::firmware
