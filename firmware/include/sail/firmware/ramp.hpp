#pragma once

#include <string_view>

namespace sail::firmware {

// The time-based ramp after the setpoint mux (PAPER_FACTS "Setpoint multiplexer and ramp").
struct RampConfig {
  double up_rate_mps2 = 1.5;    // largest rise of the setpoint, m/s per s
  double down_rate_mps2 = 2.0;  // largest fall of the setpoint, m/s per s (a magnitude)
  // 0: the output moves at every step. > 0: sample and hold, like the deployed can_to_ros
  // ramp node (published at 10 Hz, and at once on each new input): the output is advanced
  // (by the time since its last move) only on this grid from the first step and when the
  // target changes, and held in between.
  double output_period_s = 0.0;
};

struct RampInputs {
  double target_mps = 0.0;  // the mux output v_gr
};

enum class RampState {
  uninitialized,  // never stepped nor reset; the first finite target is taken as is
  tracking,       // at the target
  rising,         // rate-limited upwards
  falling,        // rate-limited downwards
  holding,        // target or dt unusable (non-finite, dt <= 0): value held
};

std::string_view to_string(RampState s) noexcept;

struct RampOutputs {
  double value_mps = 0.0;  // the ramped setpoint
  RampState state = RampState::uninitialized;
};

// Limits the rate of change of the setpoint; stepped with the real dt (seconds).
class Ramp {
 public:
  explicit Ramp(RampConfig cfg = {});

  RampOutputs step(const RampInputs& in, double dt_s);
  void reset(double value_mps);

  [[nodiscard]] bool initialized() const noexcept { return initialized_; }
  [[nodiscard]] double value() const noexcept { return value_; }
  [[nodiscard]] const RampConfig& config() const noexcept { return cfg_; }

 private:
  RampConfig cfg_;
  RampOutputs advance(double target_mps, double dt_s);

  double value_ = 0.0;
  bool initialized_ = false;
  // output_period_s > 0: the time since the last move, the grid, the last target and state.
  double t_s_ = 0.0;
  double moved_s_ = 0.0;
  double next_tick_s_ = 0.0;
  double last_target_ = 0.0;
  RampState held_state_ = RampState::tracking;
};

}  // namespace sail::firmware
