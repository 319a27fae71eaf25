#pragma once

#include <array>
#include <cmath>
#include <optional>

#include "sail/firmware/cbf_filter.hpp"

namespace sail::firmware {

// The lead vehicle as can_to_ros finds it (PAPER_FACTS, CAN section): the distance from
// DSU_CRUISE LEAD_DISTANCE (no_lead_distance_m or more = no lead) and the relative speed
// from the radar track (TRACK_A) within match_tolerance_m of that distance and
// |lateral| <= max_lateral_m. Without a matching track the relative speed is taken as 0
// (lead speed = ego speed), so the CBF still keeps the distance term.
//
// The two are compared at one instant: DSU_CRUISE comes at 5 Hz and the tracks at 20 Hz,
// so a DSU distance may be 200 ms older than a track, and closing at 10 m/s the track has
// moved 2 m since: matched as they stand, no track is within 1 m just when the lead brakes
// hardest, the relative speed falls to 0 and the CBF loses its braking (the safety sweep
// found collisions -3.5 m/s^2 would have avoided). Each track is carried back to the DSU
// distance's time with its own relative speed before the tolerance is applied.
struct LeadConfig {
  double no_lead_distance_m = 252.0;
  double match_tolerance_m = 1.0;
  double max_lateral_m = 0.5;
  double track_stale_s = 0.5;  // a track older than this is not used
};

struct RadarTrack {
  double long_dist_m = 0.0;
  double lat_dist_m = 0.0;
  double rel_speed_mps = 0.0;
  bool valid = false;
  double age_s = INFINITY;  // since its last frame
};

inline constexpr std::size_t kRadarTracks = 16;

struct LeadInputs {
  std::optional<double> lead_distance_m;  // DSU_CRUISE LEAD_DISTANCE; nullopt: never received
  const std::array<RadarTrack, kRadarTracks>* tracks = nullptr;
  double ego_speed_mps = 0.0;
  // Since that DSU_CRUISE frame: each track is carried back to then before it is matched.
  // nullopt: compared as they stand (sail-calibrate's stock-ACC fit, whose shipped gains
  // were fitted so).
  std::optional<double> lead_age_s = std::nullopt;
};

struct LeadOutputs {
  std::optional<Lead> lead;  // nullopt: no lead (the CBF term is inactive)
  int track = -1;            // the matching track, -1 when none
  double rel_speed_mps = 0.0;
};

class LeadSelector {
 public:
  explicit LeadSelector(LeadConfig cfg = {});
  // Stateless; dt is accepted for the uniform stage interface and unused.
  LeadOutputs step(const LeadInputs& in, double dt_s = 0.0) const;
  [[nodiscard]] const LeadConfig& config() const noexcept { return cfg_; }

 private:
  LeadConfig cfg_;
};

}  // namespace sail::firmware
