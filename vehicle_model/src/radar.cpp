#include "sail/vehicle_model/radar.hpp"

#include "error_text.hpp"
#include "round_half_away.hpp"
#include "small_sort.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sail::vehicle_model {

namespace {

double uniform01(NoiseRng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }  // [0, 1)
double uniform(NoiseRng& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

double quantise(double x, double res, double lo, double hi) { return std::clamp(round_half_away(x / res), lo / res, hi / res) * res; }

void need(bool ok, const std::string& key, const std::string& expected, double got) {
  if (!ok) throw std::invalid_argument(key + ": expected " + expected + ", got " + error_number(got));
}

}  // namespace

void RadarConfig::validate() const {
  const std::string k = "radar.";
  need(std::isfinite(max_range_m) && max_range_m > 0 && max_range_m <= 251, k + "max_range_m", "a range in (0, 251] m",
       max_range_m);
  need(std::isfinite(long_noise_sd_m) && long_noise_sd_m >= 0, k + "long_noise_sd_m", "a number >= 0", long_noise_sd_m);
  need(std::isfinite(lat_noise_sd_m) && lat_noise_sd_m >= 0, k + "lat_noise_sd_m", "a number >= 0", lat_noise_sd_m);
  need(std::isfinite(rel_speed_noise_sd_mps) && rel_speed_noise_sd_mps >= 0, k + "rel_speed_noise_sd_mps", "a number >= 0",
       rel_speed_noise_sd_mps);
  need(std::isfinite(lead_lat_limit_m) && lead_lat_limit_m >= 0 && lead_lat_limit_m <= 0.48, k + "lead_lat_limit_m",
       "a distance in 0..0.48 m (can_to_ros accepts |lat| <= 0.5)", lead_lat_limit_m);
  need(std::isfinite(dropout_probability) && dropout_probability >= 0 && dropout_probability <= 1,
       k + "dropout_probability", "a probability in 0..1", dropout_probability);
  for (std::size_t i = 0; i < outages.size(); ++i) {
    const auto& w = outages[i];
    const std::string key = k + "outages[" + std::to_string(i) + "]";
    need(std::isfinite(w.t_begin), key + ".t_begin", "a finite time in s", w.t_begin);
    need(std::isfinite(w.t_end) && w.t_end >= w.t_begin, key + ".t_end", ">= t_begin " + error_number(w.t_begin), w.t_end);
  }
  need(clutter_count >= 0 && clutter_count < kRadarTracks, k + "clutter_count", "an integer in 0..15", clutter_count);
  need(std::isfinite(clutter_min_lat_m) && clutter_min_lat_m >= 0, k + "clutter_min_lat_m", "a distance >= 0 m",
       clutter_min_lat_m);
  need(std::isfinite(clutter_max_lat_m) && clutter_max_lat_m >= clutter_min_lat_m && clutter_max_lat_m <= 40,
       k + "clutter_max_lat_m", "a distance in clutter_min_lat_m..40 m", clutter_max_lat_m);
  need(std::isfinite(clutter_min_long_m) && clutter_min_long_m >= 0 && clutter_min_long_m < max_range_m,
       k + "clutter_min_long_m", "a distance in [0, max_range_m)", clutter_min_long_m);
}

RadarScene radar_scene(const Traffic& traffic, const EgoState& ego, int beyond_lead) {
  RadarScene scene;
  radar_scene(traffic, ego, scene, beyond_lead);
  return scene;
}

void radar_scene(const Traffic& traffic, const EgoState& ego, RadarScene& scene, int beyond_lead) {
  scene.ego_speed_mps = ego.v;
  scene.lead.reset();
  scene.others.clear();
  const auto leader = traffic.leader_of_ego(ego);
  if (!leader) return;
  scene.lead = RadarObject{leader->id, leader->gap_m, 0.0, leader->speed_mps - ego.v};
  const auto& vehicles = traffic.vehicles();
  const std::size_t lead_index = traffic.ego_index() - 1;
  for (int k = 1; k <= beyond_lead && static_cast<std::size_t>(k) <= lead_index; ++k) {
    const Vehicle& v = vehicles[lead_index - static_cast<std::size_t>(k)];
    scene.others.push_back(RadarObject{v.id, v.s - v.length - ego.s, 0.0, v.v - ego.v});
  }
}

Radar::Radar(RadarConfig config) : config_(std::move(config)), rng_(config_.seed) {
  config_.validate();
  clutter_.resize(static_cast<std::size_t>(config_.clutter_count));
  for (auto& c : clutter_) respawn(c, config_.clutter_min_long_m, config_.max_range_m);
}

double Radar::normal() { return normal_(rng_); }

void Radar::respawn(Clutter& c, double lo, double hi) {
  c.id = next_clutter_id_--;
  c.long_dist_m = uniform(rng_, lo, hi);
  const double side = uniform01(rng_) < 0.5 ? -1.0 : 1.0;
  c.lat_dist_m = side * uniform(rng_, config_.clutter_min_lat_m, config_.clutter_max_lat_m);
}

RadarOutput Radar::step(double t, double dt, const RadarScene& scene) {
  RadarOutput out;
  step(t, dt, scene, out);
  return out;
}

void Radar::step(double t, double dt, const RadarScene& scene, RadarOutput& out) {
  if (!(std::isfinite(dt) && dt >= 0)) throw std::invalid_argument("Radar::step: expected dt >= 0 s, got " + error_number(dt));
  // Back to a default output in place: only the tracks that were valid hold anything (the
  // plant updates one 650-byte output 20 times a second; building and copying a new one
  // was most of the cost outside the measurement itself).
  for (auto& tr : out.tracks)
    if (tr.valid) tr = RadarTrack{};
  out.lead_distance_m = kRadarNoLeadDistance;
  out.lead_track = -1;
  out.outage = false;
  out.lead_dropped = false;
  const double ego_v = std::max(scene.ego_speed_mps, 0.0);

  // Clutter moves past at the ego's speed whether or not the radar can report it.
  for (auto& c : clutter_) {
    c.long_dist_m -= ego_v * dt;
    if (c.long_dist_m < config_.clutter_min_long_m || c.long_dist_m > config_.max_range_m)
      respawn(c, 0.5 * config_.max_range_m, config_.max_range_m);
  }

  for (const auto& w : config_.outages)
    if (t >= w.t_begin && t < w.t_end) out.outage = true;
  if (out.outage) {
    slot_used_.fill(false);  // everything comes back as a new track
    return;
  }

  visible_.clear();
  auto observe = [&](const RadarObject& o, bool lead) {
    // One dropout draw per object and update, whether or not it is in range.
    const bool dropped = uniform01(rng_) < config_.dropout_probability;
    if (o.long_dist_m > config_.max_range_m) return;
    if (!lead && (o.long_dist_m < 0 || o.lat_dist_m < kRadarLatMin || o.lat_dist_m > kRadarLatMax)) return;
    if (dropped) {
      if (lead) out.lead_dropped = true;
      return;
    }
    double lng = o.long_dist_m + config_.long_noise_sd_m * normal();
    double lat = o.lat_dist_m + config_.lat_noise_sd_m * normal();
    const double rel = o.rel_speed_mps + config_.rel_speed_noise_sd_mps * normal();
    if (lead) lat = std::clamp(lat, o.lat_dist_m - config_.lead_lat_limit_m, o.lat_dist_m + config_.lead_lat_limit_m);
    lng = quantise(std::max(lng, 0.0), kRadarLongRes, 0.0, config_.max_range_m + 1.0);
    visible_.push_back({o.id, lng, quantise(lat, kRadarLatRes, kRadarLatMin, kRadarLatMax),
                        quantise(rel, kRadarRelSpeedRes, kRadarRelMin, kRadarRelMax), lead});
  };
  if (scene.lead) observe(*scene.lead, true);
  for (const auto& o : scene.others) observe(o, false);
  for (const auto& c : clutter_) {
    const double lat = c.lat_dist_m + config_.lat_noise_sd_m * normal();
    const double lng = c.long_dist_m + config_.long_noise_sd_m * normal();
    const double rel = -ego_v + config_.rel_speed_noise_sd_mps * normal();
    visible_.push_back({c.id, quantise(std::max(lng, 0.0), kRadarLongRes, 0.0, kRadarLongMax),
                        quantise(lat, kRadarLatRes, kRadarLatMin, kRadarLatMax),
                        quantise(rel, kRadarRelSpeedRes, kRadarRelMin, kRadarRelMax), false});
  }
  // At most 16: the lead first, then the nearest.
  small_stable_sort(visible_.begin(), visible_.end(), [](const Measurement& a, const Measurement& b) {
    if (a.lead != b.lead) return a.lead;
    return a.long_dist_m < b.long_dist_m;
  });
  if (visible_.size() > static_cast<std::size_t>(kRadarTracks)) visible_.resize(kRadarTracks);

  // Keep each object on its track; free the tracks of objects not seen.
  for (int k = 0; k < kRadarTracks; ++k) {
    if (!slot_used_[k]) continue;
    const bool seen = std::any_of(visible_.begin(), visible_.end(), [&](const Measurement& m) { return m.id == slot_id_[k]; });
    if (!seen) slot_used_[k] = false;
  }
  for (const auto& m : visible_) {
    int slot = -1;
    bool fresh = false;
    for (int k = 0; k < kRadarTracks && slot < 0; ++k)
      if (slot_used_[k] && slot_id_[k] == m.id) slot = k;
    if (slot < 0) {
      for (int k = 0; k < kRadarTracks && slot < 0; ++k)
        if (!slot_used_[k]) slot = k;
      fresh = true;
      slot_used_[slot] = true;
      slot_id_[slot] = m.id;
    }
    RadarTrack& tr = out.tracks[slot];
    tr.valid = true;
    tr.long_dist_m = m.long_dist_m;
    tr.lat_dist_m = m.lat_dist_m;
    tr.rel_speed_mps = m.rel_speed_mps;
    tr.new_track = fresh;
    tr.object_id = m.id;
    if (m.lead) {
      out.lead_track = slot;
      out.lead_distance_m = std::min(static_cast<int>(round_half_away(m.long_dist_m)), kRadarNoLeadDistance - 1);
    }
  }
}

}  // namespace sail::vehicle_model
