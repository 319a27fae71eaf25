#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "sail/firmware/ramp.hpp"

namespace sail::firmware {
namespace {

// Steps a ramp reset at `from` toward `to` with a fixed dt; checks every step against the
// closed form and returns the number of steps until the value equals the target exactly.
int steps_to_reach(double from, double to, double dt) {
  Ramp r;
  r.reset(from);
  const RampConfig cfg;
  const double rate = to > from ? cfg.up_rate_mps2 : -cfg.down_rate_mps2;
  for (int k = 1; k < 100000; ++k) {
    const RampOutputs o = r.step(RampInputs{to}, dt);
    const double expected = to > from ? std::min(to, from + rate * k * dt) : std::max(to, from + rate * k * dt);
    EXPECT_NEAR(o.value_mps, expected, 1e-9) << "step " << k;
    if (o.value_mps == to) {
      EXPECT_EQ(o.state, RampState::tracking);
      return k;
    }
    EXPECT_EQ(o.state, to > from ? RampState::rising : RampState::falling);
  }
  return -1;
}

TEST(FwRamp, DefaultsAreThePapers) {
  const RampConfig cfg;
  EXPECT_DOUBLE_EQ(cfg.up_rate_mps2, 1.5);
  EXPECT_DOUBLE_EQ(cfg.down_rate_mps2, 2.0);
}

TEST(FwRamp, SampleAndHoldMovesOnlyOnTheGridOrANewTarget) {
  EXPECT_DOUBLE_EQ(RampConfig{}.output_period_s, 0.0);
  RampConfig cfg;
  cfg.output_period_s = 0.1;
  Ramp r(cfg);
  r.reset(20.0);
  // Stepped at 10 ms toward 25: the first step moves at once (a new target, and on the
  // grid: t = 0.01 >= 0); then the value moves at t = 0.1, 0.2, 0.3 by 1.5 m/s^2 times the
  // time since it last moved, and is held in between.
  std::vector<double> values;  // values[k]: the step at t = (k + 1) * 0.01
  for (int k = 1; k <= 31; ++k) values.push_back(r.step(RampInputs{25.0}, 0.01).value_mps);
  EXPECT_NEAR(values[0], 20.0 + 1.5 * 0.01, 1e-12);
  for (int k = 1; k < 9; ++k) EXPECT_EQ(values[k], values[0]) << k;
  EXPECT_NEAR(values[9], 20.0 + 1.5 * 0.1, 1e-9);
  for (int k = 10; k < 19; ++k) EXPECT_EQ(values[k], values[9]) << k;
  EXPECT_NEAR(values[19], 20.0 + 1.5 * 0.2, 1e-9);
  EXPECT_NEAR(values[29], 20.0 + 1.5 * 0.3, 1e-9);
  EXPECT_EQ(values[30], values[29]);
  // Never ahead of the continuous ramp, never more than one period behind it.
  Ramp c;
  c.reset(20.0);
  Ramp h(cfg);
  h.reset(20.0);
  for (int k = 1; k <= 600; ++k) {
    const double vc = c.step(RampInputs{25.0}, 0.01).value_mps, vh = h.step(RampInputs{25.0}, 0.01).value_mps;
    EXPECT_LE(vh, vc + 1e-12) << k;
    EXPECT_GE(vh, vc - 1.5 * 0.1 - 1e-9) << k;
  }
  EXPECT_DOUBLE_EQ(h.value(), 25.0);
  EXPECT_THROW(Ramp(RampConfig{1.5, 2.0, -0.1}), std::invalid_argument);
}

TEST(FwRamp, RisesFrom20To25InExactly5Over1_5SecondsAt10ms) {
  const double dt = 0.01;
  const double t_rise = 5.0 / 1.5;
  const int k = steps_to_reach(20.0, 25.0, dt);
  ASSERT_GT(k, 0);
  EXPECT_EQ(k, static_cast<int>(std::ceil(t_rise / dt)));  // 334 steps
  EXPECT_EQ(k, 334);
  EXPECT_LT((k - 1) * dt, t_rise);
  EXPECT_GE(k * dt, t_rise);
}

TEST(FwRamp, RisesFrom20To25InExactly5Over1_5SecondsAt33ms) {
  const double dt = 0.033;
  const double t_rise = 5.0 / 1.5;
  const int k = steps_to_reach(20.0, 25.0, dt);
  EXPECT_EQ(k, 102);  // ceil(3.3333 / 0.033) = ceil(101.01)
  EXPECT_LT((k - 1) * dt, t_rise);
  EXPECT_GE(k * dt, t_rise);
}

TEST(FwRamp, FallsFrom25To20At2MetresPerSecondPerSecond) {
  EXPECT_EQ(steps_to_reach(25.0, 20.0, 0.033), 76);   // ceil(2.5 / 0.033) = ceil(75.76)
  EXPECT_EQ(steps_to_reach(25.0, 20.0, 0.007), 358);  // ceil(2.5 / 0.007) = ceil(357.14)
  // 2.5 s is a whole number of 10 ms steps: after 250 steps the value is 20 up to the
  // rounding of the summed steps (checked against the closed form every step), and is
  // exactly 20 no later than one step after.
  const int k = steps_to_reach(25.0, 20.0, 0.01);
  EXPECT_TRUE(k == 250 || k == 251) << k;
}

TEST(FwRamp, UsesTheRealDt) {
  Ramp r;
  r.reset(10.0);
  EXPECT_NEAR(r.step(RampInputs{20.0}, 0.010).value_mps, 10.015, 1e-12);
  EXPECT_NEAR(r.step(RampInputs{20.0}, 0.100).value_mps, 10.165, 1e-12);
  EXPECT_NEAR(r.step(RampInputs{0.0}, 0.050).value_mps, 10.065, 1e-12);
  EXPECT_NEAR(r.step(RampInputs{10.0}, 1.000).value_mps, 10.0, 1e-12);
}

TEST(FwRamp, FirstStepTakesTheTargetAndResetSetsTheValue) {
  Ramp r;
  EXPECT_FALSE(r.initialized());
  const RampOutputs o = r.step(RampInputs{22.0}, 0.01);
  EXPECT_TRUE(r.initialized());
  EXPECT_DOUBLE_EQ(o.value_mps, 22.0);
  r.reset(5.0);
  EXPECT_DOUBLE_EQ(r.value(), 5.0);
  EXPECT_NEAR(r.step(RampInputs{22.0}, 0.01).value_mps, 5.015, 1e-12);
}

TEST(FwRamp, HoldsOnUnusableTargetOrDt) {
  Ramp r;
  r.reset(12.0);
  EXPECT_EQ(r.step(RampInputs{std::numeric_limits<double>::quiet_NaN()}, 0.01).state, RampState::holding);
  EXPECT_EQ(r.step(RampInputs{std::numeric_limits<double>::infinity()}, 0.01).state, RampState::holding);
  EXPECT_EQ(r.step(RampInputs{20.0}, 0.0).state, RampState::holding);
  EXPECT_EQ(r.step(RampInputs{20.0}, -0.01).state, RampState::holding);
  EXPECT_EQ(r.step(RampInputs{20.0}, std::numeric_limits<double>::quiet_NaN()).state, RampState::holding);
  EXPECT_DOUBLE_EQ(r.value(), 12.0);
  r.reset(std::numeric_limits<double>::quiet_NaN());
  EXPECT_DOUBLE_EQ(r.value(), 12.0);
}

TEST(FwRamp, ConfigIsUsedAndChecked) {
  Ramp r(RampConfig{3.0, 1.0});
  r.reset(0.0);
  EXPECT_NEAR(r.step(RampInputs{10.0}, 0.1).value_mps, 0.3, 1e-12);
  EXPECT_NEAR(r.step(RampInputs{-10.0}, 0.1).value_mps, 0.2, 1e-12);
  EXPECT_THROW(Ramp(RampConfig{0.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(Ramp(RampConfig{1.5, -2.0}), std::invalid_argument);
  EXPECT_THROW(Ramp(RampConfig{std::numeric_limits<double>::quiet_NaN(), 2.0}), std::invalid_argument);
}

TEST(FwRampInvariant, NeverExceedsItsRatesAndNeverOvershoots) {
  const RampConfig cfg;
  for (unsigned seed = 1; seed <= 200; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> target_d(0.0, 40.0);
    std::uniform_real_distribution<double> dt_d(0.001, 0.2);
    std::bernoulli_distribution jump(0.02);
    Ramp r;
    r.reset(target_d(rng));
    double target = target_d(rng);
    for (int k = 0; k < 2000; ++k) {
      if (jump(rng)) target = target_d(rng);
      const double dt = dt_d(rng);
      const double before = r.value();
      const double after = r.step(RampInputs{target}, dt).value_mps;
      const double d = after - before;
      ASSERT_LE(d, cfg.up_rate_mps2 * dt + 1e-12) << "seed " << seed << " step " << k;
      ASSERT_GE(d, -cfg.down_rate_mps2 * dt - 1e-12) << "seed " << seed << " step " << k;
      // Moves toward the target and never past it.
      if (before <= target) {
        ASSERT_LE(after, target);
        ASSERT_GE(after, before);
      } else {
        ASSERT_GE(after, target);
        ASSERT_LE(after, before);
      }
    }
  }
}

}  // namespace
}  // namespace sail::firmware
