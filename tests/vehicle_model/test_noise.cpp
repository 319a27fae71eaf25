// The plant's noise: its generator's words, and its normal draws' moments, density and tail
// mass over many seeds, the ziggurat's tables, and the same sequence for the same seed
// (scenario runs are reproducible from their seed).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>
#include <vector>

#include "sail/vehicle_model/noise.hpp"

using sail::vehicle_model::NoiseRng;
using sail::vehicle_model::ZigguratNormal;

namespace {

template <typename Engine>
void expect_standard_normal_over_seeds() {
  constexpr int kDraws = 40000;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Engine rng(seed);
    ZigguratNormal normal;
    double sum = 0, sum2 = 0, sum4 = 0;
    int within1 = 0, beyond2 = 0;
    for (int i = 0; i < kDraws; ++i) {
      const double x = normal(rng);
      ASSERT_TRUE(std::isfinite(x));
      sum += x;
      sum2 += x * x;
      sum4 += x * x * x * x;
      within1 += std::fabs(x) <= 1.0;
      beyond2 += std::fabs(x) > 2.0;
    }
    const double mean = sum / kDraws;
    const double var = sum2 / kDraws - mean * mean;
    // Bounds at about 5 standard errors for 40,000 draws.
    EXPECT_NEAR(mean, 0.0, 0.025) << "seed " << seed;
    EXPECT_NEAR(var, 1.0, 0.036) << "seed " << seed;
    EXPECT_NEAR(sum4 / kDraws, 3.0, 0.25) << "seed " << seed;                    // kurtosis of a normal
    EXPECT_NEAR(static_cast<double>(within1) / kDraws, 0.6827, 0.012) << "seed " << seed;
    EXPECT_NEAR(static_cast<double>(beyond2) / kDraws, 0.0455, 0.006) << "seed " << seed;
  }
}

}  // namespace

TEST(VmZigguratNormal, MomentsAndTailsOverManySeeds) {
  expect_standard_normal_over_seeds<NoiseRng>();        // the plant's sensors
  expect_standard_normal_over_seeds<std::mt19937_64>();  // any 64-bit engine
}

TEST(VmNoiseRng, SeedsGiveDistinctReproducibleUniformWords) {
  NoiseRng a(7), b(7), c(8), zero(0);
  int same_as_c = 0;
  double sum = 0;
  int ones = 0;
  constexpr int kDraws = 100000;
  for (int i = 0; i < kDraws; ++i) {
    const std::uint64_t x = a();
    ASSERT_EQ(x, b()) << "draw " << i;
    same_as_c += x == c();
    sum += static_cast<double>(x >> 11) * 0x1.0p-53;
    ones += std::popcount(x);
  }
  EXPECT_EQ(same_as_c, 0);
  EXPECT_NEAR(sum / kDraws, 0.5, 0.005);               // uniform on [0, 1): mean 1/2
  EXPECT_NEAR(ones / (64.0 * kDraws), 0.5, 0.001);     // every bit fair
  EXPECT_NE(zero(), zero());                            // seed 0 is a working state too
}

TEST(VmZigguratNormal, SameSeedSameSequenceAndSuccessiveDrawsAreUncorrelated) {
  std::mt19937_64 a(2020), b(2020);
  ZigguratNormal na, nb;
  std::vector<double> xs;
  for (int i = 0; i < 20000; ++i) {
    const double x = na(a);
    ASSERT_EQ(x, nb(b)) << "draw " << i;
    xs.push_back(x);
  }
  // One word per draw: neighbouring draws must not correlate (about 7 standard errors).
  double cross = 0;
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) cross += xs[i] * xs[i + 1];
  EXPECT_NEAR(cross / static_cast<double>(xs.size() - 1), 0.0, 0.05);
  std::mt19937_64 c(2021);
  ZigguratNormal nc;
  EXPECT_NE(nc(c), xs[0]);
}

// The layers must close: 256 layers of equal area V from the tail start R up to the peak,
// the top layer's edge within the curve, each layer narrower than the one below.
TEST(VmZigguratNormal, TablesCloseAtThePeak) {
  const auto& t = ZigguratNormal::tables();
  const auto f = [](double x) { return std::exp(-0.5 * x * x); };
  constexpr int top = ZigguratNormal::kLayers - 1;
  EXPECT_EQ(t.x[1], ZigguratNormal::kTailStart);
  EXPECT_EQ(t.x[ZigguratNormal::kLayers], 0.0);
  for (int i = 1; i < ZigguratNormal::kLayers; ++i) ASSERT_LT(t.x[i + 1], t.x[i]) << "layer " << i;
  // Base: rectangle R x f(R) plus the tail beyond R (sqrt(pi/2) erfc(R / sqrt 2)) is V.
  const double base = ZigguratNormal::kTailStart * f(ZigguratNormal::kTailStart) +
                      std::sqrt(std::acos(-1.0) / 2.0) * std::erfc(ZigguratNormal::kTailStart / std::sqrt(2.0));
  EXPECT_NEAR(base / ZigguratNormal::kLayerArea, 1.0, 1e-8);
  // Top: the last layer (x[255] wide, from f(x[255]) to the peak 1) has area V too.
  EXPECT_NEAR(t.x[top] * (1.0 - f(t.x[top])) / ZigguratNormal::kLayerArea, 1.0, 1e-6);
}

// The density, bin by bin over [-4, 4] (wedges and layers alike), and the tail beyond R
// (drawn by the exponential rejection), against the normal CDF, pooled over seeds.
TEST(VmZigguratNormal, DensityMatchesTheNormalCdfIncludingTheTail) {
  constexpr int kBins = 64;
  constexpr double lo = -4.0, hi = 4.0, width = (hi - lo) / kBins;
  constexpr long kDraws = 2'000'000;
  std::vector<long> counts(kBins, 0);
  long tail = 0, outside = 0;
  NoiseRng rng(99);
  ZigguratNormal normal;
  for (long i = 0; i < kDraws; ++i) {
    const double x = normal(rng);
    tail += std::fabs(x) > ZigguratNormal::kTailStart;
    if (x < lo || x >= hi) {
      ++outside;
      continue;
    }
    ++counts[static_cast<std::size_t>((x - lo) / width)];
  }
  const auto cdf = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  double chi2 = 0;
  for (int k = 0; k < kBins; ++k) {
    const double expected = kDraws * (cdf(lo + (k + 1) * width) - cdf(lo + k * width));
    chi2 += (counts[static_cast<std::size_t>(k)] - expected) * (counts[static_cast<std::size_t>(k)] - expected) / expected;
  }
  // 63 degrees of freedom: 110 is beyond the 99.9th percentile (about 103).
  EXPECT_LT(chi2, 110.0);
  const double tail_expected = kDraws * 2.0 * cdf(-ZigguratNormal::kTailStart);  // about 517
  EXPECT_NEAR(static_cast<double>(tail), tail_expected, 5.0 * std::sqrt(tail_expected));
  const double outside_expected = kDraws * 2.0 * cdf(-4.0);  // about 127
  EXPECT_NEAR(static_cast<double>(outside), outside_expected, 5.0 * std::sqrt(outside_expected));
}
