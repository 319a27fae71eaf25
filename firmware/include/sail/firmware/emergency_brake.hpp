#pragma once

#include <array>
#include <cmath>
#include <optional>

#include "sail/firmware/cbf_filter.hpp"

namespace sail::firmware {

// Emergency braking (AEB-style supervisor), a stage after the CBF and not part of the
// paper. The paper's CBF reaches the car's -3.5 m/s^2 only about a second after a hard
// lead brake begins (its (v_l - v)/t_min term has to build up), which the safety sweep
// showed is a second too late at 25-31 m/s (a lead braking at -6.5 or -8 m/s^2 to a stop
// from the CBF's own gap: collisions that braking at -3.5 m/s^2 after the car's lag avoids).
//
// Each step it predicts the smallest gap if the ego brakes at brake_mps2 after lag_s (the
// ego keeps its current command, if positive, during the lag) while the lead keeps its
// estimated deceleration down to a stop. The lead's deceleration is the least-squares slope
// of v_l over the last decel_window_s, clamped to [-decel_max_mps2, 0] (a lead speeding up
// counts as steady); the estimate restarts when the lead is lost, its radar track changes,
// no track gives v_l, or the spacing jumps by more than reset_jump_m (a cut-in: a new lead).
//
// That slope is late at a hard brake's onset: it fits the held radar values over three
// updates, so it reaches -6.5 m/s^2 only once all its samples are past the onset (about
// 0.16 s), and at 30 m/s every 0.1 s costs 3 m of the 5.4 m that braking at -3.5 after the
// lag keeps behind a lead braking at -6.5 to a stop (safety sweep jobs 140-144). So a fast
// onset estimate joins it: the change of v_l over the last fast_window_s (0.1 s, two radar
// updates at 20 Hz), used only when each half of that window, on its own, shows a fall
// faster than fast_confirm_mps2 (two consecutive updates braking; a single noisy update
// moves one half down and the next one up, so it never confirms). The prediction uses the
// harsher of the least-squares slope and the confirmed fast one. The fast slope's noise is
// 0.7 m/s^2 (0.05 m/s per update, over 0.1 s), each half's 1.4: two consecutive halves
// beyond -3 in steady following are rare, and even then the prediction only fires when the
// gap is short for that deceleration. fast_window_s 0: the least-squares slope alone.
// In jobs 140-144 it fires on the second update after the onset (0.11 s, 0.05 s sooner);
// without the reserve below they still collide, at 2.7 m/s instead of 3.7: only firing on
// the first update would avoid them, and one update is not evidence enough (README, the
// safety sweep).
//
// It fires when the predicted gap falls below trigger_margin_m: the chain then commands
// limits.u_min_mps2 at once, over the CBF and the nominal controller and past the comfort
// jerk limit. It releases when the predicted gap has stayed at or above release_margin_m
// for release_hold_s, when the ego has stopped (below standstill_mps), or when the
// controls are not allowed. `enabled` false: never fires (the paper's controller alone).
//
// The reserve (reserve_lead_decel_mps2 > 0; part of this stage, off with `enabled`). Even
// firing on the second radar update, the AEB is too late at 30 m/s behind a lead that stops
// at -6.5 m/s^2 from the CBF's 2 s + 15 m: the onset is seen 0.11 s after it, the command
// goes out at 0.133 s, the car's 0.35 s dead time and its powertrain's 0.78 s decay follow,
// and -3.5 m/s^2 from then on ends 0.8 m into the lead (the fitted plant, braking from 0.133
// s; from 0.1 s it keeps 0.2 m, from the onset 3.2 m: BenchSafety.TheReferenceIsStricter...). One radar update is not evidence enough to fire sooner.
// So the ego keeps, behind the lead, the reserve: the spacing from which this stage's own
// prediction, for a lead that brakes at reserve_lead_decel_mps2 now and is seen
// reserve_detect_s later, keeps trigger_margin_m:
//   D(v, v_l) = -predicted_min_gap_m(0, v, v_l, -b_res, a_ego, lag_s + reserve_detect_s, brake_mps2)
//   h = s - D(v, v_l) - trigger_margin_m
// enforced as a barrier like the paper's (dh/dt >= -reserve_k_per_s h, the lead's own
// acceleration taken as 0, dD/dv by a central difference):
//   u_reserve = max((reserve_k_per_s h + v_l - v) / (dD/dv), -reserve_max_brake_mps2)
// The floor keeps it a gentle drop-back (a lead that cuts in close is the CBF's and the
// AEB's to answer, as in the paper's chain): it keeps room for a brake that may come, it
// does not answer one.
// The chain limits the command to min(u_nom, u_safe, u_reserve); while the reserve decides
// the mode is ControlMode::cbf (a barrier holds the car), and u_safe stays the paper's law.
// Behind a lead at the ego's speed the reserve D + trigger_margin_m exceeds the CBF's
// t_min v + s_min only above 26.9 m/s (at 30 m/s: 82.3 m against 75 m; at 31.3 m/s, 70
// mph: 88.4 m against 77.6 m); up to 23 m/s it never asks for less than the paper's
// barrier behind a lead within 5 m/s of the ego's speed, so there the paper's chain
// decides. 6.5 m/s^2 is the hardest lead brake that braking at -3.5 after the car's lag
// can still answer from the CBF's gap at 30 m/s (the safety sweep's reference keeps 5.4 m
// at -6.5; at -8 nothing could): sized for it, the reserve is what the sweep asks of the
// controller. Sized for -8 it would hold longer gaps from about 23 m/s on and change the
// paper's following. The gain 0.5/s makes its pull per metre of gap (k / (dD/dv): 0.055
// 1/s^2 at 30 m/s, 0.05 at 33 m/s) at least the CBF's k_cbf / t_min (0.05) up to 33 m/s,
// so far behind a lead it does not hold the car back more than the paper's barrier does.
struct EmergencyBrakeConfig {
  bool enabled = true;
  double brake_mps2 = 3.5;          // the deceleration the prediction assumes (the car's -3.5 limit)
  double lag_s = 0.5;               // command to braking: the car's ~0.35 s plus a 30 Hz frame, rounded up
  double trigger_margin_m = 5.0;    // fire when the predicted gap is below this
  double release_margin_m = 10.0;   // release when the predicted gap is at least this ...
  double release_hold_s = 0.5;      // ... for this long
  double decel_window_s = 0.15;     // lead deceleration: slope of v_l over this window (3 radar updates)
  double fast_window_s = 0.1;       // fast onset estimate: change of v_l over this (2 radar updates); 0: off
  double fast_confirm_mps2 = 3.0;   // ... used only while both halves of its window fall faster than this
  double decel_max_mps2 = 10.0;     // estimates are clamped to [-this, 0]
  double reset_jump_m = 5.0;        // a spacing jump that restarts the estimate (new lead)
  double standstill_mps = 0.1;      // released once the ego is slower than this
  double reserve_lead_decel_mps2 = 6.5;  // the lead brake the reserve is kept for (> 0); 0: no reserve
  double reserve_detect_s = 0.1;         // ... seen this late (two radar updates: fast_window_s)
  double reserve_k_per_s = 0.5;          // the reserve barrier's gain (1/s)
  double reserve_max_brake_mps2 = 1.0;   // the most it brakes to open the gap (> 0)
};

struct EmergencyBrakeInputs {
  double v_mps = 0.0;           // ego speed
  std::optional<Lead> lead;     // nullopt: no lead
  // The radar track v_l comes from; -1: none matched (v_l is then the ego's own speed, no
  // measurement). A change restarts the lead-deceleration estimate.
  int lead_track = 0;
  double ego_accel_mps2 = 0.0;  // the last command (the ego's acceleration during the lag, if > 0)
  bool armed = true;            // controls allowed; false releases and keeps it released
};

struct EmergencyBrakeOutputs {
  bool active = false;
  bool fired = false;                 // became active in this step
  double u_mps2 = INFINITY;           // -brake_mps2 while active, +infinity otherwise
  double predicted_gap_m = INFINITY;  // the prediction's smallest gap (+inf without a lead)
  double lead_accel_mps2 = 0.0;       // the estimate used (<= 0): the harsher of the two below
  double lead_accel_ls_mps2 = 0.0;    // the least-squares slope over decel_window_s (<= 0)
  double lead_accel_fast_mps2 = 0.0;  // the fast onset slope when confirmed, else 0 (<= 0)
};

// The smallest gap (m) over time when the ego, at v_mps, keeps ego_accel_mps2 (>= 0) for
// lag_s and then brakes at brake_mps2 (> 0) to a stop, while the lead, gap_m ahead at
// lead_mps, keeps lead_accel_mps2 (<= 0) down to a stop. Exact for these piecewise-constant
// accelerations (negative: a collision that deep).
double predicted_min_gap_m(double gap_m, double v_mps, double lead_mps, double lead_accel_mps2, double ego_accel_mps2,
                           double lag_s, double brake_mps2) noexcept;

// The reserve's limit on the command (see EmergencyBrakeConfig): +infinity without a lead,
// with the reserve off, or when the ego is slow enough that it needs no reserve (D = 0).
struct ReserveLimit {
  double u_mps2 = INFINITY;
  double distance_m = 0.0;  // D + trigger_margin_m: the spacing the reserve keeps (0 without a lead)
};
ReserveLimit reserve_limit(const EmergencyBrakeConfig& cfg, double v_mps, const std::optional<Lead>& lead,
                           double ego_accel_mps2) noexcept;

class EmergencyBrake {
 public:
  explicit EmergencyBrake(EmergencyBrakeConfig cfg = {});

  EmergencyBrakeOutputs step(const EmergencyBrakeInputs& in, double dt_s);

  [[nodiscard]] bool active() const noexcept { return active_; }
  [[nodiscard]] const EmergencyBrakeConfig& config() const noexcept { return cfg_; }

 private:
  void restart_estimate() noexcept;
  // v_l as held at t_s_ - ago_s (the newest sample at or before then); NaN when the
  // history does not reach back that far.
  [[nodiscard]] double held_lead_speed(double ago_s) const noexcept;

  EmergencyBrakeConfig cfg_;
  bool active_ = false;
  double comfortable_s_ = 0.0;  // how long the release margin has held
  // The lead-speed history (t, v_l) of the estimate, a ring buffer; t is this stage's clock.
  static constexpr std::size_t kHistory = 256;
  std::array<double, kHistory> hist_t_{};
  std::array<double, kHistory> hist_v_{};
  std::size_t head_ = 0;   // next slot to write
  std::size_t count_ = 0;
  double t_s_ = 0.0;
  int last_track_ = -1;
  double last_spacing_m_ = NAN;
};

}  // namespace sail::firmware
