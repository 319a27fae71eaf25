#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "sail/firmware/accel_limits.hpp"

namespace sail::firmware {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(FwLimits, Defaults) {
  const AccelLimitsConfig c;
  EXPECT_DOUBLE_EQ(c.u_min_mps2, -3.5);
  EXPECT_DOUBLE_EQ(c.u_max_mps2, 2.0);
  EXPECT_DOUBLE_EQ(c.jerk_max_mps3, 4.0);
}

TEST(FwLimits, TakesTheMinimumOfNominalAndSafe) {
  AccelLimits l;
  const AccelLimitsOutputs a = l.step(AccelLimitsInputs{0.03, 0.01}, 0.01);
  EXPECT_DOUBLE_EQ(a.u_min_of_mps2, 0.01);
  EXPECT_DOUBLE_EQ(a.u_mps2, 0.01);
  const AccelLimitsOutputs b = l.step(AccelLimitsInputs{0.02, kInf}, 0.01);
  EXPECT_DOUBLE_EQ(b.u_min_of_mps2, 0.02);
  EXPECT_DOUBLE_EQ(b.u_mps2, 0.02);
  EXPECT_FALSE(b.clamped);
  EXPECT_FALSE(b.jerk_limited);
}

TEST(FwLimits, JerkLimitFromZeroAndClampAtTheRange) {
  AccelLimits l;
  // +4 m/s^3 * 10 ms = 0.04 per step toward 5 (clamped to 2).
  for (int k = 1; k <= 50; ++k) {
    const AccelLimitsOutputs o = l.step(AccelLimitsInputs{5.0, kInf}, 0.01);
    EXPECT_NEAR(o.u_mps2, 0.04 * k, 1e-12);
    EXPECT_TRUE(o.clamped);
    EXPECT_EQ(o.jerk_limited, k < 50);
  }
  EXPECT_NEAR(l.last(), 2.0, 1e-12);
  EXPECT_NEAR(l.step(AccelLimitsInputs{5.0, kInf}, 0.01).u_mps2, 2.0, 1e-12);
  // Down toward -10 (clamped to -3.5): 5.5 m/s^2 at 4 m/s^3 takes 1.375 s.
  double t = 0.0;
  double u = l.last();
  while (u > -3.5) {
    u = l.step(AccelLimitsInputs{0.0, -10.0}, 0.005).u_mps2;
    t += 0.005;
    ASSERT_LT(t, 2.0);
  }
  EXPECT_NEAR(t, 1.375, 0.005 + 1e-9);
  EXPECT_DOUBLE_EQ(u, -3.5);
}

TEST(FwLimits, UsesTheRealDtAndReset) {
  AccelLimits l;
  EXPECT_NEAR(l.step(AccelLimitsInputs{1.0, kInf}, 0.033).u_mps2, 0.132, 1e-12);
  EXPECT_NEAR(l.step(AccelLimitsInputs{1.0, kInf}, 0.1).u_mps2, 0.532, 1e-12);
  l.reset(-1.0);
  EXPECT_NEAR(l.step(AccelLimitsInputs{1.0, kInf}, 0.01).u_mps2, -0.96, 1e-12);
  l.reset(9.0);
  EXPECT_DOUBLE_EQ(l.last(), 2.0);
}

TEST(FwLimits, NanOrBadDtHoldsThePreviousOutput) {
  AccelLimits l;
  l.reset(0.5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_DOUBLE_EQ(l.step(AccelLimitsInputs{nan, 1.0}, 0.01).u_mps2, 0.5);
  EXPECT_DOUBLE_EQ(l.step(AccelLimitsInputs{1.0, nan}, 0.01).u_mps2, 0.5);
  EXPECT_DOUBLE_EQ(l.step(AccelLimitsInputs{1.0, 1.0}, 0.0).u_mps2, 0.5);
  EXPECT_DOUBLE_EQ(l.step(AccelLimitsInputs{-kInf, 1.0}, 1.0).u_mps2, -3.5);
}

TEST(FwLimits, ConfigChecked) {
  EXPECT_THROW(AccelLimits(AccelLimitsConfig{1.0, 2.0, 4.0}), std::invalid_argument);
  EXPECT_THROW(AccelLimits(AccelLimitsConfig{-3.5, 2.0, 0.0}), std::invalid_argument);
}

TEST(FwLimitsInvariant, AlwaysWithinRangeAndJerkLimited) {
  const AccelLimitsConfig cfg;
  for (unsigned seed = 1; seed <= 200; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u_d(-12.0, 12.0);
    std::uniform_real_distribution<double> dt_d(0.001, 0.1);
    std::bernoulli_distribution no_lead(0.3);
    AccelLimits l;
    double prev = l.last();
    for (int k = 0; k < 2000; ++k) {
      const double dt = dt_d(rng);
      const double u_nom = u_d(rng);
      const double u_safe = no_lead(rng) ? kInf : u_d(rng);
      const AccelLimitsOutputs o = l.step(AccelLimitsInputs{u_nom, u_safe}, dt);
      ASSERT_EQ(o.u_min_of_mps2, std::min(u_nom, u_safe));
      ASSERT_GE(o.u_mps2, cfg.u_min_mps2);
      ASSERT_LE(o.u_mps2, cfg.u_max_mps2);
      ASSERT_LE(std::abs(o.u_mps2 - prev), cfg.jerk_max_mps3 * dt + 1e-12) << "seed " << seed;
      // Never further from the (clamped) target than before, and never past it.
      const double target = std::clamp(o.u_min_of_mps2, cfg.u_min_mps2, cfg.u_max_mps2);
      ASSERT_LE(std::abs(o.u_mps2 - target), std::abs(prev - target) + 1e-12);
      prev = o.u_mps2;
    }
  }
}

}  // namespace
}  // namespace sail::firmware
