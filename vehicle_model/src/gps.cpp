#include "sail/vehicle_model/gps.hpp"
#include "round_half_away.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace sail::vehicle_model {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kMetersPerDegree = kEarthRadiusM * kDegToRad;

void need(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("gps." + field + ": " + what);
}

std::string num(double v) { return std::to_string(v); }

}  // namespace

void validate(const GpsConfig& c) {
  need(std::isfinite(c.rate_hz) && c.rate_hz > 0.0 && c.rate_hz <= 100.0, "rate_hz",
       "expected 0 < rate_hz <= 100, got " + num(c.rate_hz));
  need(std::isfinite(c.position_noise_m) && c.position_noise_m >= 0.0, "position_noise_m",
       "expected a standard deviation >= 0 m, got " + num(c.position_noise_m));
  need(std::isfinite(c.noise_correlation_s) && c.noise_correlation_s >= 0.0, "noise_correlation_s",
       "expected a time constant >= 0 s, got " + num(c.noise_correlation_s));
  need(std::isfinite(c.speed_noise_mps) && c.speed_noise_mps >= 0.0, "speed_noise_mps",
       "expected a standard deviation >= 0 m/s, got " + num(c.speed_noise_mps));
  need(std::isfinite(c.course_noise_deg) && c.course_noise_deg >= 0.0, "course_noise_deg",
       "expected a standard deviation >= 0 deg, got " + num(c.course_noise_deg));
  need(c.fix_quality >= 1 && c.fix_quality <= 8, "fix_quality",
       "expected 1..8 (0 is what an outage reports), got " + std::to_string(c.fix_quality));
  need(c.satellites >= 0 && c.satellites <= 99, "satellites", "expected 0..99, got " + std::to_string(c.satellites));
  need(std::isfinite(c.hdop) && c.hdop >= 0.0 && c.hdop < 100.0, "hdop", "expected 0..99.99, got " + num(c.hdop));
  need(std::isfinite(c.altitude_m) && std::abs(c.altitude_m) < 1e4, "altitude_m",
       "expected a finite altitude, got " + num(c.altitude_m));
  need(std::isfinite(c.geoid_separation_m) && std::abs(c.geoid_separation_m) < 200.0, "geoid_separation_m",
       "expected -200..200 m, got " + num(c.geoid_separation_m));
  for (std::size_t i = 0; i < c.outages.size(); ++i) {
    const GpsOutage& o = c.outages[i];
    const std::string key = "outages[" + std::to_string(i) + "]";
    need(std::isfinite(o.t_start_s) && o.t_start_s >= 0.0, key + ".t_start_s",
         "expected a time >= 0 s, got " + num(o.t_start_s));
    need(std::isfinite(o.t_end_s) && o.t_end_s > o.t_start_s, key + ".t_end_s",
         "expected a time after t_start_s (" + num(o.t_start_s) + "), got " + num(o.t_end_s));
  }
}

GpsSensor::GpsSensor(const Route& route, GpsConfig config)
    : route_(&route), config_(std::move(config)), rng_(config_.seed) {
  validate(config_);
  period_ns_ = std::llround(1e9 / config_.rate_hz);
}

double GpsSensor::normal() { return normal_(rng_); }

const GpsOutage* GpsSensor::outage_at(double t) const {
  const GpsOutage* found = nullptr;
  for (const GpsOutage& o : config_.outages) {
    if (t >= o.t_start_s && t < o.t_end_s) {
      if (o.kind == GpsOutageKind::silent) return &o;  // silent wins over no_fix
      found = &o;
    }
  }
  return found;
}

std::vector<GpsFix> GpsSensor::step(const GpsInput& input, double dt) {
  std::vector<GpsFix> out;
  step(input, dt, out);
  return out;
}

void GpsSensor::step(const GpsInput& input, double dt, std::vector<GpsFix>& out) {
  if (!std::isfinite(dt) || dt <= 0.0)
    throw std::invalid_argument("GpsSensor::step: dt must be > 0 s, got " + std::to_string(dt));
  if (!std::isfinite(input.s_m) || !std::isfinite(input.speed_mps) || input.speed_mps < 0.0)
    throw std::invalid_argument("GpsSensor::step: expected a finite s and a speed >= 0, got s " +
                                std::to_string(input.s_m) + " m, speed " + std::to_string(input.speed_mps) + " m/s");
  // Time is the start of a run of equal steps plus their count times the step (one
  // rounding, so 70,960 steps of 10 ms end at 709.6 s, not 8 ns short of the 709.6 s fix,
  // and steps like 1/30 s do not drift); epochs are whole nanoseconds.
  if (dt != run_dt_) {
    run_start_s_ = t_s_;
    run_dt_ = dt;
    run_steps_ = 0;
  }
  ++run_steps_;
  const double t_end_s = run_start_s_ + static_cast<double>(run_steps_) * run_dt_;
  // std::llround's libm call, inline (every step; exact below 2^63 ns, 292 years).
  const std::int64_t t_end = static_cast<std::int64_t>(round_half_away(t_end_s * 1e9));
  while (static_cast<std::int64_t>(next_epoch_) * period_ns_ <= t_end) {
    // Only on epochs (a tenth of the plant's steps at 10 Hz): the AR(1) noise coefficients.
    const double a = config_.noise_correlation_s > 0.0
                         ? std::exp(-static_cast<double>(period_ns_) * 1e-9 / config_.noise_correlation_s)
                         : 0.0;
    const double innovation = std::sqrt(1.0 - a * a);
    const std::int64_t t_epoch = static_cast<std::int64_t>(next_epoch_) * period_ns_;
    ++next_epoch_;
    const double ne = normal(), nn = normal(), nv = normal(), nc = normal();
    if (first_epoch_) {  // start from the stationary distribution
      east_err_m_ = config_.position_noise_m * ne;
      north_err_m_ = config_.position_noise_m * nn;
      first_epoch_ = false;
    } else {
      east_err_m_ = a * east_err_m_ + innovation * config_.position_noise_m * ne;
      north_err_m_ = a * north_err_m_ + innovation * config_.position_noise_m * nn;
    }
    const double t = static_cast<double>(t_epoch) * 1e-9;
    const GpsOutage* outage = outage_at(t);
    if (outage && outage->kind == GpsOutageKind::silent) continue;

    const double s = input.s_m - input.speed_mps * std::max(0.0, t_end_s - static_cast<double>(t_epoch) * 1e-9);
    const LatLon p = route_->position(s);
    GpsFix fix;
    fix.utc_ns = config_.utc_start_ns + t_epoch;
    fix.lat_deg = p.lat_deg + north_err_m_ / kMetersPerDegree;
    fix.lon_deg = p.lon_deg + east_err_m_ / (kMetersPerDegree * std::cos(p.lat_deg * kDegToRad));
    fix.speed_mps = std::max(0.0, input.speed_mps + config_.speed_noise_mps * nv);
    double course = std::fmod(route_->heading_deg(s) + config_.course_noise_deg * nc, 360.0);
    if (course < 0.0) course += 360.0;
    fix.course_deg = course;
    fix.fix_quality = config_.fix_quality;
    fix.satellites = config_.satellites;
    fix.hdop = config_.hdop;
    fix.altitude_m = config_.altitude_m;
    fix.geoid_separation_m = config_.geoid_separation_m;
    if (outage) {  // no_fix
      fix.fix_quality = 0;
      fix.satellites = 0;
      fix.hdop = 99.99;
    }
    out.push_back(fix);
  }
  t_s_ = t_end_s;
}

}  // namespace sail::vehicle_model
