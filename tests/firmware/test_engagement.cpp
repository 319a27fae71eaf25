#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "sail/firmware/engagement.hpp"

namespace sail::firmware {
namespace {

EngagementInputs engaged(double u = 1.0) {
  EngagementInputs in;
  in.cruise_state = 8;
  in.gas_released = true;
  in.brake_pressed = false;
  in.u_cmd_mps2 = u;
  return in;
}

// Steps `e` with `in` for `t` seconds at `dt` and returns the last output.
EngagementOutputs run(Engagement& e, const EngagementInputs& in, double t, double dt) {
  EngagementOutputs o;
  const int n = static_cast<int>(t / dt + 0.5);
  for (int k = 0; k < n; ++k) o = e.step(in, dt);
  return o;
}

TEST(FwEngagement, Defaults) {
  const EngagementConfig c;
  EXPECT_EQ(c.cruise_state_engaged, 8);
  EXPECT_DOUBLE_EQ(c.engage_hold_s, 1.0);
  EXPECT_DOUBLE_EQ(c.cancel_hold_s, 3.0);
  EXPECT_DOUBLE_EQ(c.stale_cycles, 10.0);
  const Engagement e;
  EXPECT_DOUBLE_EQ(e.speed_stale_after_s(), 10.0 * c.speed_cycle_s);
  EXPECT_DOUBLE_EQ(e.lead_stale_after_s(), 10.0 * c.lead_cycle_s);
  EXPECT_DOUBLE_EQ(e.cruise_stale_after_s(), 10.0 * c.cruise_cycle_s);
}

TEST(FwEngagement, ControlsAllowedRule) {
  const Engagement e;
  for (int cs = 0; cs < 16; ++cs) {
    for (const bool gas_released : {false, true}) {
      for (const bool brake : {false, true}) {
        EngagementInputs in = engaged();
        in.cruise_state = cs;
        in.gas_released = gas_released;
        in.brake_pressed = brake;
        EXPECT_EQ(e.controls_allowed(in), cs >= 8 && gas_released && !brake) << cs << gas_released << brake;
      }
    }
  }
}

TEST(FwEngagement, ZeroForOneSecondAfterControlsBecomeAllowed) {
  for (const double dt : {0.01, 0.033}) {
    Engagement e;
    EngagementInputs off = engaged(1.2);
    off.cruise_state = 7;
    EngagementOutputs o = run(e, off, 2.0, dt);
    EXPECT_FALSE(o.allowed);
    EXPECT_EQ(o.why, EngagementReason::cruise_not_engaged);
    EXPECT_DOUBLE_EQ(o.u_send_mps2, 0.0);
    // Engage: the first allowed step is t = 0.
    double t = 0.0;
    o = e.step(engaged(1.2), dt);
    EXPECT_TRUE(o.allowed);
    EXPECT_EQ(o.why, EngagementReason::engage_hold);
    while (t + dt <= 0.99 + 1e-9) {
      o = e.step(engaged(1.2), dt);
      t += dt;
      ASSERT_DOUBLE_EQ(o.u_send_mps2, 0.0) << "t " << t;
      ASSERT_EQ(o.why, EngagementReason::engage_hold);
    }
    while (t < 1.01 - 1e-9) {
      o = e.step(engaged(1.2), dt);
      t += dt;
    }
    EXPECT_DOUBLE_EQ(o.u_send_mps2, 1.2) << "dt " << dt << " t " << t;
    EXPECT_EQ(o.why, EngagementReason::active);
    EXPECT_FALSE(o.zeroed);
  }
}

TEST(FwEngagement, AtExactly99And101Centiseconds) {
  Engagement e;
  const double dt = 0.01;
  EngagementOutputs o = e.step(engaged(0.7), dt);  // t = 0
  for (int k = 1; k <= 99; ++k) o = e.step(engaged(0.7), dt);
  EXPECT_NEAR(o.since_allowed_s, 0.99, 1e-9);
  EXPECT_DOUBLE_EQ(o.u_send_mps2, 0.0);
  o = e.step(engaged(0.7), dt);
  o = e.step(engaged(0.7), dt);
  EXPECT_NEAR(o.since_allowed_s, 1.01, 1e-9);
  EXPECT_DOUBLE_EQ(o.u_send_mps2, 0.7);
}

TEST(FwEngagement, DisengageAndReengageRestartsTheHold) {
  for (const auto breaker : {0, 1, 2}) {
    Engagement e;
    EXPECT_DOUBLE_EQ(run(e, engaged(), 2.0, 0.01).u_send_mps2, 1.0);
    EngagementInputs off = engaged();
    if (breaker == 0) off.cruise_state = 3;
    if (breaker == 1) off.gas_released = false;
    if (breaker == 2) off.brake_pressed = true;
    const EngagementOutputs o = e.step(off, 0.01);
    EXPECT_FALSE(o.allowed);
    EXPECT_DOUBLE_EQ(o.u_send_mps2, 0.0);
    const EngagementReason expected = breaker == 0   ? EngagementReason::cruise_not_engaged
                                      : breaker == 1 ? EngagementReason::gas_pressed
                                                     : EngagementReason::brake_pressed;
    EXPECT_EQ(o.why, expected);
    EXPECT_DOUBLE_EQ(run(e, engaged(), 0.5, 0.01).u_send_mps2, 0.0);
    EXPECT_DOUBLE_EQ(run(e, engaged(), 0.6, 0.01).u_send_mps2, 1.0);
  }
}

TEST(FwEngagement, ZeroWhenAnInputIsStale) {
  Engagement e;
  run(e, engaged(), 2.0, 0.01);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    double EngagementInputs::* age;
    double limit;
    EngagementReason why;
  };
  const Case cases[] = {
      {&EngagementInputs::speed_age_s, e.speed_stale_after_s(), EngagementReason::stale_speed},
      {&EngagementInputs::lead_age_s, e.lead_stale_after_s(), EngagementReason::stale_lead},
      {&EngagementInputs::cruise_age_s, e.cruise_stale_after_s(), EngagementReason::stale_cruise},
  };
  for (const Case& c : cases) {
    EngagementInputs in = engaged();
    in.*c.age = c.limit;  // exactly 10 cycle times: still fresh
    EXPECT_DOUBLE_EQ(e.step(in, 0.01).u_send_mps2, 1.0);
    for (const double bad : {c.limit * 1.01, nan, -0.001}) {
      in.*c.age = bad;
      const EngagementOutputs o = e.step(in, 0.01);
      EXPECT_TRUE(o.allowed);
      EXPECT_TRUE(o.zeroed);
      EXPECT_DOUBLE_EQ(o.u_send_mps2, 0.0);
      EXPECT_EQ(o.why, c.why);
    }
    // Fresh again: the command comes back at once (staleness is not a disengagement).
    EXPECT_DOUBLE_EQ(e.step(engaged(), 0.01).u_send_mps2, 1.0);
  }
}

TEST(FwEngagement, StaleAgeFollowsTheCycleTimeConfig) {
  EngagementConfig cfg;
  cfg.stale_cycles = 5.0;
  cfg.speed_cycle_s = 0.02;
  Engagement e(cfg);
  run(e, engaged(), 2.0, 0.01);
  EngagementInputs in = engaged();
  in.speed_age_s = 0.099;
  EXPECT_DOUBLE_EQ(e.step(in, 0.01).u_send_mps2, 1.0);
  in.speed_age_s = 0.101;
  EXPECT_EQ(e.step(in, 0.01).why, EngagementReason::stale_speed);
}

TEST(FwEngagement, CancelHeldThreeSeconds) {
  for (const double dt : {0.01, 0.033}) {
    Engagement e;
    EngagementInputs ask = engaged();
    ask.cancel_request = true;
    EXPECT_TRUE(e.step(ask, dt).cancel);  // t = 0
    double t = 0.0;
    EngagementOutputs o;
    while (t + dt <= 2.99 + 1e-9) {
      o = e.step(engaged(), dt);
      t += dt;
      ASSERT_TRUE(o.cancel) << "t " << t;
    }
    while (t < 3.01 - 1e-9) {
      o = e.step(engaged(), dt);
      t += dt;
    }
    EXPECT_FALSE(o.cancel) << "dt " << dt << " t " << t;
  }
}

TEST(FwEngagement, CancelAskedAgainRestartsTheHold) {
  Engagement e;
  EngagementInputs ask = engaged();
  ask.cancel_request = true;
  e.step(ask, 0.01);
  run(e, engaged(), 2.0, 0.01);
  e.step(ask, 0.01);
  EXPECT_TRUE(run(e, engaged(), 2.9, 0.01).cancel);
  EXPECT_FALSE(run(e, engaged(), 0.2, 0.01).cancel);
}

TEST(FwEngagement, NonFiniteCommandIsZeroed) {
  Engagement e;
  run(e, engaged(), 2.0, 0.01);
  const EngagementOutputs o = e.step(engaged(std::numeric_limits<double>::quiet_NaN()), 0.01);
  EXPECT_DOUBLE_EQ(o.u_send_mps2, 0.0);
  EXPECT_EQ(o.why, EngagementReason::invalid_command);
  EXPECT_EQ(to_string(o.why), "invalid_command");
}

TEST(FwEngagement, ConfigChecked) {
  EngagementConfig cfg;
  cfg.stale_cycles = 0.0;
  EXPECT_THROW(Engagement{cfg}, std::invalid_argument);
  cfg = {};
  cfg.cruise_cycle_s = -1.0;
  EXPECT_THROW(Engagement{cfg}, std::invalid_argument);
}

}  // namespace
}  // namespace sail::firmware
