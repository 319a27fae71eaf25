#include "sail/firmware/gps2vsl.hpp"

#include <cmath>
#include <stdexcept>

#include "check.hpp"

namespace sail::firmware {

std::string_view to_string(GantryState s) noexcept {
  switch (s) {
    case GantryState::idle: return "idle";
    case GantryState::active: return "active";
  }
  return "unknown";
}

std::string_view to_string(Gps2VslReason r) noexcept {
  switch (r) {
    case Gps2VslReason::no_fix: return "no_fix";
    case Gps2VslReason::gps_lost: return "gps_lost";
    case Gps2VslReason::outside_polygon: return "outside_polygon";
    case Gps2VslReason::direction_unknown: return "direction_unknown";
    case Gps2VslReason::direction_not_followed: return "direction_not_followed";
    case Gps2VslReason::approaching: return "approaching";
    case Gps2VslReason::active: return "active";
  }
  return "unknown";
}

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kMetresPerDegree = 6371000.0 * kPi / 180.0;
// Faster than any car on the corridor (157 mph): a fix that moved more than this since the
// previous one (plus the receiver's noise) jumped.
constexpr double kMaxPlausibleSpeedMps = 70.0;
constexpr double kJumpNoiseM = 2.0;

double distance_m(const LatLon& a, const LatLon& b) {
  const double dx = (b.lon_deg - a.lon_deg) * kMetresPerDegree * std::cos(b.lat_deg * kPi / 180.0);
  const double dy = (b.lat_deg - a.lat_deg) * kMetresPerDegree;
  return std::hypot(dx, dy);
}
}  // namespace

Gps2Vsl::Gps2Vsl(Gps2VslConfig cfg, const Corridor& corridor) : cfg_(cfg), corridor_(&corridor) {
  detail::require_positive(cfg_.threshold_mi, "gps2vsl.threshold_mi");
  detail::require_positive(cfg_.heading_min_move_m, "gps2vsl.heading_min_move_m");
  detail::require_positive(cfg_.gps_timeout_s, "gps2vsl.gps_timeout_s");
  detail::require_non_negative(cfg_.detection_period_s, "gps2vsl.detection_period_s");
  if (corridor.centre_line().size() < 2) throw std::invalid_argument("gps2vsl: the corridor has no centre line");
}

bool Gps2Vsl::follows(Direction d) const noexcept {
  return (d == Direction::west && cfg_.westbound) || (d == Direction::east && cfg_.eastbound);
}

const Gantry* Gps2Vsl::next_gantry(Direction d, double mm) const noexcept {
  if (d == next_dir_ && mm == next_mm_) return next_;
  next_dir_ = d;
  next_mm_ = mm;
  next_ = nullptr;
  const Gantry*& best = next_;
  for (const auto& g : corridor_->gantries()) {
    if (g.direction != d) continue;
    // Ahead in the direction of travel: westbound mile markers fall.
    const bool ahead = d == Direction::west ? g.mile_marker < mm : g.mile_marker > mm;
    if (!ahead) continue;
    if (!best || std::abs(g.mile_marker - mm) < std::abs(best->mile_marker - mm)) best = &g;
  }
  return best;
}

Gps2VslOutputs Gps2Vsl::step(const Gps2VslInputs& in, double dt_s) {
  if (detail::usable_dt(dt_s)) {
    fix_age_s_ += dt_s;
    t_s_ += dt_s;
  }
  // On the detection grid (every step when the period is 0); 1 us of slack for the sum of dt.
  bool detect = true;
  if (cfg_.detection_period_s > 0.0) {
    detect = t_s_ >= next_detect_s_ - 1e-6;
    if (detect) {
      next_detect_s_ += cfg_.detection_period_s;
      if (next_detect_s_ <= t_s_) next_detect_s_ = t_s_ + cfg_.detection_period_s;
    }
  }
  out_.gantry_changed = false;
  bool reversed = false;
  if (in.fix && std::isfinite(in.fix->lat_deg) && std::isfinite(in.fix->lon_deg)) {
    fix_age_s_ = 0.0;
    const LatLon p = *in.fix;
    out_.position = p;
    const Projection proj = corridor_->project(p, hint_);
    hint_ = proj.segment;
    out_.mile_marker = proj.mile_marker;
    out_.offset_m = proj.offset_m;
    out_.inside_polygon = corridor_->inside(p);
    const bool jumped = last_fix_ && distance_m(*last_fix_, p) > kMaxPlausibleSpeedMps * (t_s_ - last_fix_t_s_) + kJumpNoiseM;
    last_fix_ = p;
    last_fix_t_s_ = t_s_;
    if (!ref_ || jumped) {
      ref_ = p;
      ref_mile_marker_ = proj.mile_marker;
    } else {
      const double dx = (p.lon_deg - ref_->lon_deg) * kMetresPerDegree * std::cos(p.lat_deg * kPi / 180.0);
      const double dy = (p.lat_deg - ref_->lat_deg) * kMetresPerDegree;
      const double moved = std::hypot(dx, dy);
      if (moved >= cfg_.heading_min_move_m) {
        double bearing = std::atan2(dx, dy) * 180.0 / kPi;
        if (bearing < 0.0) bearing += 360.0;
        out_.heading_deg = bearing;
        // Direction from the change of mile marker along the centre line; a movement
        // mostly across the road says nothing about it.
        const double along_m = (proj.mile_marker - ref_mile_marker_) * kMetresPerMile;
        if (std::abs(along_m) >= 0.5 * moved) {
          const Direction d = along_m < 0.0 ? Direction::west : Direction::east;
          reversed = out_.direction != Direction::unknown && d != out_.direction;
          out_.direction = d;
        }
        ref_ = p;
        ref_mile_marker_ = proj.mile_marker;
      }
    }
  }
  const bool had_fix = std::isfinite(out_.mile_marker);
  out_.gps_ok = had_fix && fix_age_s_ <= cfg_.gps_timeout_s;
  if (!out_.gps_ok && had_fix) {
    // Lost: forget the direction, it is learnt again from the next movement.
    out_.direction = Direction::unknown;
    out_.heading_deg.reset();
    ref_.reset();
  }
  out_.in_corridor = out_.gps_ok && out_.inside_polygon && out_.direction != Direction::unknown &&
                     follows(out_.direction);
  auto go_idle = [&] {
    if (out_.gantry_id != 0) out_.gantry_changed = true;
    out_.state = GantryState::idle;
    out_.gantry_id = 0;
    out_.gantry_mile_marker = NAN;
  };
  if (reversed) go_idle();
  if (!out_.in_corridor) {
    go_idle();
    if (!had_fix) out_.why = Gps2VslReason::no_fix;
    else if (!out_.gps_ok) out_.why = Gps2VslReason::gps_lost;
    else if (!out_.inside_polygon) out_.why = Gps2VslReason::outside_polygon;
    else if (out_.direction == Direction::unknown) out_.why = Gps2VslReason::direction_unknown;
    else out_.why = Gps2VslReason::direction_not_followed;
    return out_;
  }
  const Gantry* next = detect ? next_gantry(out_.direction, out_.mile_marker) : nullptr;
  if (next && std::abs(next->mile_marker - out_.mile_marker) <= cfg_.threshold_mi && next->id != out_.gantry_id) {
    out_.gantry_changed = true;
    out_.state = GantryState::active;
    out_.gantry_id = next->id;
    out_.gantry_mile_marker = next->mile_marker;
  }
  out_.why = out_.state == GantryState::active ? Gps2VslReason::active : Gps2VslReason::approaching;
  return out_;
}

}  // namespace sail::firmware
