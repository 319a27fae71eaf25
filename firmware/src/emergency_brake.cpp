#include "sail/firmware/emergency_brake.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "check.hpp"

namespace sail::firmware {

namespace {

// One vehicle with a piecewise-constant acceleration: a0 until t1, then a1 (<= 0) to a stop.
struct Motion {
  double v0 = 0.0, a0 = 0.0, t1 = 0.0, a1 = 0.0;

  // Speed and distance at t over the first phase (a0 >= 0 or a0 < 0 with a stop).
  static void phase(double v, double a, double t, double& v_out, double& x_out) noexcept {
    if (a < 0.0 && v + a * t <= 0.0) {
      v_out = 0.0;
      x_out = v * v / (-2.0 * a);
      return;
    }
    v_out = v + a * t;
    x_out = v * t + 0.5 * a * t * t;
  }
  void at(double t, double& v, double& x) const noexcept {
    if (t <= t1) {
      phase(v0, a0, t, v, x);
      return;
    }
    double v1 = 0.0, x1 = 0.0;
    phase(v0, a0, t1, v1, x1);
    double v2 = 0.0, x2 = 0.0;
    phase(v1, a1, t - t1, v2, x2);
    v = v2;
    x = x1 + x2;
  }
  // When it has stopped (+inf: never).
  [[nodiscard]] double stop_time() const noexcept {
    if (a0 < 0.0 && v0 + a0 * t1 <= 0.0) return v0 / -a0;
    const double v1 = v0 + a0 * t1;
    if (a1 < 0.0) return t1 + v1 / -a1;
    return v1 <= 0.0 ? t1 : INFINITY;
  }
};

}  // namespace

double predicted_min_gap_m(double gap_m, double v_mps, double lead_mps, double lead_accel_mps2, double ego_accel_mps2,
                           double lag_s, double brake_mps2) noexcept {
  const Motion ego{std::max(v_mps, 0.0), std::max(ego_accel_mps2, 0.0), std::max(lag_s, 0.0), -std::abs(brake_mps2)};
  const double a_l = std::min(lead_accel_mps2, 0.0);
  const Motion lead{std::max(lead_mps, 0.0), a_l, INFINITY, 0.0};
  // The gap is piecewise quadratic between these times; its minimum lies at one of them or
  // where the relative speed turns from closing to opening inside a piece.
  double times[4] = {0.0, ego.t1, ego.stop_time(), lead.stop_time()};
  std::sort(std::begin(times), std::end(times));
  auto gap_at = [&](double t, double& rel) {
    double ve = 0.0, xe = 0.0, vl = 0.0, xl = 0.0;
    ego.at(t, ve, xe);
    lead.at(t, vl, xl);
    rel = vl - ve;
    return gap_m + xl - xe;
  };
  double rel0 = 0.0;
  double best = gap_at(0.0, rel0);
  double prev_t = 0.0, prev_rel = rel0;
  for (double t : times) {
    if (!std::isfinite(t) || t <= prev_t) continue;
    double rel = 0.0;
    best = std::min(best, gap_at(t, rel));
    if (prev_rel < 0.0 && rel > 0.0) {
      const double tz = prev_t + (t - prev_t) * (-prev_rel) / (rel - prev_rel);  // linear inside a piece
      double r = 0.0;
      best = std::min(best, gap_at(tz, r));
    }
    prev_t = t;
    prev_rel = rel;
  }
  // Past the last finite time the ego has stopped and the gap no longer shrinks.
  return best;
}

ReserveLimit reserve_limit(const EmergencyBrakeConfig& cfg, double v_mps, const std::optional<Lead>& lead,
                           double ego_accel_mps2) noexcept {
  ReserveLimit r;
  if (!cfg.enabled || !(cfg.reserve_lead_decel_mps2 > 0.0) || !lead || !std::isfinite(lead->spacing_m) ||
      !std::isfinite(lead->lead_speed_mps) || !std::isfinite(v_mps))
    return r;
  const double v = std::max(v_mps, 0.0), vl = std::max(lead->lead_speed_mps, 0.0);
  const double lag = cfg.lag_s + cfg.reserve_detect_s;
  const auto need = [&](double speed) {
    return -predicted_min_gap_m(0.0, speed, vl, -cfg.reserve_lead_decel_mps2, ego_accel_mps2, lag, cfg.brake_mps2);
  };
  const double d = need(v);
  r.distance_m = d + cfg.trigger_margin_m;
  if (!(d > 0.0)) return r;  // slower than the lead by enough: no reserve to keep
  constexpr double kDv = 0.01;  // m/s; D is piecewise quadratic in v, so the difference is exact to O(kDv^2)
  const double dd_dv = (need(v + kDv) - need(std::max(v - kDv, 0.0))) / (v + kDv - std::max(v - kDv, 0.0));
  if (!(dd_dv > 0.0)) return r;
  const double h = lead->spacing_m - r.distance_m;
  r.u_mps2 = std::max((cfg.reserve_k_per_s * h + vl - v) / dd_dv, -cfg.reserve_max_brake_mps2);
  return r;
}

EmergencyBrake::EmergencyBrake(EmergencyBrakeConfig cfg) : cfg_(cfg) {
  detail::require_positive(cfg_.brake_mps2, "aeb.brake_mps2");
  detail::require_non_negative(cfg_.lag_s, "aeb.lag_s");
  detail::require_finite(cfg_.trigger_margin_m, "aeb.trigger_margin_m");
  detail::require_finite(cfg_.release_margin_m, "aeb.release_margin_m");
  if (!(cfg_.trigger_margin_m <= cfg_.release_margin_m)) {
    throw std::invalid_argument("sail::firmware config: aeb needs trigger_margin_m <= release_margin_m");
  }
  detail::require_non_negative(cfg_.release_hold_s, "aeb.release_hold_s");
  detail::require_positive(cfg_.decel_window_s, "aeb.decel_window_s");
  detail::require_non_negative(cfg_.fast_window_s, "aeb.fast_window_s");
  detail::require_positive(cfg_.fast_confirm_mps2, "aeb.fast_confirm_mps2");
  detail::require_positive(cfg_.decel_max_mps2, "aeb.decel_max_mps2");
  detail::require_positive(cfg_.reset_jump_m, "aeb.reset_jump_m");
  detail::require_non_negative(cfg_.standstill_mps, "aeb.standstill_mps");
  detail::require_non_negative(cfg_.reserve_lead_decel_mps2, "aeb.reserve_lead_decel_mps2");
  detail::require_non_negative(cfg_.reserve_detect_s, "aeb.reserve_detect_s");
  detail::require_positive(cfg_.reserve_k_per_s, "aeb.reserve_k_per_s");
  detail::require_positive(cfg_.reserve_max_brake_mps2, "aeb.reserve_max_brake_mps2");
}

void EmergencyBrake::restart_estimate() noexcept {
  head_ = 0;
  count_ = 0;
}

double EmergencyBrake::held_lead_speed(double ago_s) const noexcept {
  const double t_at = t_s_ - ago_s + 1e-6;  // a sample taken right then counts (clock rounding)
  for (std::size_t k = 0; k < count_; ++k) {
    const std::size_t i = (head_ + kHistory - 1 - k) % kHistory;
    if (hist_t_[i] <= t_at) return hist_v_[i];
  }
  return NAN;
}

EmergencyBrakeOutputs EmergencyBrake::step(const EmergencyBrakeInputs& in, double dt_s) {
  EmergencyBrakeOutputs out;
  if (detail::usable_dt(dt_s)) t_s_ += dt_s;
  const bool lead_ok = in.lead.has_value() && std::isfinite(in.lead->spacing_m) &&
                       std::isfinite(in.lead->lead_speed_mps) && std::isfinite(in.v_mps);
  if (!lead_ok || in.lead_track < 0) {
    restart_estimate();
  } else if (in.lead_track != last_track_ ||
             (std::isfinite(last_spacing_m_) && std::abs(in.lead->spacing_m - last_spacing_m_) > cfg_.reset_jump_m)) {
    restart_estimate();
  }
  last_track_ = lead_ok ? in.lead_track : -1;
  last_spacing_m_ = lead_ok ? in.lead->spacing_m : NAN;

  if (lead_ok && in.lead_track >= 0) {
    hist_t_[head_] = t_s_;
    hist_v_[head_] = in.lead->lead_speed_mps;
    head_ = (head_ + 1) % kHistory;
    count_ = std::min(count_ + 1, kHistory);
    // The least-squares slope of v_l over the samples within the window (at least two).
    double n = 0, st = 0, sv = 0, stt = 0, stv = 0, oldest = t_s_;
    for (std::size_t k = 0; k < count_; ++k) {
      const std::size_t i = (head_ + kHistory - 1 - k) % kHistory;
      const double t = hist_t_[i] - t_s_;
      if (t < -cfg_.decel_window_s - 1e-9) break;
      n += 1;
      st += t;
      sv += hist_v_[i];
      stt += t * t;
      stv += t * hist_v_[i];
      oldest = hist_t_[i];
    }
    const double den = n * stt - st * st;
    // Only a window mostly filled gives a slope (a fresh track's first samples do not).
    if (n >= 2 && den > 0 && t_s_ - oldest >= 0.5 * cfg_.decel_window_s) {
      out.lead_accel_ls_mps2 = std::clamp((n * stv - st * sv) / den, -cfg_.decel_max_mps2, 0.0);
    }
    // The fast onset slope: v_l now, half a window ago and a window ago (held values, so
    // each half spans one radar update); confirmed only when both halves fall fast.
    if (cfg_.fast_window_s > 0.0) {
      const double half = 0.5 * cfg_.fast_window_s;
      const double v_now = in.lead->lead_speed_mps, v_mid = held_lead_speed(half), v_old = held_lead_speed(cfg_.fast_window_s);
      if (std::isfinite(v_mid) && std::isfinite(v_old) && (v_now - v_mid) / half < -cfg_.fast_confirm_mps2 &&
          (v_mid - v_old) / half < -cfg_.fast_confirm_mps2) {
        out.lead_accel_fast_mps2 = std::clamp((v_now - v_old) / cfg_.fast_window_s, -cfg_.decel_max_mps2, 0.0);
      }
    }
    out.lead_accel_mps2 = std::min(out.lead_accel_ls_mps2, out.lead_accel_fast_mps2);
  }

  if (!cfg_.enabled || !in.armed) {
    active_ = false;
    comfortable_s_ = 0.0;
    if (lead_ok)
      out.predicted_gap_m = predicted_min_gap_m(in.lead->spacing_m, in.v_mps, in.lead->lead_speed_mps, out.lead_accel_mps2,
                                                in.ego_accel_mps2, cfg_.lag_s, cfg_.brake_mps2);
    return out;
  }
  if (lead_ok) {
    out.predicted_gap_m = predicted_min_gap_m(in.lead->spacing_m, in.v_mps, in.lead->lead_speed_mps, out.lead_accel_mps2,
                                              in.ego_accel_mps2, cfg_.lag_s, cfg_.brake_mps2);
  }
  if (!active_) {
    if (out.predicted_gap_m < cfg_.trigger_margin_m && in.v_mps >= cfg_.standstill_mps) {
      active_ = true;
      out.fired = true;
      comfortable_s_ = 0.0;
    }
  } else if (in.v_mps < cfg_.standstill_mps) {
    active_ = false;  // stopped: the CBF holds the car behind the lead
    comfortable_s_ = 0.0;
  } else if (out.predicted_gap_m >= cfg_.release_margin_m) {
    comfortable_s_ += detail::usable_dt(dt_s) ? dt_s : 0.0;
    if (comfortable_s_ >= cfg_.release_hold_s) {
      active_ = false;
      comfortable_s_ = 0.0;
    }
  } else {
    comfortable_s_ = 0.0;
  }
  out.active = active_;
  out.u_mps2 = active_ ? -cfg_.brake_mps2 : INFINITY;
  return out;
}

}  // namespace sail::firmware
