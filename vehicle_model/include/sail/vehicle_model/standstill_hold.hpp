// The PCM's hold at standstill under the adaptive cruise.
//
// On the recorded RAV4 (the stock-ACC drive of 2020-02-03) the car, once stopped, stays on
// its brakes (PCM_CRUISE CRUISE_STATE 7, ACCEL_NET -2.4 m/s^2) until the ACC asks to move
// (ACC_CONTROL RELEASE_STANDSTILL with a positive ACCEL_CMD), and then for a while longer:
// there the PCM left standstill 1.45 s after the request. The hold is a value type so the
// bench's plant and sail-calibrate's fit apply the same rule.
#pragma once

#include <algorithm>

namespace sail::vehicle_model {

class StandstillHold {
 public:
  // The command the PCM acts on at time t (s) for a cruise command `cmd` with the car at
  // speed v: from standstill a positive command is held at 0 until it has been positive
  // with the release requested for delay_s (without the release it is held for good);
  // otherwise cmd.
  double step(double t, double v, double cmd, bool release_requested, double delay_s) {
    if (v > 0.0) {
      released_ = false;
      has_since_ = false;
      return cmd;
    }
    if (released_) return cmd;
    if (!(cmd > 0.0 && release_requested)) {
      has_since_ = false;
      return std::min(cmd, 0.0);
    }
    if (!has_since_) {
      has_since_ = true;
      since_ = t;
    }
    if (t - since_ >= delay_s) {
      released_ = true;
      return cmd;
    }
    return std::min(cmd, 0.0);
  }
  bool holding() const { return has_since_ && !released_; }
  void reset() { *this = StandstillHold{}; }

 private:
  bool released_ = false;
  bool has_since_ = false;
  double since_ = 0.0;
};

}  // namespace sail::vehicle_model
