#include "sail/vehicle_model/traffic.hpp"
#include "sail/text/file.hpp"
#include "error_text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string_view>

namespace sail::vehicle_model {

namespace {

constexpr double kPi = std::numbers::pi;
// Braking the models are trusted to handle themselves; beyond it the kinematic
// collision-avoidance term takes over.
constexpr double kCriticalDecel = 3.0;

// Distributions written out so a seed gives the same numbers on every standard library.
double uniform01(std::mt19937_64& rng) {  // [0, 1)
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }
double normal01(std::mt19937_64& rng) {  // Box-Muller, one value per two uniforms
  const double u1 = 1.0 - uniform01(rng);  // (0, 1]
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}
double exponential(std::mt19937_64& rng, double mean) { return -std::log(1.0 - uniform01(rng)) * mean; }

[[noreturn]] void bad(const std::string& key, const std::string& expected, double got) {
  throw std::invalid_argument(key + ": expected " + expected + ", got " + error_number(got));
}
void need_finite(const std::string& key, double x) {
  if (!std::isfinite(x)) bad(key, "a finite number", x);
}
void need_positive(const std::string& key, double x) {
  if (!(std::isfinite(x) && x > 0)) bad(key, "a number > 0", x);
}
void need_non_negative(const std::string& key, double x) {
  if (!(std::isfinite(x) && x >= 0)) bad(key, "a number >= 0", x);
}

// 1 inside [begin, end], raised-cosine ramps of `ramp` outside, 0 beyond.
double envelope(double x, double begin, double end, double ramp) {
  if (x >= begin && x <= end) return 1.0;
  if (ramp <= 0) return 0.0;
  const double d = x < begin ? begin - x : x - end;
  if (d >= ramp) return 0.0;
  return 0.5 * (1.0 + std::cos(kPi * d / ramp));
}

// Advances position and speed by dt at constant acceleration a, stopping at v = 0.
void integrate(Vehicle& veh, double a, double dt) {
  const double v = veh.v;
  const double v_new = v + a * dt;
  if (v_new >= 0) {
    veh.s += v * dt + 0.5 * a * dt * dt;
    veh.v = v_new;
  } else {  // a < 0: stops within the step
    veh.s += 0.5 * v * (v / -a);
    veh.v = 0;
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc{} && p == end;
}

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

[[noreturn]] void line_error(const std::string& name, std::size_t line, const std::string& what) {
  throw std::invalid_argument(name + ":" + std::to_string(line) + ": " + what);
}

// Shared checks of a parsed row: finite, strictly increasing time, non-negative speed.
void check_row(const std::string& name, std::size_t line, const std::vector<double>& t, double ti, double vi) {
  if (!std::isfinite(ti)) line_error(name, line, "expected a finite time, got " + error_number(ti));
  if (!std::isfinite(vi) || vi < 0) line_error(name, line, "expected a speed >= 0 m/s, got " + error_number(vi));
  if (!t.empty() && !(ti > t.back()))
    line_error(name, line, "expected time to increase (previous " + error_number(t.back()) + " s), got " + error_number(ti));
}

// The whole file, at most sail::text::kMaxDocumentBytes (a trace of /dev/zero or a FIFO
// that never ends is refused, not read until memory runs out).
std::istringstream open_or_throw(const std::filesystem::path& path) {
  sail::text::FileText f = sail::text::read_file_capped(path.string());
  if (f.open_failed) throw std::invalid_argument(path.string() + ": cannot open for reading");
  if (!f) throw std::invalid_argument(path.string() + ": " + f.problem);
  return std::istringstream(std::move(f.text));
}

}  // namespace

// ---------------------------------------------------------------------------------------
// WaveField

void WaveFieldConfig::validate(const std::string& where) const {
  need_positive(where + ".free_speed_mps", free_speed_mps);
  if (!(std::isfinite(congested_speed_mps) && congested_speed_mps >= 0 && congested_speed_mps <= free_speed_mps))
    bad(where + ".congested_speed_mps", "a speed in 0.." + error_number(free_speed_mps) + " m/s", congested_speed_mps);
  need_non_negative(where + ".amplitude_mps", amplitude_mps);
  need_positive(where + ".wave_speed_mps", wave_speed_mps);
  need_positive(where + ".period_s", period_s);
  need_finite(where + ".phase_m", phase_m);
  need_finite(where + ".zone_begin_m", zone_begin_m);
  need_finite(where + ".zone_end_m", zone_end_m);
  if (zone_end_m < zone_begin_m) bad(where + ".zone_end_m", ">= zone_begin_m " + error_number(zone_begin_m), zone_end_m);
  need_non_negative(where + ".zone_ramp_m", zone_ramp_m);
  need_finite(where + ".t_on_s", t_on_s);
  need_finite(where + ".t_off_s", t_off_s);
  if (t_off_s < t_on_s) bad(where + ".t_off_s", ">= t_on_s " + error_number(t_on_s), t_off_s);
  need_non_negative(where + ".time_ramp_s", time_ramp_s);
}

WaveField::WaveField(WaveFieldConfig config) : config_(config) {
  config_.validate();
  wave_number_ = 2.0 * kPi / (config_.wave_speed_mps * config_.period_s);
}

double WaveField::speed_mps(double s, double t) const {
  const auto& c = config_;
  const double e = envelope(s, c.zone_begin_m, c.zone_end_m, c.zone_ramp_m) *
                   envelope(t, c.t_on_s, c.t_off_s, c.time_ramp_s);
  if (e <= 0) return c.free_speed_mps;
  const double phase = wave_number_ * (s + c.wave_speed_mps * t + c.phase_m);
  const double zone = std::clamp(c.congested_speed_mps - c.amplitude_mps * std::cos(phase), 0.0, c.free_speed_mps);
  return (1.0 - e) * c.free_speed_mps + e * zone;
}

// ---------------------------------------------------------------------------------------
// SpeedProfile

SpeedProfile::SpeedProfile(std::vector<double> t, std::vector<double> v, bool loop, std::string source)
    : t_(std::move(t)), v_(std::move(v)), loop_(loop), source_(std::move(source)) {
  if (t_.size() != v_.size())
    throw std::invalid_argument(source_ + ": " + std::to_string(t_.size()) + " times but " +
                                std::to_string(v_.size()) + " speeds");
  if (t_.empty()) throw std::invalid_argument(source_ + ": expected at least one sample, got none");
  for (std::size_t i = 0; i < t_.size(); ++i) {
    if (!std::isfinite(t_[i])) bad(source_ + " sample " + std::to_string(i) + " time", "a finite number", t_[i]);
    if (!(std::isfinite(v_[i]) && v_[i] >= 0))
      bad(source_ + " sample " + std::to_string(i) + " speed", "a speed >= 0 m/s", v_[i]);
    if (i > 0 && !(t_[i] > t_[i - 1]))
      bad(source_ + " sample " + std::to_string(i) + " time", "more than the previous " + error_number(t_[i - 1]), t_[i]);
  }
  if (loop_) {
    const double t0 = t_.front();
    for (double& x : t_) x -= t0;
    const double interval = t_.size() > 1 ? t_.back() / static_cast<double>(t_.size() - 1) : 1.0;
    period_ = t_.back() + interval;
    t_.push_back(period_);  // closing interval back to the first speed
    v_.push_back(v_.front());
  }
  cum_.assign(t_.size(), 0.0);
  for (std::size_t i = 1; i < t_.size(); ++i) cum_[i] = cum_[i - 1] + 0.5 * (v_[i - 1] + v_[i]) * (t_[i] - t_[i - 1]);
  distance_per_period_ = loop_ ? cum_.back() : 0.0;
}

std::size_t SpeedProfile::segment(double local_t) const {
  // i with t_[i] <= local_t < t_[i + 1], clamped to the valid segments.
  if (t_.size() < 2) return 0;
  auto it = std::upper_bound(t_.begin(), t_.end(), local_t);
  std::size_t i = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
  return std::min(i, t_.size() - 2);
}

double SpeedProfile::speed_at(double t) const {
  if (t_.empty()) throw std::logic_error("SpeedProfile::speed_at on an empty profile");
  double lt = t;
  if (loop_) lt = t - std::floor(t / period_) * period_;
  if (lt <= t_.front()) return v_.front();
  if (lt >= t_.back()) return v_.back();
  const std::size_t i = segment(lt);
  const double f = (lt - t_[i]) / (t_[i + 1] - t_[i]);
  return v_[i] + f * (v_[i + 1] - v_[i]);
}

double SpeedProfile::accel_at(double t) const {
  if (t_.size() < 2) return 0.0;
  double lt = t;
  if (loop_) lt = t - std::floor(t / period_) * period_;
  if (lt < t_.front() || lt >= t_.back()) return 0.0;
  const std::size_t i = segment(lt);
  return (v_[i + 1] - v_[i]) / (t_[i + 1] - t_[i]);
}

double SpeedProfile::distance_at(double t) const {
  if (t_.empty()) throw std::logic_error("SpeedProfile::distance_at on an empty profile");
  // F: antiderivative with F(t_[0]) = 0, constant speed outside the samples.
  auto F = [&](double lt) {
    if (lt <= t_.front()) return v_.front() * (lt - t_.front());
    if (lt >= t_.back()) return cum_.back() + v_.back() * (lt - t_.back());
    const std::size_t i = segment(lt);
    const double h = lt - t_[i];
    const double slope = (v_[i + 1] - v_[i]) / (t_[i + 1] - t_[i]);
    return cum_[i] + v_[i] * h + 0.5 * slope * h * h;
  };
  if (loop_) {
    const double cycles = std::floor(t / period_);
    const double lt = t - cycles * period_;
    return cycles * distance_per_period_ + F(lt);  // F(0) = 0: t_[0] = 0
  }
  return F(t) - F(0.0);
}

SpeedProfile parse_profile_csv(std::istream& in, const std::string& name) {
  std::vector<double> t, v;
  std::string raw;
  std::size_t line = 0;
  bool seen_content = false;
  while (std::getline(in, raw)) {
    ++line;
    const std::string_view s = trim(raw);
    if (s.empty() || s.front() == '#') continue;
    const auto fields = split_commas(s);
    const bool first = !seen_content;
    seen_content = true;
    if (first && fields.size() == 2 && trim(fields[0]) == "t" && trim(fields[1]) == "speed_mps") continue;
    if (fields.size() != 2)
      line_error(name, line, "expected 2 comma-separated fields t,speed_mps, got " + std::to_string(fields.size()));
    double ti = 0, vi = 0;
    if (!parse_double(fields[0], ti))
      line_error(name, line, "expected a time in s in field 1, got '" + std::string(trim(fields[0])) + "'");
    if (!parse_double(fields[1], vi))
      line_error(name, line, "expected a speed in m/s in field 2, got '" + std::string(trim(fields[1])) + "'");
    check_row(name, line, t, ti, vi);
    t.push_back(ti);
    v.push_back(vi);
  }
  if (t.empty()) throw std::invalid_argument(name + ": expected at least one row t,speed_mps, got none");
  return SpeedProfile(std::move(t), std::move(v), false, name);
}

SpeedProfile load_profile_csv(const std::filesystem::path& path) {
  auto in = open_or_throw(path);
  return parse_profile_csv(in, path.string());
}

SpeedProfile parse_trace_csv(std::istream& in, const std::string& name) {
  std::vector<double> t, v;
  std::string raw;
  std::size_t line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string_view s = trim(raw);
    if (s.empty()) continue;
    const auto fields = split_commas(s);
    if (fields.size() < 4)
      line_error(name, line, "expected at least 4 comma-separated columns (1: time s, 4: speed m/s), got " +
                                 std::to_string(fields.size()));
    double ti = 0, vi = 0;
    if (!parse_double(fields[0], ti))
      line_error(name, line, "expected a time in s in column 1, got '" + std::string(trim(fields[0])) + "'");
    if (!parse_double(fields[3], vi))
      line_error(name, line, "expected a speed in m/s in column 4, got '" + std::string(trim(fields[3])) + "'");
    check_row(name, line, t, ti, vi);
    t.push_back(ti);
    v.push_back(vi);
  }
  if (t.empty()) throw std::invalid_argument(name + ": expected trace rows, got none");
  return SpeedProfile(std::move(t), std::move(v), true, name);
}

SpeedProfile load_trace_csv(const std::filesystem::path& path) {
  auto in = open_or_throw(path);
  return parse_trace_csv(in, path.string());
}

// ---------------------------------------------------------------------------------------
// TrafficConfig

void TrafficConfig::validate() const {
  if (vehicles_ahead < 0) bad("traffic.vehicles_ahead", "an integer >= 0", vehicles_ahead);
  if (vehicles_behind < 0) bad("traffic.vehicles_behind", "an integer >= 0", vehicles_behind);
  if (head.kind == HeadKind::waves) {
    head.waves.validate("traffic.head.waves");
  } else if (head.profile.empty()) {
    throw std::invalid_argument("traffic.head.profile: expected a speed profile (file or trace) for the profile head, got none");
  }
  need_non_negative("traffic.head.track_gain_per_s", head.track_gain_per_s);
  need_positive("traffic.head.max_accel_mps2", head.max_accel_mps2);
  need_positive("traffic.head.max_decel_mps2", head.max_decel_mps2);

  const auto& i = driver.idm;
  need_positive("traffic.idm.v0_mps", i.v0_mps);
  need_non_negative("traffic.idm.time_headway_s", i.time_headway_s);
  need_positive("traffic.idm.max_accel_mps2", i.max_accel_mps2);
  need_positive("traffic.idm.comfort_decel_mps2", i.comfort_decel_mps2);
  need_non_negative("traffic.idm.min_gap_m", i.min_gap_m);
  need_positive("traffic.idm.delta", i.delta);
  const auto& l = driver.linear;
  need_non_negative("traffic.linear.k1", l.k1);
  need_non_negative("traffic.linear.k2", l.k2);
  need_non_negative("traffic.linear.tau_s", l.tau_s);
  need_non_negative("traffic.linear.min_gap_m", l.min_gap_m);
  need_positive("traffic.linear.v0_mps", l.v0_mps);
  need_non_negative("traffic.linear.k_free", l.k_free);
  need_positive("traffic.linear.max_accel_mps2", l.max_accel_mps2);
  need_positive("traffic.linear.max_decel_mps2", l.max_decel_mps2);

  if (!(std::isfinite(driver_variation) && driver_variation >= 0 && driver_variation <= 0.45))
    bad("traffic.driver_variation", "a relative standard deviation in 0..0.45", driver_variation);
  need_positive("traffic.vehicle_length_m", vehicle_length_m);
  need_positive("traffic.ego_length_m", ego_length_m);
  need_positive("traffic.min_gap_m", min_gap_m);
  need_positive("traffic.emergency_decel_mps2", emergency_decel_mps2);
  need_positive("traffic.max_substep_s", max_substep_s);
  need_non_negative("traffic.initial_time_gap_s", initial_time_gap_s);

  const auto& c = cut_in;
  need_non_negative("traffic.cut_in.rate_per_min", c.rate_per_min);
  need_non_negative("traffic.cut_in.min_time_gap_s", c.min_time_gap_s);
  need_non_negative("traffic.cut_in.min_gap_m", c.min_gap_m);
  need_non_negative("traffic.cut_in.dwell_s", c.dwell_s);
  need_non_negative("traffic.cut_in.min_interval_s", c.min_interval_s);
  if (c.max_count < 0) bad("traffic.cut_in.max_count", "an integer >= 0", c.max_count);
  need_non_negative("traffic.cut_in.min_rear_gap_m", c.min_rear_gap_m);
  need_non_negative("traffic.cut_in.min_rear_time_gap_s", c.min_rear_time_gap_s);
  need_non_negative("traffic.cut_in.min_front_gap_m", c.min_front_gap_m);
  if (c.min_rear_gap_m < min_gap_m) bad("traffic.cut_in.min_rear_gap_m", ">= traffic.min_gap_m " + error_number(min_gap_m), c.min_rear_gap_m);
  if (c.min_front_gap_m < min_gap_m)
    bad("traffic.cut_in.min_front_gap_m", ">= traffic.min_gap_m " + error_number(min_gap_m), c.min_front_gap_m);
  need_non_negative("traffic.lead_gap_m", lead_gap_m);
  need_non_negative("traffic.lead_gap_s", lead_gap_s);
  if (!lead_script.empty() && vehicles_ahead == 0)
    throw std::invalid_argument("traffic.lead_script: needs a vehicle ahead of the ego (vehicles_ahead >= 1)");
  for (std::size_t k = 0; k < scripted_cut_ins.size(); ++k) {
    const auto& x = scripted_cut_ins[k];
    const std::string key = "traffic.scripted_cut_ins[" + std::to_string(k) + "]";
    need_non_negative(key + ".t_s", x.t_s);
    if (!(std::isfinite(x.gap_m) && x.gap_m >= min_gap_m)) bad(key + ".gap_m", ">= traffic.min_gap_m " + error_number(min_gap_m), x.gap_m);
    need_finite(key + ".relative_speed_mps", x.relative_speed_mps);
  }
}

// ---------------------------------------------------------------------------------------
// Traffic

FollowerParams Traffic::draw_driver() {
  const double sd = config_.driver_variation;
  auto factor = [&] { return 1.0 + sd * std::clamp(normal01(rng_), -2.0, 2.0); };
  FollowerParams d = config_.driver;
  // Every draw is made whichever model is used, so the sequence depends on the seed only.
  d.idm.v0_mps *= factor();
  d.idm.time_headway_s *= factor();
  d.idm.max_accel_mps2 *= factor();
  d.idm.comfort_decel_mps2 *= factor();
  d.idm.min_gap_m *= factor();
  d.linear.k1 *= factor();
  d.linear.k2 *= factor();
  d.linear.tau_s *= factor();
  d.linear.min_gap_m *= factor();
  d.linear.v0_mps *= factor();
  d.linear.k_free *= factor();
  return d;
}

double Traffic::equilibrium_gap(const FollowerParams& d, double v) const {
  const double floor = std::max(config_.min_gap_m, 1.0);
  if (config_.initial_time_gap_s > 0) {
    const double jam = d.model == FollowerModel::idm ? d.idm.min_gap_m : d.linear.min_gap_m;
    return std::max({config_.initial_time_gap_s * v, jam, floor});
  }
  double gap = 0;
  if (d.model == FollowerModel::idm) {
    const auto& p = d.idm;
    const double r = std::pow(std::min(v / p.v0_mps, 1.0), p.delta);
    gap = (p.min_gap_m + v * p.time_headway_s) / std::sqrt(std::max(1.0 - r, 0.1));
  } else {
    const auto& p = d.linear;
    gap = p.min_gap_m + p.tau_s * v;
  }
  return std::max(gap, floor);
}

double Traffic::model_accel(const Vehicle& self, double gap, double leader_v, double leader_a) const {
  const double v = self.v;
  double a = 0;
  if (self.driver.model == FollowerModel::idm) {
    const auto& p = self.driver.idm;
    const double r = v / p.v0_mps;
    double free = 0;
    if (p.delta == 4.0) {
      const double r2 = r * r;
      free = r2 * r2;
    } else {
      free = std::pow(r, p.delta);
    }
    const double dv = v - leader_v;
    const double s_star =
        p.min_gap_m + std::max(0.0, v * p.time_headway_s + v * dv / (2.0 * std::sqrt(p.max_accel_mps2 * p.comfort_decel_mps2)));
    const double q = s_star / std::max(gap, 0.01);
    a = p.max_accel_mps2 * (1.0 - free - q * q);
  } else {
    const auto& p = self.driver.linear;
    const double a_cf = p.k1 * (gap - p.min_gap_m - p.tau_s * v) + p.k2 * (leader_v - v);
    const double a_free = p.k_free * (p.v0_mps - v);
    a = std::clamp(std::min(a_cf, a_free), -p.max_decel_mps2, p.max_accel_mps2);
  }
  // Collision avoidance (the driver taking over): match the leader's speed before an aim
  // point half the jam distance behind it if it holds its speed, or stop there if it
  // keeps braking to a standstill at its current deceleration. Used when the model
  // brakes less and either that takes more than kCriticalDecel or the gap is already
  // inside the jam distance.
  const double jam = self.driver.model == FollowerModel::idm ? self.driver.idm.min_gap_m : self.driver.linear.min_gap_m;
  const double aim = std::max(0.5 * jam, config_.min_gap_m + 0.25);
  const double room = std::max(gap - aim, 0.05);
  double a_need = 0;
  const double closing = v - leader_v;
  if (closing > 0) a_need = -closing * closing / (2.0 * room);
  if (leader_a < -0.5) {
    const double leader_stop = leader_v * leader_v / (2.0 * -leader_a);
    a_need = std::min(a_need, -v * v / (2.0 * (room + leader_stop)));
  }
  if (a_need < a && (a_need < -kCriticalDecel || gap < jam)) a = a_need;
  return std::max(a, -config_.emergency_decel_mps2);
}

Traffic::Traffic(TrafficConfig config, const EgoState& ego) : config_(std::move(config)), rng_(config_.seed) {
  config_.validate();
  if (config_.head.kind == HeadKind::waves) field_.emplace(config_.head.waves);
  const auto n_ahead = static_cast<std::size_t>(config_.vehicles_ahead);
  const auto n_behind = static_cast<std::size_t>(config_.vehicles_behind);
  vehicles_.resize(n_ahead + n_behind);
  ego_index_ = n_ahead;
  const double v0 = std::max(ego.v, 0.0);

  // Ahead: from the pilot outwards; each gap is its follower's equilibrium gap.
  double follower_front = ego.s;
  FollowerParams follower_driver = config_.driver;  // the ego's gap uses the nominal driver
  for (std::size_t k = 0; k < n_ahead; ++k) {
    Vehicle& veh = vehicles_[n_ahead - 1 - k];
    veh.driver = draw_driver();
    veh.id = next_id_++;
    veh.length = config_.vehicle_length_m;
    veh.pilot = k == 0;
    veh.role = k + 1 == n_ahead ? VehicleRole::head : VehicleRole::follower;
    veh.v = v0;
    const double gap = k == 0 && config_.lead_gap_m + config_.lead_gap_s > 0
                           ? std::max(config_.lead_gap_m + config_.lead_gap_s * v0, config_.min_gap_m)
                           : equilibrium_gap(follower_driver, v0);
    veh.s = follower_front + gap + veh.length;
    follower_front = veh.s;
    follower_driver = veh.driver;
  }
  // Behind: the first follows the ego.
  double leader_rear = ego.s - config_.ego_length_m;
  for (std::size_t k = 0; k < n_behind; ++k) {
    Vehicle& veh = vehicles_[n_ahead + k];
    veh.driver = draw_driver();
    veh.id = next_id_++;
    veh.length = config_.vehicle_length_m;
    veh.role = VehicleRole::follower;
    veh.v = v0;
    veh.s = leader_rear - equilibrium_gap(veh.driver, v0);
    leader_rear = veh.s - veh.length;
  }
  if (n_ahead > 0 && config_.head.kind == HeadKind::profile) {
    Vehicle& head = vehicles_.front();
    head_s0_ = head.s;
    head.v = config_.head.profile.speed_at(0.0);
    head.a = config_.head.profile.accel_at(0.0);
  }
  if (n_ahead > 0 && !config_.lead_script.empty()) {
    Vehicle& lead = vehicles_[n_ahead - 1];
    lead.script = static_cast<int>(scripts_.size());
    scripts_.push_back(config_.lead_script);
    lead.v = config_.lead_script.speed_at(0.0);
    lead.a = config_.lead_script.accel_at(0.0);
  }
  scripted_ = config_.scripted_cut_ins;
  std::stable_sort(scripted_.begin(), scripted_.end(), [](const ScriptedCutIn& a, const ScriptedCutIn& b) { return a.t_s < b.t_s; });
  accel_.resize(vehicles_.size());
  if (config_.cut_in.rate_per_min > 0) exposure_target_s_ = exponential(rng_, 60.0 / config_.cut_in.rate_per_min);
}

const std::vector<Vehicle>& Traffic::step(double dt, const EgoState& ego) {
  if (!(std::isfinite(dt) && dt > 0)) throw std::invalid_argument("Traffic::step: expected dt > 0 s, got " + error_number(dt));
  const double n = std::ceil(dt / config_.max_substep_s - 1e-9);
  const int substeps = std::max(1, static_cast<int>(n));
  const double h = dt / substeps;
  for (int k = 0; k < substeps; ++k) substep(h, ego);
  scripted_cut_in(ego);
  consider_cut_in(dt, ego);
  return vehicles_;
}

void Traffic::substep(double dt, const EgoState& ego) {
  const std::size_t n = vehicles_.size();
  const bool has_head = ego_index_ > 0;
  const double ego_rear = ego.s - config_.ego_length_m;
  const double ego_v = std::max(ego.v, 0.0);
  const double t_new = t_ + dt;

  // 1. Accelerations, all from the state at the start of the sub-step.
  for (std::size_t i = 0; i < n; ++i) {
    const Vehicle& veh = vehicles_[i];
    if (veh.script >= 0) continue;  // its profile moves it
    if (i == 0 && has_head) {
      if (config_.head.kind == HeadKind::waves) {
        const auto& h = config_.head;
        accel_[i] = std::clamp(h.track_gain_per_s * (field_->speed_mps(veh.s, t_) - veh.v), -h.max_decel_mps2, h.max_accel_mps2);
      }
      continue;
    }
    const bool follows_ego = i == ego_index_;
    const double leader_rear = follows_ego ? ego_rear : vehicles_[i - 1].s - vehicles_[i - 1].length;
    const double leader_v = follows_ego ? ego_v : vehicles_[i - 1].v;
    const double leader_a = follows_ego ? ego.a : vehicles_[i - 1].a;
    accel_[i] = model_accel(veh, leader_rear - veh.s, leader_v, leader_a);
  }

  // 2. Exact integration for constant acceleration; the head in profile mode replays
  // its profile exactly.
  s_start_.resize(n);
  v_start_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Vehicle& veh = vehicles_[i];
    const double v_old = veh.v;
    s_start_[i] = veh.s;
    v_start_[i] = veh.v;
    if (veh.script >= 0) {
      const SpeedProfile& p = scripts_[static_cast<std::size_t>(veh.script)];
      veh.s += p.distance_at(t_new) - p.distance_at(t_);
      veh.v = p.speed_at(t_new);
    } else if (i == 0 && has_head && config_.head.kind == HeadKind::profile) {
      veh.s = head_s0_ + config_.head.profile.distance_at(t_new);
      veh.v = config_.head.profile.speed_at(t_new);
    } else {
      integrate(veh, accel_[i], dt);
    }
    veh.a = (veh.v - v_old) / dt;
  }

