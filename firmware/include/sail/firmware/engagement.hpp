#pragma once

#include <string_view>

namespace sail::firmware {

// libpanda's engagement rules for the RAV4 (PAPER_FACTS, CAN section): controls allowed when
// CRUISE_STATE >= 8 and GAS_RELEASED and not BRAKE_PRESSED; zero for 1 s after the controls
// become allowed; zero when an input it needs is stale; a cancel request repeated for 3 s.
struct EngagementConfig {
  int cruise_state_engaged = 8;    // CRUISE_STATE at or above which ACC is engaged
  double engage_hold_s = 1.0;      // zero command this long after controls become allowed
  double cancel_hold_s = 3.0;      // a cancel request is held this long
  double stale_cycles = 10.0;      // an input is stale when older than this many cycle times
  double speed_cycle_s = 0.012;    // SPEED / WHEEL_SPEEDS period (about 83 Hz)
  double lead_cycle_s = 0.05;      // DSU_CRUISE / radar track period (about 20 Hz)
  double cruise_cycle_s = 0.03;    // PCM_CRUISE period (about 33 Hz)
};

struct EngagementInputs {
  int cruise_state = 0;
  bool gas_released = false;
  bool brake_pressed = false;
  double u_cmd_mps2 = 0.0;  // the limited command to send when everything allows it
  // Ages of the inputs, seconds since their last valid frame (NaN or negative = stale).
  double speed_age_s = 0.0;
  double lead_age_s = 0.0;
  double cruise_age_s = 0.0;
  bool cancel_request = false;  // ask for a cancel (held for cancel_hold_s from the last ask)
};

enum class EngagementReason {
  active,               // sending the command
  cruise_not_engaged,   // CRUISE_STATE below the engaged value
  gas_pressed,          // GAS_RELEASED false
  brake_pressed,        // BRAKE_PRESSED true
  engage_hold,          // within engage_hold_s after the controls became allowed
  stale_speed,
  stale_lead,
  stale_cruise,
  invalid_command,      // non-finite command
};

std::string_view to_string(EngagementReason r) noexcept;

struct EngagementOutputs {
  bool allowed = false;           // libpanda's controls_allowed
  double u_send_mps2 = 0.0;       // the ACCEL_CMD to put on the bus
  bool zeroed = true;             // u_send was forced to zero
  bool cancel = false;            // CANCEL_REQ to put on the bus
  double since_allowed_s = 0.0;   // time since the controls became allowed (0 when not)
  EngagementReason why = EngagementReason::cruise_not_engaged;
};

class Engagement {
 public:
  explicit Engagement(EngagementConfig cfg = {});

  // libpanda's controls_allowed for these inputs (stateless; the mux uses it too).
  [[nodiscard]] bool controls_allowed(const EngagementInputs& in) const noexcept;
  // Stale-input limits, seconds.
  [[nodiscard]] double speed_stale_after_s() const noexcept;
  [[nodiscard]] double lead_stale_after_s() const noexcept;
  [[nodiscard]] double cruise_stale_after_s() const noexcept;

  EngagementOutputs step(const EngagementInputs& in, double dt_s);
  void reset();

  [[nodiscard]] const EngagementConfig& config() const noexcept { return cfg_; }

 private:
  EngagementConfig cfg_;
  bool was_allowed_ = false;
  double since_allowed_s_ = 0.0;
  double cancel_left_s_ = 0.0;
};

}  // namespace sail::firmware
