#pragma once

#include <cmath>
#include <cstddef>
#include <optional>
#include <string_view>

#include "sail/firmware/corridor.hpp"

namespace sail::firmware {

// gps2vsl (PAPER_FACTS "gps2vsl"): GPS fix -> inside the corridor polygon, heading from
// successive fixes, direction of travel from the change of mile marker along the centre
// line, mile marker by projection, and the gantry state machine:
//   Idle (start) -> Active(g) when the next gantry ahead in the direction of travel is
//   within threshold_mi; g is held until the next gantry qualifies; back to Idle when the
//   car leaves the polygon, reverses, drives a direction not followed, or the GPS is lost.
//   A position that jumps (farther from the previous fix than 70 m/s allows, plus 2 m of
//   noise) is used for the mile marker and polygon but not for heading or direction: the
//   reference restarts there, so a multipath jump is never read as a reversal.
struct Gps2VslConfig {
  double threshold_mi = 0.15;       // a gantry becomes relevant this far before it
  bool westbound = true;            // directions followed (westbound is the paper's)
  bool eastbound = true;
  double heading_min_move_m = 10.0; // fixes closer than this to the last reference give no heading
  double gps_timeout_s = 2.0;       // no fix for this long: GPS lost (leave VSL mode)
  // How often the gantry is picked from the latest fix: 0 = at every step (each GPS fix is
  // used at once); > 0 = only on this grid from the first step (the deployed head2vsl.py
  // runs at 1 Hz), so g_r changes up to this long after the threshold crossing. Leaving
  // the corridor is never delayed.
  double detection_period_s = 0.0;
};

struct Gps2VslInputs {
  std::optional<LatLon> fix;  // a new fix this step (nullopt: none arrived)
};

enum class GantryState { idle, active };
std::string_view to_string(GantryState s) noexcept;

enum class Gps2VslReason {
  no_fix,               // no fix yet
  gps_lost,             // no fix for gps_timeout_s
  outside_polygon,      // outside the SMART Corridor polygon
  direction_unknown,    // inside, but not enough movement yet to know the direction
  direction_not_followed,  // inside, driving a direction the config does not follow
  approaching,          // in corridor, no gantry within the threshold yet (Idle)
  active,               // in corridor with a relevant gantry (Active)
};
std::string_view to_string(Gps2VslReason r) noexcept;

struct Gps2VslOutputs {
  bool gps_ok = false;           // a fix no older than gps_timeout_s
  LatLon position;               // the last fix
  std::optional<double> heading_deg;  // bearing of the last movement, degrees true
  Direction direction = Direction::unknown;
  bool inside_polygon = false;
  bool in_corridor = false;      // inside the polygon, direction known and followed, GPS ok
  double mile_marker = NAN;      // NaN until the first fix
  double offset_m = NAN;         // distance from the centre line
  GantryState state = GantryState::idle;
  int gantry_id = 0;             // g_r, 0 when Idle
  double gantry_mile_marker = NAN;
  bool gantry_changed = false;   // g_r changed in this step
  Gps2VslReason why = Gps2VslReason::no_fix;
};

class Gps2Vsl {
 public:
  // `corridor` must outlive this object.
  Gps2Vsl(Gps2VslConfig cfg, const Corridor& corridor);

  Gps2VslOutputs step(const Gps2VslInputs& in, double dt_s);
  [[nodiscard]] const Gps2VslOutputs& last() const noexcept { return out_; }
  [[nodiscard]] const Gps2VslConfig& config() const noexcept { return cfg_; }

 private:
  bool follows(Direction d) const noexcept;
  const Gantry* next_gantry(Direction d, double mile_marker) const noexcept;

  Gps2VslConfig cfg_;
  const Corridor* corridor_;
  Gps2VslOutputs out_;
  double fix_age_s_ = INFINITY;
  double t_s_ = 0.0;            // sum of the usable dt
  double next_detect_s_ = 0.0;  // detection grid (detection_period_s > 0)
  std::optional<std::size_t> hint_;
  // next_gantry's last answer: the step runs at 100 Hz, the position changes at the GPS's
  // 10 Hz, and the search walks every gantry.
  mutable Direction next_dir_ = Direction::unknown;
  mutable double next_mm_ = NAN;
  mutable const Gantry* next_ = nullptr;
  std::optional<LatLon> ref_;     // reference fix for heading and direction
  double ref_mile_marker_ = NAN;
  // The previous fix and when it came: a fix farther from it than a car can drive in the
  // time between is a jump (multipath, a bad fix), not a movement (see kMaxPlausibleSpeedMps).
  std::optional<LatLon> last_fix_;
  double last_fix_t_s_ = 0.0;
};

}  // namespace sail::firmware
