#include "sail/firmware/engagement.hpp"

#include <cmath>

#include "check.hpp"

namespace sail::firmware {

std::string_view to_string(EngagementReason r) noexcept {
  switch (r) {
    case EngagementReason::active: return "active";
    case EngagementReason::cruise_not_engaged: return "cruise_not_engaged";
    case EngagementReason::gas_pressed: return "gas_pressed";
    case EngagementReason::brake_pressed: return "brake_pressed";
    case EngagementReason::engage_hold: return "engage_hold";
    case EngagementReason::stale_speed: return "stale_speed";
    case EngagementReason::stale_lead: return "stale_lead";
    case EngagementReason::stale_cruise: return "stale_cruise";
    case EngagementReason::invalid_command: return "invalid_command";
  }
  return "unknown";
}

Engagement::Engagement(EngagementConfig cfg) : cfg_(cfg) {
  detail::require_non_negative(cfg_.engage_hold_s, "engagement.engage_hold_s");
  detail::require_non_negative(cfg_.cancel_hold_s, "engagement.cancel_hold_s");
  detail::require_positive(cfg_.stale_cycles, "engagement.stale_cycles");
  detail::require_positive(cfg_.speed_cycle_s, "engagement.speed_cycle_s");
  detail::require_positive(cfg_.lead_cycle_s, "engagement.lead_cycle_s");
  detail::require_positive(cfg_.cruise_cycle_s, "engagement.cruise_cycle_s");
}

bool Engagement::controls_allowed(const EngagementInputs& in) const noexcept {
  return in.cruise_state >= cfg_.cruise_state_engaged && in.gas_released && !in.brake_pressed;
}

double Engagement::speed_stale_after_s() const noexcept { return cfg_.stale_cycles * cfg_.speed_cycle_s; }
double Engagement::lead_stale_after_s() const noexcept { return cfg_.stale_cycles * cfg_.lead_cycle_s; }
double Engagement::cruise_stale_after_s() const noexcept { return cfg_.stale_cycles * cfg_.cruise_cycle_s; }

void Engagement::reset() {
  was_allowed_ = false;
  since_allowed_s_ = 0.0;
  cancel_left_s_ = 0.0;
}

namespace {
// Fresh: a real, non-negative age no older than the limit (NaN compares false).
bool fresh(double age_s, double limit_s) { return age_s >= 0.0 && age_s <= limit_s; }
}  // namespace

EngagementOutputs Engagement::step(const EngagementInputs& in, double dt_s) {
  const double dt = detail::usable_dt(dt_s) ? dt_s : 0.0;
  EngagementOutputs out;

  // Cancel: an ask (re)starts the hold; the flag stays up while time is left.
  if (cancel_left_s_ > 0.0) {
    cancel_left_s_ -= dt;
  }
  if (in.cancel_request) {
    cancel_left_s_ = cfg_.cancel_hold_s;
  }
  out.cancel = cancel_left_s_ > 0.0;

  // Engagement edge and the time since it.
  out.allowed = controls_allowed(in);
  if (out.allowed) {
    since_allowed_s_ = was_allowed_ ? since_allowed_s_ + dt : 0.0;
  } else {
    since_allowed_s_ = 0.0;
  }
  was_allowed_ = out.allowed;
  out.since_allowed_s = since_allowed_s_;

  if (in.cruise_state < cfg_.cruise_state_engaged) {
    out.why = EngagementReason::cruise_not_engaged;
  } else if (!in.gas_released) {
    out.why = EngagementReason::gas_pressed;
  } else if (in.brake_pressed) {
    out.why = EngagementReason::brake_pressed;
  } else if (!fresh(in.speed_age_s, speed_stale_after_s())) {
    out.why = EngagementReason::stale_speed;
  } else if (!fresh(in.lead_age_s, lead_stale_after_s())) {
    out.why = EngagementReason::stale_lead;
  } else if (!fresh(in.cruise_age_s, cruise_stale_after_s())) {
    out.why = EngagementReason::stale_cruise;
  } else if (since_allowed_s_ < cfg_.engage_hold_s) {
    out.why = EngagementReason::engage_hold;
  } else if (!std::isfinite(in.u_cmd_mps2)) {
    out.why = EngagementReason::invalid_command;
  } else {
    out.why = EngagementReason::active;
  }
  out.zeroed = out.why != EngagementReason::active;
  out.u_send_mps2 = out.zeroed ? 0.0 : in.u_cmd_mps2;
  return out;
}

}  // namespace sail::firmware
