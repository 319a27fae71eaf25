#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include "sail/firmware/control_chain.hpp"

namespace sail::firmware {
namespace {

ChainInputs engaged_inputs(double v) {
  ChainInputs in;
  in.v_mps = v;
  in.driver_set_speed_mps = 30.0;
  in.cruise_state = 8;
  in.gas_released = true;
  in.brake_pressed = false;
  return in;
}

TEST(FwChain, DisengagedTracksTheMeasuredSpeedAndSendsZero) {
  ControlChain c;
  ChainInputs in = engaged_inputs(22.0);
  in.cruise_state = 0;
  in.in_corridor = true;
  in.vsl_speed_mps = 15.0;
  in.vsl_fresh = true;
  const ChainOutputs o = c.step(in, 0.01);
  EXPECT_FALSE(o.allowed);
  EXPECT_EQ(o.source, SetpointSource::measured);
  EXPECT_DOUBLE_EQ(o.v_gr_mps, 22.0);
  EXPECT_DOUBLE_EQ(o.ramp_mps, 22.0);
  EXPECT_DOUBLE_EQ(o.u_nom_mps2, 0.0);
  EXPECT_DOUBLE_EQ(o.u_cmd_mps2, 0.0);
  EXPECT_EQ(o.why, EngagementReason::cruise_not_engaged);
}

TEST(FwChain, StagesInOrderWithHandValues) {
  ControlChain c;
  ChainInputs in = engaged_inputs(25.0);
  in.cruise_state = 0;
  c.step(in, 0.01);  // disengaged: ramp at 25
  in.cruise_state = 8;
  in.in_corridor = true;
  in.vsl_speed_mps = 20.0;
  in.vsl_fresh = true;
  ChainOutputs o = c.step(in, 0.01);
  EXPECT_EQ(o.source, SetpointSource::vsl);
  EXPECT_EQ(o.mux_why, MuxReason::vsl);
  EXPECT_DOUBLE_EQ(o.v_gr_mps, 20.0);
  EXPECT_NEAR(o.ramp_mps, 24.98, 1e-12);           // -2 m/s per s for 10 ms
  EXPECT_NEAR(o.u_nom_mps2, 0.8 * -0.02, 1e-12);   // k_p (ramp - v)
  EXPECT_TRUE(std::isinf(o.u_safe_mps2));          // no lead
  EXPECT_EQ(o.mode, ControlMode::nominal);
  EXPECT_NEAR(o.u_limited_mps2, -0.016, 1e-12);
  EXPECT_DOUBLE_EQ(o.u_cmd_mps2, 0.0);             // engage hold
  EXPECT_EQ(o.why, EngagementReason::engage_hold);

  // A close lead: the CBF decides. s = 50, v = 25, v_l = 20 -> u_safe = -3.25.
  in.lead = Lead{50.0, 20.0};
  o = c.step(in, 0.01);
  EXPECT_NEAR(o.u_safe_mps2, -3.25, 1e-12);
  EXPECT_EQ(o.mode, ControlMode::cbf);
  EXPECT_NEAR(o.u_min_mps2, -3.25, 1e-12);
  EXPECT_NEAR(o.u_limited_mps2, -0.04, 1e-12);  // jerk-limited from the zero sent
  EXPECT_DOUBLE_EQ(o.u_cmd_mps2, 0.0);          // still in the hold
}

TEST(FwChain, AfterTheHoldTheCommandRisesFromZeroAtTheJerkLimit) {
  ControlChain c;
  ChainInputs in = engaged_inputs(20.0);
  in.driver_set_speed_mps = 30.0;
  ChainOutputs o;
  for (int k = 0; k < 100; ++k) {
    o = c.step(in, 0.01);
    ASSERT_DOUBLE_EQ(o.u_cmd_mps2, 0.0) << k;
  }
  o = c.step(in, 0.01);  // since_allowed = 1.00 s (floating: just at or past the hold)
  if (o.why == EngagementReason::engage_hold) o = c.step(in, 0.01);
  EXPECT_EQ(o.why, EngagementReason::active);
  EXPECT_NEAR(o.u_cmd_mps2, 0.04, 1e-12);
  EXPECT_EQ(o.source, SetpointSource::driver_set);
  EXPECT_EQ(o.mux_why, MuxReason::outside_corridor);
}

TEST(FwChain, ModeNames) {
  EXPECT_EQ(to_string(ControlMode::cbf), "cbf");
  EXPECT_EQ(to_string(ControlMode::nominal), "nominal");
}

// Random inputs: engagement toggles, staleness, leads appearing, VSL changes, jittery dt.
TEST(FwChainInvariant, CommandWithinLimitsJerkLimitedAndRampWithinRates) {
  const ControlChainConfig cfg;
  long active_steps = 0;
  long cbf_active_steps = 0;
  long zeroed_steps = 0;
  for (unsigned seed = 1; seed <= 100; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> dt_d(0.005, 0.05);
    std::uniform_real_distribution<double> speed_d(0.0, 35.0);
    std::uniform_real_distribution<double> gap_d(1.0, 150.0);
    std::uniform_real_distribution<double> age_d(0.0, 0.6);
    std::uniform_real_distribution<double> accel_d(-3.0, 3.0);
    std::bernoulli_distribution rare(0.01);
    std::bernoulli_distribution often(0.2);
    ControlChain c;
    ChainInputs in = engaged_inputs(speed_d(rng));
    double prev_cmd = 0.0;
    bool prev_active = false;
    double prev_ramp = 0.0;
    bool first = true;
    for (int k = 0; k < 3000; ++k) {
      const double dt = dt_d(rng);
      if (rare(rng)) in.cruise_state = in.cruise_state >= 8 ? 3 : 8;
      if (rare(rng)) in.brake_pressed = !in.brake_pressed;
      if (rare(rng)) in.gas_released = !in.gas_released;
      if (rare(rng)) in.in_corridor = !in.in_corridor;
      if (rare(rng)) in.vsl_speed_mps = speed_d(rng);
      if (rare(rng)) in.vsl_fresh = !in.vsl_fresh;
      if (rare(rng)) in.lead = in.lead ? std::nullopt : std::optional<Lead>(Lead{gap_d(rng), speed_d(rng)});
      if (rare(rng)) in.speed_age_s = often(rng) ? age_d(rng) : 0.0;
      in.cancel_request = rare(rng);
      in.v_mps = std::clamp(in.v_mps + accel_d(rng) * dt, 0.0, 40.0);
      if (in.lead) in.lead->spacing_m = std::max(0.5, in.lead->spacing_m + (in.lead->lead_speed_mps - in.v_mps) * dt);

      const ChainOutputs o = c.step(in, dt);
      ASSERT_GE(o.u_cmd_mps2, cfg.limits.u_min_mps2);
      ASSERT_LE(o.u_cmd_mps2, cfg.limits.u_max_mps2);
      const bool active = o.why == EngagementReason::active;
      active_steps += active ? 1 : 0;
      zeroed_steps += active ? 0 : 1;
      cbf_active_steps += (active && o.mode == ControlMode::cbf) ? 1 : 0;
      if (!active) {
        ASSERT_DOUBLE_EQ(o.u_cmd_mps2, 0.0);
      } else {
        // From the previous command, or from the zero sent before (re)activation.
        // Emergency braking goes to the car's limit at once, past the jerk limit.
        const double from = prev_active ? prev_cmd : 0.0;
        if (o.aeb_active)
          ASSERT_DOUBLE_EQ(o.u_cmd_mps2, cfg.limits.u_min_mps2);
        else
          ASSERT_LE(std::abs(o.u_cmd_mps2 - from), cfg.limits.jerk_max_mps3 * dt + 1e-12) << "seed " << seed << " k " << k;
      }
      ASSERT_EQ(o.mode == ControlMode::aeb, o.aeb_active);
      ASSERT_EQ(o.mode == ControlMode::cbf, !o.aeb_active && std::min(o.u_safe_mps2, o.u_reserve_mps2) < o.u_nom_mps2);
      ASSERT_EQ(o.reserve_active, o.u_reserve_mps2 < std::min(o.u_nom_mps2, o.u_safe_mps2));
      ASSERT_DOUBLE_EQ(o.u_min_mps2,
                       std::min({o.u_nom_mps2, o.u_safe_mps2, o.u_reserve_mps2, o.aeb_active ? -3.5 : INFINITY}));
      // Not allowed: the ramp sits on the measured speed (engaging starts from it); allowed:
      // it moves within its rates from wherever it was.
      if (!o.allowed) {
        ASSERT_DOUBLE_EQ(o.ramp_mps, in.v_mps);
      } else if (!first) {
        const double d = o.ramp_mps - prev_ramp;
        ASSERT_LE(d, cfg.ramp.up_rate_mps2 * dt + 1e-12);
        ASSERT_GE(d, -cfg.ramp.down_rate_mps2 * dt - 1e-12);
      }
      first = false;
      prev_ramp = o.ramp_mps;
      prev_cmd = o.u_cmd_mps2;
      prev_active = active;
    }
  }
  // The random walk covers both sending and zeroed steps, and the CBF deciding.
  EXPECT_GT(active_steps, 10000);
  EXPECT_GT(zeroed_steps, 10000);
  EXPECT_GT(cbf_active_steps, 1000);
}

// Closed loop behind a slower lead (ego integrates the command it sends): the command
// never exceeds the safety filter's bound and the time-gap barrier is kept.
TEST(FwChainInvariant, LeadClosingInCommandNeverAboveUSafe) {
  for (unsigned seed = 1; seed <= 100; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> v0_d(15.0, 30.0);
    std::uniform_real_distribution<double> closing_d(2.0, 5.0);
    std::uniform_real_distribution<double> h0_d(60.0, 100.0);
    std::uniform_real_distribution<double> above_d(0.0, 1.0);
    std::uniform_real_distribution<double> dt_d(0.008, 0.012);
    ControlChain c;
    const CbfFilterConfig& cbf = c.config().cbf;
    double v = v0_d(rng);
    const double v_l = v - closing_d(rng);
    double s = cbf.t_min_s * v + cbf.s_min_m + h0_d(rng);
    ChainInputs in = engaged_inputs(v);
    in.in_corridor = true;
    in.vsl_speed_mps = v + above_d(rng);
    in.vsl_fresh = true;
    bool cbf_seen = false;
    for (int k = 0; k < 12000; ++k) {
      const double dt = dt_d(rng);
      in.v_mps = v;
      in.lead = Lead{s, v_l};
      const ChainOutputs o = c.step(in, dt);
      ASSERT_LE(o.u_cmd_mps2, o.u_safe_mps2 + 1e-9) << "seed " << seed << " k " << k;
      cbf_seen = cbf_seen || o.mode == ControlMode::cbf;
      v = std::max(0.0, v + o.u_cmd_mps2 * dt);
      s += (v_l - v) * dt;
      ASSERT_GT(s, cbf.t_min_s * v + cbf.s_min_m - 1.0) << "seed " << seed << " k " << k;
    }
    EXPECT_TRUE(cbf_seen) << "seed " << seed;
    EXPECT_NEAR(v, v_l, 0.5) << "seed " << seed;  // settles behind the lead
  }
}

}  // namespace
}  // namespace sail::firmware