  // 3. The gap floor, front to back (leaders already moved; they never move back).
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0 && has_head) continue;
    Vehicle& veh = vehicles_[i];
    const bool follows_ego = i == ego_index_;
    const double leader_rear = follows_ego ? ego_rear : vehicles_[i - 1].s - vehicles_[i - 1].length;
    const double leader_v = follows_ego ? ego_v : vehicles_[i - 1].v;
    const double limit = leader_rear - config_.min_gap_m;
    if (veh.s > limit) {
      veh.s = std::max(limit, s_start_[i]);  // the leader never moves back: limit >= start
      veh.v = std::min(veh.v, leader_v);
      veh.a = (veh.v - v_start_[i]) / dt;
    }
  }
  t_ = t_new;
}

void Traffic::consider_cut_in(double dt, const EgoState& ego) {
  const auto& c = config_.cut_in;
  if (c.rate_per_min <= 0 || static_cast<int>(cut_ins_.size()) >= c.max_count || ego_index_ == 0) return;
  const Vehicle& leader = vehicles_[ego_index_ - 1];
  const double gap = leader.s - leader.length - ego.s;
  const double time_gap = ego.v > 0.1 ? gap / ego.v : std::numeric_limits<double>::infinity();
  if (!(gap > c.min_gap_m && time_gap > c.min_time_gap_s)) {
    qualifying_s_ = 0;
    return;
  }
  const double before = qualifying_s_;
  qualifying_s_ += dt;
  if (qualifying_s_ < c.dwell_s) return;
  if (t_ - last_cut_in_t_ < c.min_interval_s) return;
  exposure_s_ += std::min(dt, qualifying_s_ - std::max(before, c.dwell_s));
  if (exposure_s_ < exposure_target_s_) return;

  const double length = config_.vehicle_length_m;
  const double free = gap - length;
  const double rear_min = std::max(c.min_rear_gap_m, c.min_rear_time_gap_s * std::max(ego.v, 0.0));
  const double front_min = c.min_front_gap_m;
  if (free < rear_min + front_min) return;  // does not fit: try again on the next step
  const double fraction = uniform(rng_, 0.35, 0.65);
  const double rear = std::clamp(fraction * free, rear_min, free - front_min);
  Vehicle veh;
  veh.id = next_id_++;
  veh.role = VehicleRole::cut_in;
  veh.length = length;
  veh.s = ego.s + rear + length;
  veh.v = std::max(0.0, leader.v + uniform(rng_, -0.5, 1.5));
  veh.a = 0;
  veh.driver = draw_driver();
  CutInEvent ev{t_, veh.id, gap, rear, free - rear};
  vehicles_.insert(vehicles_.begin() + static_cast<std::ptrdiff_t>(ego_index_), veh);
  ++ego_index_;
  accel_.resize(vehicles_.size());
  cut_ins_.push_back(ev);
  last_cut_in_t_ = t_;
  qualifying_s_ = 0;
  exposure_s_ = 0;
  exposure_target_s_ = exponential(rng_, 60.0 / c.rate_per_min);
}

