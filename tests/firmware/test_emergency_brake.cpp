#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>

#include "sail/firmware/control_chain.hpp"
#include "sail/firmware/emergency_brake.hpp"
#include "sail/firmware/firmware.hpp"

namespace sail::firmware {
namespace {

std::string error_of(const EmergencyBrakeConfig& c) {
  try {
    EmergencyBrake b(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

std::string config_error_of(const std::string& text) {
  try {
    (void)FirmwareConfig::from_text(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

EmergencyBrakeInputs aeb_at(double s, double v, double v_l) {
  EmergencyBrakeInputs in;
  in.v_mps = v;
  in.lead = Lead{s, v_l};
  in.lead_track = 3;
  return in;
}

TEST(FwAeb, Defaults) {
  const EmergencyBrakeConfig c;
  EXPECT_TRUE(c.enabled);
  EXPECT_DOUBLE_EQ(c.brake_mps2, 3.5);
  EXPECT_DOUBLE_EQ(c.lag_s, 0.5);
  EXPECT_DOUBLE_EQ(c.trigger_margin_m, 5.0);
  EXPECT_DOUBLE_EQ(c.release_margin_m, 10.0);
  EXPECT_DOUBLE_EQ(c.release_hold_s, 0.5);
  EXPECT_DOUBLE_EQ(c.decel_window_s, 0.15);
  EXPECT_DOUBLE_EQ(c.fast_window_s, 0.1);
  EXPECT_DOUBLE_EQ(c.fast_confirm_mps2, 3.0);
  EXPECT_DOUBLE_EQ(c.decel_max_mps2, 10.0);
  EXPECT_DOUBLE_EQ(c.reset_jump_m, 5.0);
  EXPECT_DOUBLE_EQ(c.standstill_mps, 0.1);
  EXPECT_DOUBLE_EQ(c.reserve_lead_decel_mps2, 6.5);
  EXPECT_DOUBLE_EQ(c.reserve_detect_s, 0.1);
  EXPECT_DOUBLE_EQ(c.reserve_k_per_s, 0.5);
  EXPECT_DOUBLE_EQ(c.reserve_max_brake_mps2, 1.0);
  EXPECT_TRUE(FirmwareConfig{}.chain.aeb.enabled);
}

TEST(FwAeb, PredictedGapAgainstHandValues) {
  // Equal speeds, steady lead: the lag costs nothing, braking only opens the gap.
  EXPECT_NEAR(predicted_min_gap_m(40.0, 20.0, 20.0, 0.0, 0.0, 0.5, 3.5), 40.0, 1e-9);
  // Stopped lead 100 m ahead, 20 m/s, 0.5 s lag: 100 - 10 - 400 / 7.
  EXPECT_NEAR(predicted_min_gap_m(100.0, 20.0, 0.0, 0.0, 0.0, 0.5, 3.5), 100.0 - 10.0 - 400.0 / 7.0, 1e-9);
  // Both stop: the lead from 25 m/s at -6.5 (48.08 m), the ego after 0.35 s at -3.5.
  EXPECT_NEAR(predicted_min_gap_m(66.0, 25.0, 25.0, -6.5, 0.0, 0.35, 3.5),
              66.0 + 625.0 / 13.0 - 25.0 * 0.35 - 625.0 / 7.0, 1e-9);
  // Closing at 5 m/s on a steady lead: the minimum is where the speeds meet.
  // Lag 0.5: 2.5 m; then 5 m/s shed at 3.5 m/s^2 over 25/7 m.
  EXPECT_NEAR(predicted_min_gap_m(30.0, 25.0, 20.0, 0.0, 0.0, 0.5, 3.5), 30.0 - 2.5 - 25.0 / 7.0, 1e-9);
  // Accelerating during the lag costs more: 1 m/s^2 for 0.5 s adds 0.125 m and 0.5 m/s.
  EXPECT_NEAR(predicted_min_gap_m(30.0, 25.0, 20.0, 0.0, 1.0, 0.5, 3.5),
              30.0 - 2.5 - 0.125 - 5.5 * 5.5 / 7.0, 1e-9);
  // A lead pulling away: the gap never shrinks.
  EXPECT_NEAR(predicted_min_gap_m(30.0, 20.0, 25.0, 0.0, 0.0, 0.5, 3.5), 30.0, 1e-9);
}

TEST(FwAeb, BadConfigIsRefusedNamingTheKey) {
  EmergencyBrakeConfig c;
  c.brake_mps2 = 0.0;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.brake_mps2 must be finite and > 0");
  c = {};
  c.lag_s = -0.1;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.lag_s must be finite and >= 0");
  c = {};
  c.trigger_margin_m = NAN;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.trigger_margin_m must be finite");
  c = {};
  c.trigger_margin_m = 12.0;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb needs trigger_margin_m <= release_margin_m");
  c = {};
  c.release_hold_s = -1.0;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.release_hold_s must be finite and >= 0");
  c = {};
  c.decel_window_s = 0.0;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.decel_window_s must be finite and > 0");
  c = {};
  c.fast_window_s = -0.1;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.fast_window_s must be finite and >= 0");
  c = {};
  c.fast_confirm_mps2 = 0.0;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.fast_confirm_mps2 must be finite and > 0");
  c = {};
  c.fast_window_s = 0.0;  // off: the least-squares slope alone
  EXPECT_EQ(error_of(c), "(no error)");
  c = {};
  c.decel_max_mps2 = INFINITY;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.decel_max_mps2 must be finite and > 0");
  c = {};
  c.reset_jump_m = -2.0;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.reset_jump_m must be finite and > 0");
  c = {};
  c.standstill_mps = -0.5;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.standstill_mps must be finite and >= 0");
  c = {};
  c.reserve_lead_decel_mps2 = -1.0;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.reserve_lead_decel_mps2 must be finite and >= 0");
  c = {};
  c.reserve_detect_s = NAN;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.reserve_detect_s must be finite and >= 0");
  c = {};
  c.reserve_k_per_s = 0.0;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.reserve_k_per_s must be finite and > 0");
  c = {};
  c.reserve_max_brake_mps2 = -1.0;
  EXPECT_EQ(error_of(c), "sail::firmware config: aeb.reserve_max_brake_mps2 must be finite and > 0");
  c = {};
  c.reserve_lead_decel_mps2 = 0.0;  // off: no reserve
  EXPECT_EQ(error_of(c), "(no error)");
  EXPECT_EQ(error_of(EmergencyBrakeConfig{}), "(no error)");
}

TEST(FwAeb, ConfigRoundTripsThroughTheFirmwareConfig) {
  FirmwareConfig c;
  c.chain.aeb.enabled = false;
  c.chain.aeb.lag_s = 0.4;
  c.chain.aeb.trigger_margin_m = 3.0;
  c.chain.aeb.release_margin_m = 12.0;
  c.chain.aeb.decel_window_s = 0.25;
  c.chain.aeb.fast_window_s = 0.2;
  c.chain.aeb.fast_confirm_mps2 = 2.5;
  c.chain.aeb.reserve_lead_decel_mps2 = 5.0;
  c.chain.aeb.reserve_detect_s = 0.15;
  c.chain.aeb.reserve_k_per_s = 0.25;
  c.chain.aeb.reserve_max_brake_mps2 = 0.75;
  const nlohmann::json j = c.to_json();
  ASSERT_TRUE(j.contains("aeb"));
  EXPECT_EQ(j["aeb"]["enabled"], false);
  const FirmwareConfig back = FirmwareConfig::from_json(j);
  EXPECT_EQ(back.to_json(), j);
  EXPECT_FALSE(back.chain.aeb.enabled);
  EXPECT_DOUBLE_EQ(back.chain.aeb.lag_s, 0.4);
  EXPECT_DOUBLE_EQ(back.chain.aeb.trigger_margin_m, 3.0);
  EXPECT_DOUBLE_EQ(back.chain.aeb.release_margin_m, 12.0);
  EXPECT_DOUBLE_EQ(back.chain.aeb.decel_window_s, 0.25);
  EXPECT_DOUBLE_EQ(back.chain.aeb.fast_window_s, 0.2);
  EXPECT_DOUBLE_EQ(back.chain.aeb.fast_confirm_mps2, 2.5);
  EXPECT_EQ(j["aeb"]["fast_window_s"], 0.2);
  EXPECT_EQ(j["aeb"]["fast_confirm_mps2"], 2.5);
  EXPECT_DOUBLE_EQ(back.chain.aeb.reserve_lead_decel_mps2, 5.0);
  EXPECT_DOUBLE_EQ(back.chain.aeb.reserve_detect_s, 0.15);
  EXPECT_DOUBLE_EQ(back.chain.aeb.reserve_k_per_s, 0.25);
  EXPECT_DOUBLE_EQ(back.chain.aeb.reserve_max_brake_mps2, 0.75);
  EXPECT_EQ(j["aeb"]["reserve_lead_decel_mps2"], 5.0);
  EXPECT_DOUBLE_EQ(FirmwareConfig::from_text(R"({"aeb": {"reserve_lead_decel_mps2": 0}})").chain.aeb.reserve_lead_decel_mps2,
                   0.0);
  const FirmwareConfig off = FirmwareConfig::from_text(R"({"aeb": {"enabled": false}})");
  EXPECT_FALSE(off.chain.aeb.enabled);
  EXPECT_DOUBLE_EQ(off.chain.aeb.brake_mps2, 3.5);
  EXPECT_DOUBLE_EQ(off.chain.aeb.fast_window_s, 0.1);
  EXPECT_DOUBLE_EQ(FirmwareConfig::from_text(R"({"aeb": {"fast_window_s": 0}})").chain.aeb.fast_window_s, 0.0);
}

TEST(FwAeb, BadConfigKeysAreRefusedByTheParser) {
  EXPECT_EQ(config_error_of(R"({"aeb": {"enabled": 1}})"), "firmware config: aeb.enabled: expected true or false, got 1");
  EXPECT_EQ(config_error_of(R"({"aeb": {"lag_s": -1}})"), "firmware config: aeb.lag_s: expected a number >= 0, got -1");
  EXPECT_EQ(config_error_of(R"({"aeb": {"brake_mps2": 0}})"),
            "firmware config: aeb.brake_mps2: expected a number > 0, got 0");
  EXPECT_EQ(config_error_of(R"({"aeb": {"decel_window_s": "x"}})"),
            "firmware config: aeb.decel_window_s: expected a number > 0, got \"x\"");
  EXPECT_EQ(config_error_of(R"({"aeb": {"fast_window_s": -1}})"),
            "firmware config: aeb.fast_window_s: expected a number >= 0, got -1");
  EXPECT_EQ(config_error_of(R"({"aeb": {"fast_confirm_mps2": 0}})"),
            "firmware config: aeb.fast_confirm_mps2: expected a number > 0, got 0");
  EXPECT_EQ(config_error_of(R"({"aeb": {"trigger_margin_m": 20}})"),
            "firmware config: aeb.release_margin_m: expected trigger_margin_m <= release_margin_m");
  EXPECT_EQ(config_error_of(R"({"aeb": {"reserve_lead_decel_mps2": -6.5}})"),
            "firmware config: aeb.reserve_lead_decel_mps2: expected a number >= 0, got -6.5");
  EXPECT_EQ(config_error_of(R"({"aeb": {"reserve_k_per_s": 0}})"),
            "firmware config: aeb.reserve_k_per_s: expected a number > 0, got 0");
  EXPECT_EQ(config_error_of(R"({"aeb": {"margin": 3}})"), "firmware config: aeb.margin: unknown key");
}

TEST(FwAeb, ReserveAgainstHandValues) {
  const EmergencyBrakeConfig c;
  // Behind a lead at 30 m/s: it stops at -6.5 in 900/13 m; the ego, seen 0.1 s late,
  // holds 30 m/s for the lag 0.5 + 0.1 s and stops at -3.5 in 900/7 m; plus the 5 m margin.
  const double d30 = 0.6 * 30.0 + 900.0 / 7.0 - 900.0 / 13.0 + 5.0;  // 82.34 m
  const ReserveLimit at = reserve_limit(c, 30.0, Lead{d30, 30.0}, 0.0);
  EXPECT_NEAR(at.distance_m, d30, 1e-9);
  EXPECT_NEAR(at.u_mps2, 0.0, 1e-9);  // on the reserve, equal speeds: hold
  // 10 m short: u = k h / (dD/dv), dD/dv = lag + v / brake.
  EXPECT_NEAR(reserve_limit(c, 30.0, Lead{d30 - 10.0, 30.0}, 0.0).u_mps2, 0.5 * -10.0 / (0.6 + 30.0 / 3.5), 1e-6);
  // Far inside it (a close cut-in) it brakes no harder than reserve_max_brake_mps2: the
  // CBF and the AEB answer those.
  EXPECT_DOUBLE_EQ(reserve_limit(c, 30.0, Lead{20.0, 30.0}, 0.0).u_mps2, -1.0);
  // Closing at 1 m/s adds (v_l - v) / (dD/dv); the lead's own speed enters D only.
  const double d = 0.6 * 31.0 + 961.0 / 7.0 - 900.0 / 13.0 + 5.0;
  const ReserveLimit closing = reserve_limit(c, 31.0, Lead{d, 30.0}, 0.0);
  EXPECT_NEAR(closing.distance_m, d, 1e-9);
  EXPECT_NEAR(closing.u_mps2, -1.0 / (0.6 + 31.0 / 3.5), 1e-6);
  // Speeding up into the lag needs more room.
  EXPECT_GT(reserve_limit(c, 30.0, Lead{d30, 30.0}, 1.0).distance_m, d30 + 0.1);
  // None without a lead, with the reserve or the stage off, or slow behind a faster lead.
  EXPECT_EQ(reserve_limit(c, 30.0, std::nullopt, 0.0).u_mps2, INFINITY);
  EmergencyBrakeConfig off = c;
  off.reserve_lead_decel_mps2 = 0.0;
  EXPECT_EQ(reserve_limit(off, 30.0, Lead{20.0, 30.0}, 0.0).u_mps2, INFINITY);
  off = c;
  off.enabled = false;
  EXPECT_EQ(reserve_limit(off, 30.0, Lead{20.0, 30.0}, 0.0).u_mps2, INFINITY);
  const ReserveLimit slow = reserve_limit(c, 10.0, Lead{30.0, 30.0}, 0.0);
  EXPECT_EQ(slow.u_mps2, INFINITY);
  EXPECT_DOUBLE_EQ(slow.distance_m, 5.0);
  EXPECT_EQ(reserve_limit(c, NAN, Lead{30.0, 30.0}, 0.0).u_mps2, INFINITY);
}

TEST(FwAeb, ReserveLeavesThePapersFollowingAloneBelow23mps) {
  // Behind a lead within 5 m/s of the ego's speed, anywhere at or beyond the CBF's gap
  // t_min v + s_min, the reserve never asks for less than the paper's barrier up to 23 m/s:
  // there the paper's chain decides alone. (Behind a lead at the ego's speed the reserve
  // is the longer gap from 26.9 m/s on; behind one 5 m/s faster, by a few mm/s^2, from 23.5.)
  const EmergencyBrakeConfig c;
  const CbfFilter cbf;
  int states = 0;
  for (double v = 0.5; v <= 23.0; v += 0.5) {
    for (double dv = -5.0; dv <= 5.0; dv += 0.5) {
      const double v_l = std::max(v + dv, 0.0);
      const double need = 2.0 * v + 15.0;
      for (double s = need; s <= need + 100.0; s += 1.0) {
        const double u_cbf = cbf.step(CbfFilterInputs{v, Lead{s, v_l}, 0.0}).u_safe_mps2;
        ASSERT_GE(reserve_limit(c, v, Lead{s, v_l}, 0.0).u_mps2, u_cbf - 1e-9) << v << " " << v_l << " " << s;
        ++states;
      }
    }
  }
  EXPECT_GT(states, 90000);
  // At 30 m/s the reserve (82.3 m) is longer than the CBF's 75 m, and holds the car back there.
  EXPECT_LT(reserve_limit(c, 30.0, Lead{76.0, 30.0}, 0.0).u_mps2, cbf.step(CbfFilterInputs{30.0, Lead{76.0, 30.0}, 0.0}).u_safe_mps2);
  EXPECT_LT(reserve_limit(c, 30.0, Lead{76.0, 30.0}, 0.0).u_mps2, 0.0);
}

// A small closed loop: the chain at 100 Hz, the radar's spacing and lead speed held at
// 20 Hz, the car following the command after a pure 0.35 s dead time (the calibrated
// RAV4's), the ego following at the CBF's equilibrium gap 2 v + 15 m when the lead brakes
// at t = 5 s at lead_decel down to to_speed. Returns the smallest gap.
struct LoopResult {
  double min_gap_m = INFINITY;
  bool fired = false;
  double fired_t_s = NAN;
  bool released = false;
  bool jerk_bypassed = false;  // one step's command fell faster than the jerk limit allows
  bool aeb_seen = false;
};

LoopResult follow_and_brake(double v0, double lead_decel, double to_speed, bool aeb_on) {
  ControlChainConfig cfg;
  cfg.aeb.enabled = aeb_on;
  ControlChain chain(cfg);
  const double dt = 0.01;
  double v = v0, v_l = v0, gap = 2.0 * v0 + 15.0;
  std::deque<double> pipe(35, 0.0);
  double meas_gap = gap, meas_vl = v_l, last_u = 0.0;
  LoopResult r;
  for (int k = 0; k < 4000; ++k) {
    const double t = k * dt;
    if (k % 5 == 0) {
      meas_gap = gap;
      meas_vl = v_l;
    }
    ChainInputs in;
    in.v_mps = v;
    in.driver_set_speed_mps = v0;
    in.cruise_state = 8;
    in.gas_released = true;
    in.lead = Lead{meas_gap, meas_vl};
    in.lead_track = 0;
    const ChainOutputs o = chain.step(in, dt);
    if (o.aeb_fired && !r.fired) {
      r.fired = true;
      r.fired_t_s = t;
    }
    if (o.mode == ControlMode::aeb) r.aeb_seen = true;
    if (r.fired && !o.aeb_active) r.released = true;
    if (last_u - o.u_cmd_mps2 > cfg.limits.jerk_max_mps3 * dt + 1e-9) r.jerk_bypassed = true;
    last_u = o.u_cmd_mps2;
    pipe.push_back(o.u_cmd_mps2);
    double a = pipe.front();
    pipe.pop_front();
    if (v <= 0.0 && a < 0.0) a = 0.0;
    const bool braking = t >= 5.0 && v_l > to_speed;
    const double v_l2 = braking ? std::max(v_l + lead_decel * dt, to_speed) : v_l;
    const double v2 = std::max(v + a * dt, 0.0);
    gap += 0.5 * (v_l + v_l2) * dt - 0.5 * (v + v2) * dt;
    v = v2;
    v_l = v_l2;
    r.min_gap_m = std::min(r.min_gap_m, gap);
  }
  return r;
}

TEST(FwAeb, FiresEarlyEnoughOnAHardLeadBrake) {
  // The safety sweep's job 114: 25 m/s, the lead brakes at -6.5 m/s^2 to a stop. The
  // paper's CBF alone collides; with emergency braking the ego stops short.
  const LoopResult off = follow_and_brake(25.0, -6.5, 0.0, false);
  const LoopResult on = follow_and_brake(25.0, -6.5, 0.0, true);
  EXPECT_LT(off.min_gap_m, 0.0);
  EXPECT_FALSE(off.aeb_seen);
  EXPECT_GT(on.min_gap_m, 5.0);
  ASSERT_TRUE(on.fired);
  EXPECT_LT(on.fired_t_s, 5.25);  // within 0.25 s of the lead's brake
  EXPECT_TRUE(on.jerk_bypassed);
  // At -8 m/s^2 from 25 m/s (braking at -3.5 after the lag keeps about 6 m), and at
  // -6.5 from 30 m/s (5 m): both collide without it and stop short with it.
  EXPECT_LT(follow_and_brake(25.0, -8.0, 0.0, false).min_gap_m, 0.0);
  EXPECT_GT(follow_and_brake(25.0, -8.0, 0.0, true).min_gap_m, 1.0);
  EXPECT_LT(follow_and_brake(30.0, -6.5, 0.0, false).min_gap_m, -10.0);
  EXPECT_GT(follow_and_brake(30.0, -6.5, 0.0, true).min_gap_m, 0.0);
  // At -8 from 30 m/s to a stop nothing at -3.5 m/s^2 avoids it (the lead stops in 56 m,
  // the ego needs 10.5 + 129 m from 75 m behind): the stage still cuts the impact.
  EXPECT_GT(follow_and_brake(30.0, -8.0, 0.0, true).min_gap_m, follow_and_brake(30.0, -8.0, 0.0, false).min_gap_m + 5.0);
  // At 30 m/s a lead braking at -5 m/s^2 to a stop: a near miss without, metres with.
  EXPECT_LT(follow_and_brake(30.0, -5.0, 0.0, false).min_gap_m, 2.0);
  EXPECT_GT(follow_and_brake(30.0, -5.0, 0.0, true).min_gap_m, 8.0);
  // A lead braking at -8 from 30 m/s down to 10 m/s: the CBF alone keeps a gap, and the
  // stage brakes too (it fires), keeping more.
  const LoopResult to10_off = follow_and_brake(30.0, -8.0, 10.0, false);
  const LoopResult to10_on = follow_and_brake(30.0, -8.0, 10.0, true);
  EXPECT_TRUE(to10_on.fired);
  EXPECT_TRUE(to10_on.released);
  EXPECT_GT(to10_on.min_gap_m, to10_off.min_gap_m);
  EXPECT_GT(to10_on.min_gap_m, 0.0);
}

TEST(FwAeb, QuietInModerateBraking) {
  // A lead braking at -3.5 m/s^2 (the ego's own limit) to a stop: the CBF copes alone.
  const LoopResult r = follow_and_brake(30.0, -3.5, 0.0, true);
  EXPECT_FALSE(r.fired);
  EXPECT_GT(r.min_gap_m, 10.0);
  EXPECT_FALSE(follow_and_brake(20.0, -2.0, 8.0, true).fired);
}

TEST(FwAeb, QuietInSteadyFollowingAtTheCbfGap) {
  EmergencyBrake b;
  for (int k = 0; k < 3000; ++k) {
    // Radar noise on the lead speed, +-0.05 m/s at 20 Hz.
    const double noise = ((k / 5) % 2 == 0 ? 0.05 : -0.05);
    const EmergencyBrakeOutputs o = b.step(aeb_at(2.0 * 30.0 + 15.0, 30.0, 30.0 + noise), 0.01);
    ASSERT_FALSE(o.active) << k;
    ASSERT_GT(o.predicted_gap_m, 50.0) << k;
  }
}

TEST(FwAeb, QuietInASlowApproach) {
  // Closing at 3 m/s from 80 m onto a steady lead at 20 m/s, the gap shrinking each step.
  EmergencyBrake b;
  double s = 80.0;
  for (int k = 0; k < 1500; ++k) {
    const EmergencyBrakeOutputs o = b.step(aeb_at(s, 23.0, 20.0), 0.01);
    ASSERT_FALSE(o.active) << k;
    s -= 3.0 * 0.01;
  }
  EXPECT_LT(s, 40.0);
}

TEST(FwAeb, QuietWithALeadPullingAway) {
  EmergencyBrake b;
  double s = 20.0, v_l = 25.0;
  for (int k = 0; k < 1000; ++k) {
    const EmergencyBrakeOutputs o = b.step(aeb_at(s, 25.0, v_l), 0.01);
    ASSERT_FALSE(o.active) << k;
    EXPECT_DOUBLE_EQ(o.lead_accel_mps2, 0.0);  // speeding up counts as steady
    v_l += 1.5 * 0.01;
    s += (v_l - 25.0) * 0.01;
  }
}

TEST(FwAeb, FiresOnAClosePredictionAndReleasesWithHysteresis) {
  EmergencyBrake b;
  // A stopped obstacle 60 m ahead at 20 m/s: 60 - 10 - 57.1 < 5: fires at once.
  EmergencyBrakeOutputs o = b.step(aeb_at(60.0, 20.0, 0.0), 0.01);
  EXPECT_TRUE(o.active);
  EXPECT_TRUE(o.fired);
  EXPECT_DOUBLE_EQ(o.u_mps2, -3.5);
  o = b.step(aeb_at(60.0, 20.0, 0.0), 0.01);
  EXPECT_TRUE(o.active);
  EXPECT_FALSE(o.fired);
  // Between the margins (7 m predicted): still active, however long.
  const double s_mid = 7.0 + 10.0 + 400.0 / 7.0;
  for (int k = 0; k < 200; ++k) ASSERT_TRUE(b.step(aeb_at(s_mid, 20.0, 0.0), 0.01).active) << k;
  // Above the release margin: released only after release_hold_s (0.5 s).
  const double s_ok = 11.0 + 10.0 + 400.0 / 7.0;
  for (int k = 0; k < 49; ++k) ASSERT_TRUE(b.step(aeb_at(s_ok, 20.0, 0.0), 0.01).active) << k;
  o = b.step(aeb_at(s_ok, 20.0, 0.0), 0.01);
  o = b.step(aeb_at(s_ok, 20.0, 0.0), 0.01);
  EXPECT_FALSE(o.active);
  EXPECT_TRUE(std::isinf(o.u_mps2));
  // A dip below the release margin restarts the hold.
  EXPECT_TRUE(b.step(aeb_at(60.0, 20.0, 0.0), 0.01).active);
  for (int k = 0; k < 30; ++k) b.step(aeb_at(s_ok, 20.0, 0.0), 0.01);
  EXPECT_TRUE(b.step(aeb_at(s_mid, 20.0, 0.0), 0.01).active);
  for (int k = 0; k < 30; ++k) ASSERT_TRUE(b.step(aeb_at(s_ok, 20.0, 0.0), 0.01).active) << k;
  // Standstill releases; not armed (controls not allowed) releases and stays released.
  EXPECT_FALSE(b.step(aeb_at(5.0, 0.0, 0.0), 0.01).active);
  EmergencyBrakeInputs off = aeb_at(60.0, 20.0, 0.0);
  off.armed = false;
  EXPECT_FALSE(b.step(off, 0.01).active);
}

TEST(FwAeb, DisabledNeverFires) {
  EmergencyBrakeConfig c;
  c.enabled = false;
  EmergencyBrake b(c);
  const EmergencyBrakeOutputs o = b.step(aeb_at(30.0, 20.0, 0.0), 0.01);
  EXPECT_FALSE(o.active);
  EXPECT_LT(o.predicted_gap_m, 0.0);  // still computed, for the log
}

TEST(FwAeb, LeadDecelerationEstimateAndItsRestarts) {
  EmergencyBrake b;
  double v_l = 30.0;
  EmergencyBrakeOutputs o;
  for (int k = 0; k < 100; ++k) {
    o = b.step(aeb_at(200.0, 30.0, v_l), 0.01);
    if (k % 5 == 4) v_l -= 4.0 * 0.05;  // 20 Hz updates of a lead braking at -4
  }
  EXPECT_NEAR(o.lead_accel_mps2, -4.0, 0.5);
  // Another track (a new lead): the estimate starts again from nothing.
  EmergencyBrakeInputs in = aeb_at(200.0, 30.0, v_l);
  in.lead_track = 7;
  EXPECT_DOUBLE_EQ(b.step(in, 0.01).lead_accel_mps2, 0.0);
  // No track matched (v_l is the ego's own speed): no estimate.
  in.lead_track = -1;
  EXPECT_DOUBLE_EQ(b.step(in, 0.01).lead_accel_mps2, 0.0);
  // Estimates are clamped to decel_max_mps2.
  EmergencyBrake c;
  double w = 30.0;
  for (int k = 0; k < 40; ++k) {
    o = c.step(aeb_at(200.0, 30.0, w), 0.01);
    w -= 0.5;  // -50 m/s^2
  }
  EXPECT_DOUBLE_EQ(o.lead_accel_mps2, -10.0);
}

// The stage alone at 100 Hz behind a lead at the CBF gap (2 v + 15 m) from 30 m/s, the
// radar's lead speed held at 20 Hz (updates at t = 0, 0.05, ...), the lead braking at
// lead_decel from t = 5.00 s (an update instant) to a stop, the ego holding 30 m/s.
// Returns when the stage fired (NaN: never within 6 s).
double aeb_fire_time_s(const EmergencyBrakeConfig& cfg, double lead_decel) {
  EmergencyBrake b(cfg);
  const double dt = 0.01;
  double meas_vl = 30.0, gap = 75.0;
  for (int k = 0; k <= 600; ++k) {
    const double t = k * dt;
    const double v_l = std::max(0.0, 30.0 + lead_decel * std::max(0.0, t - 5.0));
    if (k % 5 == 0) meas_vl = v_l;
    if (b.step(aeb_at(gap, 30.0, meas_vl), dt).fired) return t;
    const double v_l2 = std::max(0.0, 30.0 + lead_decel * std::max(0.0, t + dt - 5.0));
    gap += 0.5 * (v_l + v_l2) * dt - 30.0 * dt;
  }
  return NAN;
}

TEST(FwAeb, FastOnsetEstimateFiresOnTheSecondUpdateOfAHardBrake) {
  // The safety sweep's jobs 140-144: from 30 m/s the lead brakes at -6.5 to a stop. The
  // updates at 5.05 and 5.10 s each show the lead 0.325 m/s slower: both halves of the
  // 0.1 s fast window fall at 6.5 m/s^2, the prediction with -6.5 (75 + 29.35^2/13 - 15
  // - 30^2/7 = -2.3 m) is below the 5 m margin, so it fires at the second update.
  const EmergencyBrakeConfig on;
  EXPECT_NEAR(aeb_fire_time_s(on, -6.5), 5.10, 1e-9);
  // The least-squares slope alone (fast_window_s 0) fires only when its three updates are
  // all past the onset, 0.05 s (1.5 m at 30 m/s) later.
  EmergencyBrakeConfig ls_only;
  ls_only.fast_window_s = 0.0;
  const double t_ls = aeb_fire_time_s(ls_only, -6.5);
  EXPECT_GE(t_ls, 5.15 - 1e-9);
  EXPECT_LT(t_ls, 5.20);
  // -8 from 30 m/s: also on the second update.
  EXPECT_NEAR(aeb_fire_time_s(on, -8.0), 5.10, 1e-9);
  // A lead braking at -3.5 (the ego's own limit) at the CBF gap never needs it.
  EXPECT_TRUE(std::isnan(aeb_fire_time_s(on, -3.5)));
}

TEST(FwAeb, FastOnsetEstimateNeedsTwoUpdates) {
  EmergencyBrake b;
  const double dt = 0.01;
  EmergencyBrakeOutputs o;
  // Steady following at the CBF gap, then one radar update 0.4 m/s low (an outlier of
  // -8 m/s^2 over its 0.05 s, far beyond the 1.4 m/s^2 noise of one update), then the true
  // speed again: the first half of the window falls fast only at the outlier, the second
  // only a radar update later, when the first rises: never both.
  for (int k = 0; k < 600; ++k) {
    const bool outlier = k >= 500 && k < 505;
    o = b.step(aeb_at(75.0, 30.0, outlier ? 29.6 : 30.0), dt);
    ASSERT_FALSE(o.active) << k;
    ASSERT_DOUBLE_EQ(o.lead_accel_fast_mps2, 0.0) << k;
    ASSERT_GT(o.predicted_gap_m, 30.0) << k;
  }
  // Trusted alone, that update would have fired it: -8 m/s^2 predicts a collision.
  EXPECT_LT(predicted_min_gap_m(75.0, 30.0, 29.6, -8.0, 0.0, 0.5, 3.5), 0.0);
  // Two consecutive updates each 0.4 m/s lower: confirmed, -8 m/s^2 over the 0.1 s.
  EmergencyBrake c;
  double v_l = 30.0;
  for (int k = 0; k < 100; ++k) c.step(aeb_at(75.0, 30.0, v_l), dt);
  v_l -= 0.4;
  for (int k = 0; k < 5; ++k) o = c.step(aeb_at(75.0, 30.0, v_l), dt);
  EXPECT_DOUBLE_EQ(o.lead_accel_fast_mps2, 0.0);  // one update: not yet
  EXPECT_FALSE(o.active);
  v_l -= 0.4;
  o = c.step(aeb_at(75.0, 30.0, v_l), dt);
  EXPECT_NEAR(o.lead_accel_fast_mps2, -8.0, 1e-9);
  EXPECT_LE(o.lead_accel_mps2, o.lead_accel_ls_mps2);  // the harsher of the two is used
  EXPECT_NEAR(o.lead_accel_mps2, -8.0, 1e-9);
  EXPECT_TRUE(o.fired);
  // A slow fall (2 m/s^2, below fast_confirm_mps2) is the least-squares slope's alone.
  EmergencyBrake d;
  v_l = 30.0;
  for (int k = 0; k < 300; ++k) {
    o = d.step(aeb_at(75.0, 30.0, v_l), dt);
    if (k % 5 == 4) v_l -= 2.0 * 0.05;
    ASSERT_DOUBLE_EQ(o.lead_accel_fast_mps2, 0.0) << k;
  }
  EXPECT_NEAR(o.lead_accel_mps2, -2.0, 0.4);
}

TEST(FwAeb, FastOnsetEstimateQuietInNoisySteadyFollowing) {
  // 200 seeds of 60 s each, following at the CBF gap at 15, 25 and 35 m/s, the radar's
  // relative speed with the bench's noise (0.05 m/s sd) and 0.025 m/s resolution at 20 Hz:
  // it never fires, and the fast estimate is never confirmed.
  int confirmed = 0;
  double harshest = 0.0;
  for (unsigned seed = 1; seed <= 200; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.05);
    const double v = 15.0 + 10.0 * (seed % 3);
    EmergencyBrake b;
    double meas_vl = v;
    for (int k = 0; k < 6000; ++k) {
      if (k % 5 == 0) meas_vl = v + std::round(noise(rng) / 0.025) * 0.025;
      const EmergencyBrakeOutputs o = b.step(aeb_at(2.0 * v + 15.0, v, meas_vl), 0.01);
      ASSERT_FALSE(o.active) << seed << " " << k;
      if (o.lead_accel_fast_mps2 < 0.0) ++confirmed;
      harshest = std::min(harshest, o.lead_accel_fast_mps2);
    }
  }
  // Both halves beyond -3 m/s^2 needs two consecutive updates each 0.15 m/s (2.1 sd of an
  // update's difference) low, the second difference against the first's correlation of
  // -0.5: in these 240,000 updates it never happens.
  EXPECT_EQ(confirmed, 0);
  EXPECT_DOUBLE_EQ(harshest, 0.0);
}

TEST(FwAeb, JerkBypassOnlyWhileActive) {
  // In the chain, past the engage hold, with a lead that needs emergency braking: the
  // command goes to limits.u_min_mps2 in one step; without it, the jerk limit holds.
  for (const bool enabled : {true, false}) {
    ControlChainConfig cfg;
    cfg.aeb.enabled = enabled;
    ControlChain chain(cfg);
    ChainInputs in;
    in.v_mps = 20.0;
    in.driver_set_speed_mps = 20.0;
    in.cruise_state = 8;
    in.gas_released = true;
    in.lead = Lead{100.0, 20.0};
    for (int k = 0; k < 150; ++k) chain.step(in, 0.01);  // past the 1 s hold, steady
    in.lead = Lead{50.0, 0.0};  // a stopped car where the lead was
    const ChainOutputs o = chain.step(in, 0.01);
    if (enabled) {
      EXPECT_EQ(o.mode, ControlMode::aeb);
      EXPECT_TRUE(o.aeb_active);
      EXPECT_DOUBLE_EQ(o.u_limited_mps2, -3.5);
      EXPECT_DOUBLE_EQ(o.u_cmd_mps2, -3.5);
      EXPECT_EQ(to_string(o.mode), "aeb");
    } else {
      EXPECT_EQ(o.mode, ControlMode::cbf);
      EXPECT_NEAR(o.u_limited_mps2, -0.04, 1e-9);  // 4 m/s^3 for 10 ms
    }
  }
  // Once released, the jerk limit applies again from -3.5 upwards.
  ControlChain chain;
  ChainInputs in;
  in.v_mps = 20.0;
  in.driver_set_speed_mps = 20.0;
  in.cruise_state = 8;
  in.gas_released = true;
  in.lead = Lead{100.0, 20.0};
  for (int k = 0; k < 150; ++k) chain.step(in, 0.01);
  in.lead = Lead{50.0, 0.0};
  ASSERT_TRUE(chain.step(in, 0.01).aeb_active);
  in.lead = Lead{150.0, 20.0};
  ChainOutputs o;
  int k = 0;
  for (; k < 200; ++k) {
    o = chain.step(in, 0.01);
    if (!o.aeb_active) break;
    ASSERT_DOUBLE_EQ(o.u_limited_mps2, -3.5) << k;
  }
  EXPECT_GE(k, 49);  // release_hold_s
  EXPECT_NE(o.mode, ControlMode::aeb);
  EXPECT_NEAR(o.u_limited_mps2, -3.5 + 0.04, 1e-9);  // the first step up: one jerk step
  o = chain.step(in, 0.01);
  EXPECT_NEAR(o.u_limited_mps2, -3.5 + 0.08, 1e-9);
}

TEST(FwAeb, FirmwareReportsItInTelemetryAndCounters) {
  Firmware fw;
  const Counters& c = fw.counters();
  EXPECT_EQ(c.aeb_activations, 0u);
  bool found = false;
  for (const auto& [name, value] : c.items())
    if (name == "aeb_activations") found = true;
  EXPECT_TRUE(found);
  Telemetry t;
  t.aeb_active = true;
  EXPECT_NE(t.line().find(" cbf=0 aeb=1 "), std::string::npos);
}

}  // namespace
}  // namespace sail::firmware
