// round_half_away must be std::round exactly: the plant's encodings depend on it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "round_half_away.hpp"

using sail::vehicle_model::round_half_away;

namespace {
void expect_same(double x) {
  const double want = std::round(x), got = round_half_away(x);
  if (std::isnan(want)) {
    EXPECT_TRUE(std::isnan(got)) << x;
    return;
  }
  EXPECT_EQ(got, want) << x;
  EXPECT_EQ(std::signbit(got), std::signbit(want)) << x;
}
}  // namespace

TEST(VmRoundHalfAway, EdgesMatchStdRound) {
  for (double x : {0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 0.49999999999999994, -0.49999999999999994,
                   0.5000000000000001, 1e-300, -1e-300, 4503599627370495.5, -4503599627370495.5, 4503599627370496.0,
                   9007199254740993.0, 1e300, -1e300, std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(),
                   std::nextafter(2.5, 0.0), std::nextafter(2.5, 3.0), -std::nextafter(2.5, 0.0)})
    expect_same(x);
}

TEST(VmRoundHalfAway, RandomValuesAndHalvesMatchStdRound) {
  std::mt19937_64 rng(20201);
  std::uniform_real_distribution<double> wide(-1e6, 1e6), narrow(-3.0, 3.0);
  std::uniform_int_distribution<int> halves(-200000, 200000);
  for (int i = 0; i < 200000; ++i) {
    expect_same(wide(rng));
    expect_same(narrow(rng));
    expect_same(halves(rng) + 0.5);
  }
}
