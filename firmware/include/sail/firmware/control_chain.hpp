#pragma once

#include <optional>
#include <string_view>

#include "sail/firmware/accel_limits.hpp"
#include "sail/firmware/cbf_filter.hpp"
#include "sail/firmware/emergency_brake.hpp"
#include "sail/firmware/engagement.hpp"
#include "sail/firmware/nominal_p.hpp"
#include "sail/firmware/ramp.hpp"
#include "sail/firmware/setpoint_mux.hpp"

namespace sail::firmware {

// The pure control chain of sail-firmware (ARCHITECTURE.md "Inside sail-firmware"):
// SetpointMux -> Ramp -> NominalP -> CbfFilter -> min -> AccelLimits -> Engagement, with
// EmergencyBrake (not the paper's) over min and AccelLimits: while it is active the command
// is limits.u_min_mps2 at once, past the jerk limit. Its reserve joins the CBF as a second
// barrier (u_safe = min of both).
struct ControlChainConfig {
  SetpointMuxConfig mux;
  RampConfig ramp;
  NominalPConfig nominal;
  CbfFilterConfig cbf;
  EmergencyBrakeConfig aeb;
  AccelLimitsConfig limits;
  EngagementConfig engagement;
};

struct ChainInputs {
  double v_mps = 0.0;                 // measured speed
  double driver_set_speed_mps = 0.0;  // PCM_CRUISE_2 SET_SPEED in m/s
  bool in_corridor = false;
  std::optional<double> vsl_speed_mps;
  bool vsl_fresh = false;
  std::optional<Lead> lead;  // nullopt: no lead
  // The radar track v_l comes from (LeadOutputs::track); -1: none matched. EmergencyBrake
  // restarts its lead-deceleration estimate when it changes.
  int lead_track = 0;
  int cruise_state = 0;
  bool gas_released = false;
  bool brake_pressed = false;
  double speed_age_s = 0.0;
  double lead_age_s = 0.0;
  double cruise_age_s = 0.0;
  bool cancel_request = false;
};

enum class ControlMode {
  nominal,  // u_nom <= u_safe: the P controller decides
  cbf,      // min(u_safe, u_reserve) < u_nom: a barrier decides (the paper's CBF or the reserve)
  aeb,      // emergency braking: limits.u_min_mps2, over both and past the jerk limit
};

std::string_view to_string(ControlMode m) noexcept;

struct ChainOutputs {
  double v_gr_mps = 0.0;      // mux output
  SetpointSource source = SetpointSource::measured;
  MuxReason mux_why = MuxReason::controls_not_allowed;
  double ramp_mps = 0.0;      // ramped setpoint
  double u_nom_mps2 = 0.0;
  double u_safe_mps2 = 0.0;   // the paper's CBF; +infinity without a lead
  double u_reserve_mps2 = INFINITY;  // the reserve's limit (emergency_brake.hpp; +inf: none)
  bool reserve_active = false;       // the reserve decides: u_reserve < min(u_nom, u_safe)
  double u_min_mps2 = 0.0;    // min(u_nom, u_safe, u_reserve)
  double u_limited_mps2 = 0.0;  // after range and jerk limits
  double u_cmd_mps2 = 0.0;    // what to send (after the engagement rules)
  ControlMode mode = ControlMode::nominal;
  bool aeb_active = false;
  bool aeb_fired = false;                 // emergency braking began in this step
  double aeb_predicted_gap_m = INFINITY;  // EmergencyBrake's predicted smallest gap
  double lead_accel_mps2 = 0.0;           // its lead-deceleration estimate (<= 0)
  bool allowed = false;
  bool cancel = false;
  EngagementReason why = EngagementReason::cruise_not_engaged;
};

class ControlChain {
 public:
  explicit ControlChain(ControlChainConfig cfg = {});

  ChainOutputs step(const ChainInputs& in, double dt_s);

  [[nodiscard]] const ControlChainConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const Ramp& ramp() const noexcept { return ramp_; }
  [[nodiscard]] const AccelLimits& limits() const noexcept { return limits_; }
  [[nodiscard]] const EmergencyBrake& aeb() const noexcept { return aeb_; }

 private:
  ControlChainConfig cfg_;
  SetpointMux mux_;
  Ramp ramp_;
  NominalP nominal_;
  CbfFilter cbf_;
  EmergencyBrake aeb_;
  AccelLimits limits_;
  Engagement engagement_;
};

}  // namespace sail::firmware