void Traffic::scripted_cut_in(const EgoState& ego) {
  while (scripted_next_ < scripted_.size() && scripted_[scripted_next_].t_s <= t_ + 1e-9) {
    const ScriptedCutIn& x = scripted_[scripted_next_++];
    const double length = config_.vehicle_length_m;
    const double v = std::max(0.0, ego.v + x.relative_speed_mps);
    double old_gap = std::numeric_limits<double>::infinity();
    if (ego_index_ > 0) {
      const Vehicle& leader = vehicles_[ego_index_ - 1];
      old_gap = leader.s - leader.length - ego.s;
      if (old_gap - x.gap_m - length < config_.cut_in.min_front_gap_m)
        throw std::runtime_error("scripted cut-in at " + error_number(t_) + " s: a vehicle " + error_number(x.gap_m) +
                                 " m ahead of the ego does not fit before its leader " + error_number(old_gap) +
                                 " m ahead (needs " + error_number(config_.cut_in.min_front_gap_m) + " m in front)");
    }
    Vehicle veh;
    veh.id = next_id_++;
    veh.role = VehicleRole::cut_in;
    veh.length = length;
    veh.s = ego.s + x.gap_m + length;
    veh.v = v;
    veh.a = 0;
    veh.driver = config_.driver;
    veh.script = static_cast<int>(scripts_.size());
    scripts_.push_back(SpeedProfile({t_}, {v}, false, "scripted cut-in"));
    vehicles_.insert(vehicles_.begin() + static_cast<std::ptrdiff_t>(ego_index_), veh);
    ++ego_index_;
    accel_.resize(vehicles_.size());
    cut_ins_.push_back(CutInEvent{t_, veh.id, old_gap, x.gap_m, old_gap - x.gap_m - length});
  }
}

std::optional<LeaderInfo> Traffic::leader_of_ego(const EgoState& ego) const {
  if (ego_index_ == 0) return std::nullopt;
  const Vehicle& l = vehicles_[ego_index_ - 1];
  return LeaderInfo{l.id, l.s - l.length - ego.s, l.v, l.a};
}

const Vehicle* Traffic::pilot() const {
  // Asked every plant step; the pilot's index moves only when a cut-in inserts a vehicle.
  if (pilot_index_ < vehicles_.size() && vehicles_[pilot_index_].pilot) return &vehicles_[pilot_index_];
  for (std::size_t i = 0; i < vehicles_.size(); ++i)
    if (vehicles_[i].pilot) {
      pilot_index_ = i;
      return &vehicles_[i];
    }
  return nullptr;
}

}  // namespace sail::vehicle_model
