#include "sail/firmware/posted_speed.hpp"

#include <cstdio>
#include <stdexcept>

#include "check.hpp"

namespace sail::firmware {

std::string_view to_string(VslStatus s) noexcept {
  switch (s) {
    case VslStatus::fresh: return "fresh";
    case VslStatus::idle: return "idle";
    case VslStatus::waiting: return "waiting";
    case VslStatus::unknown_gantry: return "unknown_gantry";
    case VslStatus::rejected_row: return "rejected_row";
    case VslStatus::stale_age: return "stale_age";
    case VslStatus::fetch_failures: return "fetch_failures";
    case VslStatus::gps_lost: return "gps_lost";
  }
  return "unknown";
}

std::string_view to_string(FetchMode m) noexcept {
  switch (m) {
    case FetchMode::on_gantry_change: return "on_gantry_change";
    case FetchMode::poll: return "poll";
  }
  return "unknown";
}

namespace {
constexpr double kMpsPerMph = 1609.344 / 3600.0;

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}
}  // namespace

PostedSpeed::PostedSpeed(PostedSpeedConfig cfg) : cfg_(cfg) {
  detail::require_positive(cfg_.lookup_period_s, "posted_speed.lookup_period_s");
  detail::require_positive(cfg_.stale_after_s, "posted_speed.stale_after_s");
  detail::require_positive(cfg_.fetch_timeout_s, "posted_speed.fetch_timeout_s");
  if (cfg_.failed_fetch_streak < 1) throw std::invalid_argument("sail::firmware config: posted_speed.failed_fetch_streak must be >= 1");
}

void PostedSpeed::look_up() {
  value_gantry_ = gantry_;
  value_mph_.reset();
  row_reason_.clear();
  if (!snapshot_ || gantry_ == 0) return;
  if (const VslRow* row = snapshot_->find(gantry_)) {
    value_mph_ = row->speed_mph;
    value_s_ = snapshot_s_;
  } else if (const VslRejectedRow* rej = snapshot_->rejection(gantry_)) {
    row_reason_ = rej->reason;
  }
}

PostedSpeedOutputs PostedSpeed::step(const PostedSpeedInputs& in, double dt_s) {
  if (detail::usable_dt(dt_s)) t_s_ += dt_s;
  out_.request_fetch = false;
  bool looked = false;
  if (in.fetched) {
    in_flight_ = false;
    if (in.fetched->snapshot) {
      snapshot_ = in.fetched->snapshot;
      snapshot_s_ = t_s_;
      fail_streak_ = 0;
      last_error_.clear();
      gantry_ = in.gantry_id;
      look_up();
      looked = true;
    } else {
      ++fail_streak_;
      last_error_ = in.fetched->error;
    }
  }
  if (in_flight_ && t_s_ - in_flight_since_s_ >= cfg_.fetch_timeout_s) {
    in_flight_ = false;
    ++fail_streak_;
    ++timeouts_;
    last_error_ = "no answer within " + fmt(cfg_.fetch_timeout_s) + " s";
  }
  const bool changed = in.gantry_id != gantry_;
  gantry_ = in.gantry_id;
  if (changed && !looked) {
    // The cached snapshot answers at once (when it is recent); in on_gantry_change mode a
    // fetch follows.
    look_up();
    if (!(t_s_ - snapshot_s_ <= cfg_.stale_after_s)) value_mph_.reset();
  }
  bool ask = false;
  if (cfg_.fetch_mode == FetchMode::poll) {
    // On a fixed grid from the first step (1 us of slack for the sum of dt); one request at
    // a time, so a slot that finds one in flight waits for it.
    ask = !in_flight_ && t_s_ >= next_poll_s_ - 1e-6;
    if (ask) {
      next_poll_s_ += cfg_.lookup_period_s;
      if (next_poll_s_ <= t_s_) next_poll_s_ = t_s_ + cfg_.lookup_period_s;
    }
  } else {
    ask = gantry_ != 0 && !in_flight_ && (changed || t_s_ - last_request_s_ >= cfg_.lookup_period_s);
  }
  if (ask) {
    out_.request_fetch = true;
    in_flight_ = true;
    in_flight_since_s_ = t_s_;
    last_request_s_ = t_s_;
  }

  const bool have = gantry_ != 0 && value_gantry_ == gantry_ && value_mph_.has_value();
  out_.speed_mph = have ? value_mph_ : std::nullopt;
  out_.speed_mps = have ? std::optional<double>(*value_mph_ * kMpsPerMph) : std::nullopt;
  out_.value_age_s = have ? t_s_ - value_s_ : INFINITY;
  if (gantry_ == 0) {
    out_.status = VslStatus::idle;
  } else if (fail_streak_ >= cfg_.failed_fetch_streak) {
    out_.status = VslStatus::fetch_failures;
  } else if (have) {
    out_.status = out_.value_age_s <= cfg_.stale_after_s ? VslStatus::fresh : VslStatus::stale_age;
  } else if (!snapshot_ || !(t_s_ - snapshot_s_ <= cfg_.stale_after_s)) {
    out_.status = snapshot_ ? VslStatus::stale_age : VslStatus::waiting;
  } else if (!row_reason_.empty()) {
    out_.status = VslStatus::rejected_row;
  } else {
    out_.status = VslStatus::unknown_gantry;
  }
  out_.fresh = out_.status == VslStatus::fresh;
  return out_;
}

std::string PostedSpeed::describe() const {
  const std::string g = "gantry " + std::to_string(gantry_);
  switch (out_.status) {
    case VslStatus::fresh:
      return "VSL fresh: " + g + " posts " + fmt(out_.speed_mph.value_or(0)) + " mph (" + fmt(out_.value_age_s) + " s old)";
    case VslStatus::idle: return "VSL idle: no relevant gantry";
    case VslStatus::waiting:
      return "VSL waiting: " + g + " relevant, no snapshot yet" + (last_error_.empty() ? "" : " (last: " + last_error_ + ")");
    case VslStatus::unknown_gantry: return "VSL unavailable: " + g + " is not in the snapshot";
    case VslStatus::rejected_row: return "VSL unavailable: " + g + " row rejected: " + row_reason_;
    case VslStatus::stale_age:
      return "VSL stale: the last good value is " + fmt(t_s_ - (out_.speed_mph ? value_s_ : snapshot_s_)) +
             " s old (limit " + fmt(cfg_.stale_after_s) + " s)" + (last_error_.empty() ? "" : " (last: " + last_error_ + ")");
    case VslStatus::fetch_failures:
      return "VSL stale: " + std::to_string(fail_streak_) + " failed fetches in a row (last: " + last_error_ + ")";
    case VslStatus::gps_lost: return "VSL unavailable: GPS lost";
  }
  return "VSL unknown";
}

}  // namespace sail::firmware
