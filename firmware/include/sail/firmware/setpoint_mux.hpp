#pragma once

#include <optional>
#include <string_view>

namespace sail::firmware {

// The setpoint multiplexer (PAPER_FACTS "Setpoint multiplexer and ramp").
struct SetpointMuxConfig {
  // Cap the VSL speed at the driver's set speed. Off by default: the paper follows the
  // posted limit whatever the driver's set speed is.
  bool cap_vsl_at_set_speed = false;
};

struct SetpointMuxInputs {
  bool controls_allowed = false;        // switch 1
  double measured_speed_mps = 0.0;      // /vel
  double driver_set_speed_mps = 0.0;    // /user_set_point (PCM_CRUISE_2 SET_SPEED, in m/s)
  bool in_corridor = false;             // switch 2
  std::optional<double> vsl_speed_mps;  // /vsl_set_point, already in m/s; nullopt = none
  bool vsl_fresh = false;               // PostedSpeed's verdict on the value's age
};

enum class SetpointSource { measured, vsl, driver_set };

enum class MuxReason {
  controls_not_allowed,  // switch 1: track the measured speed
  vsl,                   // in the corridor with a fresh VSL speed
  vsl_capped,            // the same, capped at the driver's set speed
  outside_corridor,      // driver's set speed: not in the corridor
  vsl_missing,           // driver's set speed: in the corridor but no (finite) VSL speed
  vsl_stale,             // driver's set speed: in the corridor but the VSL speed is stale
};

// True when the setpoint is the ingested VSL speed (capped or not): the only case where the
// mux's v_gr is a posted limit. Otherwise it is the measured speed or the driver's set speed.
constexpr bool follows_vsl(MuxReason r) noexcept { return r == MuxReason::vsl || r == MuxReason::vsl_capped; }

std::string_view to_string(SetpointSource s) noexcept;
std::string_view to_string(MuxReason r) noexcept;

struct SetpointMuxOutputs {
  double v_gr_mps = 0.0;
  SetpointSource source = SetpointSource::measured;
  MuxReason why = MuxReason::controls_not_allowed;
};

class SetpointMux {
 public:
  explicit SetpointMux(SetpointMuxConfig cfg = {}) : cfg_(cfg) {}

  // Stateless; dt is accepted for the uniform stage interface and unused.
  SetpointMuxOutputs step(const SetpointMuxInputs& in, double dt_s = 0.0) const;

  [[nodiscard]] const SetpointMuxConfig& config() const noexcept { return cfg_; }

 private:
  SetpointMuxConfig cfg_;
};

}  // namespace sail::firmware
