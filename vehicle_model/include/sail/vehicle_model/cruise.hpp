// The RAV4's cruise state machine, as the car's PCM runs it with an external longitudinal
// controller (the firmware) sending ACC_CONTROL.
//
// States and the CAN they show (PCM_CRUISE / PCM_CRUISE_2):
//   off      main switch off.                      CRUISE_STATE 0, MAIN_ON 0
//   main_on  main on, not engaged.                 CRUISE_STATE 0, MAIN_ON 1
//   engaged  adaptive cruise engaged.              CRUISE_STATE 8, CRUISE_ACTIVE 1, MAIN_ON 1
//   faulted  ACC fault until the main switch goes  CRUISE_STATE 0, MAIN_ON 0, ACC_FAULTED 1
//            off (and on again).
// GAS_RELEASED is !gas_pressed in every state.
//
// Rules, applied in this order in each step:
//   1. Main switch off: -> off from any state (clears a fault). Off and main on -> main_on.
//   2. ACC_CONTROL checks, in main_on and engaged -> faulted with the reason:
//        a frame with a bad checksum arrived       "bad checksum on ACC_CONTROL"
//        the last valid frame is current (younger than the timeout) and its ACCEL_CMD is
//        outside the accepted range                 "ACCEL_CMD 2.6 out of range -3.5..2.0"
//      and while engaged only:
//        no valid frame for the timeout while engaged (counted from the later of the last
//        valid frame and the engagement)            "ACC_CONTROL missing for 1.0 s"
//   3. Engaged: CANCEL button, brake pressed or the frame's CANCEL_REQ -> main_on (the set
//      speed is kept for RESUME). SET while engaged re-sets the set speed to the current
//      speed; RESUME while engaged does nothing.
//   4. main_on: SET (brake not pressed, speed >= the minimum) engages at the current
//      speed; RESUME (same conditions, and a set speed exists) engages at the previous set
//      speed.
//   5. Engaged and gas pressed: override. Still engaged, GAS_RELEASED 0, no command.
// The command to apply is the last valid ACCEL_CMD while engaged, not overridden and the
// frame is current; 0 while engaged without a current frame (until the timeout faults);
// none otherwise (the human driver model drives).
// Times: dt accumulates the time since engagement; the timeout compares with a 1e-9 s
// allowance, so that 1000 steps of 1 ms count as 1.0 s.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include "sail/vehicle_model/car_can.hpp"
#include "sail/vehicle_model/params.hpp"

namespace sail::vehicle_model {

enum class CruiseMode { off, main_on, engaged, faulted };
std::string_view to_string(CruiseMode m);

enum class CruiseFault { none, acc_control_missing, accel_cmd_out_of_range, bad_checksum };
std::string_view to_string(CruiseFault f);

// What happened in a step (for logs).
enum class CruiseEvent {
  none,
  main_on,
  main_off,
  engaged,         // SET
  resumed,         // RESUME
  set_speed,       // SET while engaged
  cancelled,       // CANCEL button
  braked,          // brake pressed
  cancel_request,  // ACC_CONTROL CANCEL_REQ
  faulted,
};
std::string_view to_string(CruiseEvent e);

// PCM_CRUISE CRUISE_STATE values used.
inline constexpr int kCruiseStateOff = 0;
inline constexpr int kCruiseStateEngaged = 8;

inline constexpr double kMpsToKph = 3.6;

// The ACC_CONTROL status from the CAN reader, as of this step.
struct AccCommandInput {
  double age_s = std::numeric_limits<double>::infinity();  // since the last valid frame
  double accel_cmd_mps2 = 0.0;                             // of that frame
  bool cancel_request = false;                             // of that frame
  bool checksum_ok = true;  // false: a frame with a bad checksum arrived since the last step
};

// Builds the input from AccControlReader's status at now_ns; bad_checksums_before is the
// reader's bad_checksum count at the previous step (the caller keeps it).
AccCommandInput acc_command_input(const AccControlStatus& status, std::int64_t now_ns,
                                  std::uint64_t bad_checksums_before);

struct CruiseButtons {
  bool set = false;     // events this step
  bool resume = false;
  bool cancel = false;
};

struct CruiseInputs {
  bool main_switch = false;  // level
  CruiseButtons buttons;
  bool brake_pressed = false;
  bool gas_pressed = false;
  AccCommandInput acc;
  double speed_mps = 0.0;
};

struct CruiseOutputs {
  CruiseMode mode = CruiseMode::off;
  int cruise_state = kCruiseStateOff;  // PCM_CRUISE CRUISE_STATE
  bool cruise_active = false;          // PCM_CRUISE CRUISE_ACTIVE
  bool main_on = false;                // PCM_CRUISE_2 MAIN_ON
  bool acc_faulted = false;            // PCM_CRUISE_2 ACC_FAULTED
  bool gas_released = true;            // PCM_CRUISE GAS_RELEASED
  double set_speed_mps = 0.0;          // 0 until a speed has been set
  int set_speed_kph = 0;               // PCM_CRUISE_2 SET_SPEED (rounded, 0..255)
  std::optional<double> accel_cmd_mps2;  // to apply to the dynamics; none: the driver drives
  CruiseFault fault = CruiseFault::none;
  // Empty unless faulted. A view of the controller's own text (valid until its next fault
  // or its end): the plant asks 100 times a second, a faulted car would copy it each time.
  std::string_view fault_reason;
  CruiseEvent event = CruiseEvent::none;
};

struct CruiseConfig {
  double accel_cmd_min_mps2 = -3.5;
  double accel_cmd_max_mps2 = 2.0;
  double acc_control_timeout_s = 1.0;
  double min_engage_speed_mps = 0.0;
  static CruiseConfig from(const VehicleParams& p);
};

class CruiseControl {
 public:
  explicit CruiseControl(CruiseConfig config = {});
  CruiseOutputs step(const CruiseInputs& in, double dt);

  CruiseMode mode() const { return mode_; }
  const CruiseConfig& config() const { return config_; }

 private:
  CruiseOutputs outputs(const CruiseInputs& in, CruiseEvent event) const;
  void fault(CruiseFault f, std::string reason);

  CruiseConfig config_;
  CruiseMode mode_ = CruiseMode::off;
  std::optional<double> set_speed_mps_;
  double engaged_s_ = 0.0;  // time since engagement
  CruiseFault fault_ = CruiseFault::none;
  std::string fault_reason_;
};

}  // namespace sail::vehicle_model
