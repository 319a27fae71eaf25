// The human driver of the ego car when the cruise is not engaged: the Intelligent Driver
// Model (Treiber, Hennecke, Helbing 2000) toward a desired speed with a gap to the lead,
// plus a feed-forward of the road load (a driver holds speed with some throttle), a
// first-order pedal response, and pedal states derived from the command:
//
//   a_idm = a_max [1 - (v / v0)^delta - (s* / s)^2],  s* = s0 + max(0, v T + v dv / (2 sqrt(a_max b)))
//   target = clamp(a_idm + road_load, -max_decel, a_max + road_load)
//   pedal_tau cmd' = target - cmd            (exact over dt; pedal_tau 0: cmd = target)
//   at standstill with a_idm <= 0 the driver holds the brake: cmd = min(cmd, -hold_decel)
//   gas_pressed = cmd > gas_threshold,  brake_pressed = cmd < brake_threshold
//
// dv = v - v_lead, s = bumper-to-bumper gap; no lead: the interaction term is 0.
// Deterministic: no randomness inside. Per-driver variation comes from the parameters
// (sample_driver() draws them from a seeded generator).
#pragma once

#include <optional>
#include <random>

namespace sail::vehicle_model {

struct DriverParams {
  double desired_speed_mps = 29.0576;  // v0 (65 mph)
  double time_headway_s = 1.5;         // T
  double min_gap_m = 2.0;              // s0
  double max_accel_mps2 = 1.0;         // a_max (IDM a)
  double comfort_decel_mps2 = 1.5;     // b
  double accel_exponent = 4.0;         // delta
  double max_decel_mps2 = 8.0;         // the hardest the driver brakes
  double pedal_tau_s = 0.3;            // pedal response time constant (0: instant)
  double gas_threshold_mps2 = 0.05;    // command above: gas pedal pressed
  double brake_threshold_mps2 = -0.3;  // command below: brake pressed (the car's coast threshold)
  double standstill_speed_mps = 0.05;  // below this the driver holds the brake
  double hold_decel_mps2 = 1.0;        // brake held at standstill

  // Throws std::invalid_argument naming the field when a value is out of its domain.
  void validate() const;
};

// Multiplies desired speed, headway, minimum gap, max accel and comfortable decel by
// (1 + spread u) with u uniform in [-1, 1], from `rng` (a fixed-sequence draw from the
// raw 64-bit output, so the same seed gives the same drivers on every platform).
DriverParams sample_driver(const DriverParams& mean, double spread, std::mt19937_64& rng);

struct DriverLead {
  double gap_m = 0.0;  // bumper to bumper
  double speed_mps = 0.0;
};

struct DriverInputs {
  double speed_mps = 0.0;
  std::optional<DriverLead> lead;
  double road_load_mps2 = 0.0;  // road_load_accel() at the current speed and grade
  std::optional<double> desired_speed_mps;  // overrides the parameter (e.g. the posted limit)
};

struct DriverOutputs {
  double accel_cmd_mps2 = 0.0;  // the command for the dynamics
  bool gas_pressed = false;
  bool brake_pressed = false;
  double idm_accel_mps2 = 0.0;  // the IDM term alone (for logs)
};

// The IDM acceleration alone.
double idm_accel(const DriverParams& p, double v, double v0, const std::optional<DriverLead>& lead);

class HumanDriver {
 public:
  explicit HumanDriver(DriverParams params = {}, double initial_cmd_mps2 = 0.0);
  DriverOutputs step(const DriverInputs& in, double dt);
  // Sets the pedal state (e.g. to the cruise's last command when the driver takes over).
  void reset(double cmd_mps2) { cmd_ = cmd_mps2; }
  const DriverParams& params() const { return p_; }
  double command() const { return cmd_; }

 private:
  DriverParams p_;
  double cmd_;
  double decay_dt_ = -1.0, decay_ = 0.0;  // exp(-dt / pedal_tau_s) for the last dt
};

}  // namespace sail::vehicle_model
