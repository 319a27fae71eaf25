// The RAV4's radar as the firmware sees it: the DSU's lead distance (DSU_CRUISE
// LEAD_DISTANCE, whole metres, 252 = no lead) and the 16 TRACK_A tracks of the radar
// bus (long dist 0.01 m, lat dist 0.04 m, rel speed 0.025 m/s, valid, new track), with
// Gaussian noise, quantisation, random dropouts and scenario outage windows, seeded.
// Values are SI; encoding them into frames is the CAN emitter's job.
//
// The lead's track and LEAD_DISTANCE come from the same noisy range measurement, so the
// lead track is always within 0.5 m of LEAD_DISTANCE and |lat| <= lead_lat_limit_m:
// can_to_ros' rule (the track within 1 m of LEAD_DISTANCE, |lateral| <= 0.5 m, < 252 m)
// finds it. Other objects (vehicles beyond the lead, roadside clutter) take other tracks.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "sail/vehicle_model/noise.hpp"
#include "sail/vehicle_model/traffic.hpp"

namespace sail::vehicle_model {

inline constexpr int kRadarNoLeadDistance = 252;  // DSU_CRUISE LEAD_DISTANCE when there is no lead
inline constexpr int kRadarTracks = 16;           // TRACK_A_0 .. TRACK_A_15
// Signal resolutions and the ranges their raw bits can carry (toyota_rav4_tss2.dbc).
inline constexpr double kRadarLongRes = 0.01, kRadarLatRes = 0.04, kRadarRelSpeedRes = 0.025;
inline constexpr double kRadarLongMax = 327.67;                        // 15 bits unsigned
inline constexpr double kRadarLatMin = -40.96, kRadarLatMax = 40.92;   // 11 bits signed
inline constexpr double kRadarRelMin = -51.2, kRadarRelMax = 51.175;   // 12 bits signed
// An empty track slot reports its LONG_DIST at the top of the range, like the car.
inline constexpr double kRadarNoTrackLongDist = kRadarLongMax;

// Something in front of the radar (at the ego's front bumper), true values.
struct RadarObject {
  int id = 0;                 // stable while it is the same object (vehicle id)
  double long_dist_m = 0;     // ahead, m
  double lat_dist_m = 0;      // left positive, m
  double rel_speed_mps = 0;   // object speed - ego speed
};

struct RadarScene {
  std::optional<RadarObject> lead;  // the in-lane vehicle the DSU reports
  std::vector<RadarObject> others;  // other vehicles the radar also tracks
  double ego_speed_mps = 0;         // moves the roadside clutter
};

// The lead (gap, relative speed, lateral 0) and the next `beyond_lead` vehicles ahead
// of it in the lane (lateral 0, at their bumper distances).
RadarScene radar_scene(const Traffic& traffic, const EgoState& ego, int beyond_lead = 1);
// The same into `scene`, reusing its storage.
void radar_scene(const Traffic& traffic, const EgoState& ego, RadarScene& scene, int beyond_lead = 1);

struct RadarTrack {
  bool valid = false;
  double long_dist_m = kRadarNoTrackLongDist;
  double lat_dist_m = 0;
  double rel_speed_mps = 0;
  bool new_track = false;  // first update of this object on this track
  int object_id = 0;       // ground truth for tests and logs (not on the bus)
};

struct RadarOutput {
  int lead_distance_m = kRadarNoLeadDistance;  // whole metres, 252 = none
  int lead_track = -1;                         // index of the lead's track, -1 = none
  bool outage = false;                         // inside a scenario outage window
  bool lead_dropped = false;                   // a lead in range was lost this update
  std::array<RadarTrack, kRadarTracks> tracks{};
  std::optional<double> lead_distance() const {
    if (lead_distance_m == kRadarNoLeadDistance) return std::nullopt;
    return static_cast<double>(lead_distance_m);
  }
};

struct RadarWindow {
  double t_begin = 0, t_end = 0;  // [t_begin, t_end)
};

struct RadarConfig {
  std::uint64_t seed = 1;
  double max_range_m = 200.0;  // leads beyond it are not reported (at most 251)
  double long_noise_sd_m = 0.10;
  double lat_noise_sd_m = 0.05;
  double rel_speed_noise_sd_mps = 0.05;
  double lead_lat_limit_m = 0.40;  // the lead's lateral noise is clamped to this (<= 0.48)
  // Each scene object is independently missed with this probability on each update
  // (a missed lead: LEAD_DISTANCE 252 and its track invalid; it returns as a new track).
  double dropout_probability = 0.0;
  std::vector<RadarWindow> outages;  // nothing at all is reported inside these
  // Stationary roadside returns (guard rails, signs), beside the lane, moving past at
  // the ego's speed and respawning far ahead.
  int clutter_count = 2;
  double clutter_min_lat_m = 2.5, clutter_max_lat_m = 8.0;
  double clutter_min_long_m = 5.0;
  void validate() const;  // throws std::invalid_argument naming the key
};

class Radar {
 public:
  explicit Radar(RadarConfig config);  // validates
  // One radar update at time t, dt (>= 0) after the previous one.
  RadarOutput step(double t, double dt, const RadarScene& scene);
  // The same, into `out` (an output of this radar's previous update, or a default one).
  void step(double t, double dt, const RadarScene& scene, RadarOutput& out);
  const RadarConfig& config() const { return config_; }

 private:
  struct Clutter {
    int id;
    double long_dist_m, lat_dist_m;
  };
  struct Measurement {
    int id;
    double long_dist_m, lat_dist_m, rel_speed_mps;
    bool lead;
  };
  void respawn(Clutter& c, double lo, double hi);
  double normal();  // N(0, 1), polar-method pairs


  RadarConfig config_;
  NoiseRng rng_;
  ZigguratNormal normal_;
  std::vector<Clutter> clutter_;
  int next_clutter_id_ = -1;  // clutter ids are negative, never reused
  std::array<int, kRadarTracks> slot_id_{};
  std::array<bool, kRadarTracks> slot_used_{};
  std::vector<Measurement> visible_;  // scratch
};

}  // namespace sail::vehicle_model
