// Random numbers for the plant's sensor noise: a fast 64-bit generator and standard
// normal draws on it.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

namespace sail::vehicle_model {

// xoshiro256++ (Blackman and Vigna, 2019), seeded through splitmix64: the radar, the GPS
// and the speed sensor draw several numbers every 10-50 ms, and Mersenne Twister's block
// refills were a visible part of a plant step. A UniformRandomBitGenerator, so the
// standard distributions take it too; the same sequence on every platform.
class NoiseRng {
 public:
  using result_type = std::uint64_t;
  explicit NoiseRng(std::uint64_t seed = 1) {
    for (auto& word : s_) {  // splitmix64: a well-mixed, never all-zero state from any seed
      seed += 0x9E3779B97F4A7C15ull;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      word = z ^ (z >> 31);
    }
  }
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }
  result_type operator()() {
    const std::uint64_t result = std::rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = std::rotl(s_[3], 45);
    return result;
  }

 private:
  std::uint64_t s_[4];
};

// Standard normal draws by the ziggurat method (Marsaglia and Tsang 2000, in Doornik's
// 2005 form with 256 layers): one 64-bit draw per value, a table lookup and a multiply in
// 99% of cases, a log or exp only in the wedges and the tail. The polar method before it
// spent a log, a sqrt and a division per pair (and rejected 21% of its points), a visible
// part of a plant step: the radar draws per object every 50 ms and the GPS per fix.
// The same sequence for a seed on every standard library (std::normal_distribution's
// algorithm is unspecified); the tables are built once per process from libm's exp and log.
class ZigguratNormal {
 public:
  static constexpr int kLayers = 256;
  static constexpr double kTailStart = 3.6541528853610088;  // R: where the tail begins
  static constexpr double kLayerArea = 4.92867323399e-3;    // V: the area of every layer

  // x[i]: the right edge of layer i (x[0] = V / f(R), the base's width with the tail's
  // area; x[1] = R; x[256] = 0); ratio[i] = x[i + 1] / x[i], the part of layer i wholly
  // under the curve.
  struct Tables {
    double x[kLayers + 1];
    double ratio[kLayers];
  };
  static const Tables& tables() {
    static const Tables t = [] {
      Tables z{};
      double f = std::exp(-0.5 * kTailStart * kTailStart);
      z.x[0] = kLayerArea / f;
      z.x[1] = kTailStart;
      z.x[kLayers] = 0.0;
      for (int i = 2; i < kLayers; ++i) {
        z.x[i] = std::sqrt(-2.0 * std::log(kLayerArea / z.x[i - 1] + f));
        f = std::exp(-0.5 * z.x[i] * z.x[i]);
      }
      for (int i = 0; i < kLayers; ++i) z.ratio[i] = z.x[i + 1] / z.x[i];
      return z;
    }();
    return t;
  }

  ZigguratNormal() : t_(&tables()) {}

  template <typename Engine>  // a 64-bit engine: NoiseRng, std::mt19937_64
  double operator()(Engine& rng) {
    for (;;) {
      const std::uint64_t w = rng();
      // Bits 0..7 pick the layer, bits 11..63 the signed position in it: disjoint bits.
      const unsigned i = static_cast<unsigned>(w & 0xFFu);
      const double u = static_cast<double>(w >> 11) * 0x1.0p-52 - 1.0;  // [-1, 1)
      if (std::fabs(u) < t_->ratio[i]) return u * t_->x[i];
      if (i == 0) return tail(rng, u < 0);
      // The wedge between the layer's inner and outer edge: accept under the curve.
      const double x = u * t_->x[i];
      const double f0 = std::exp(-0.5 * (t_->x[i] * t_->x[i] - x * x));
      const double f1 = std::exp(-0.5 * (t_->x[i + 1] * t_->x[i + 1] - x * x));
      if (f1 + unit(rng) * (f0 - f1) < 1.0) return x;
    }
  }

 private:
  // Beyond R, by Marsaglia's exponential rejection.
  template <typename Engine>
  static double tail(Engine& rng, bool negative) {
    double x, y;
    do {
      x = std::log(open_unit(rng)) / kTailStart;
      y = std::log(open_unit(rng));
    } while (-2.0 * y < x * x);
    return negative ? x - kTailStart : kTailStart - x;
  }
  template <typename Engine>
  static double unit(Engine& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }  // [0, 1)
  template <typename Engine>
  static double open_unit(Engine& rng) { return 1.0 - unit(rng); }  // (0, 1]: a finite log

  const Tables* t_;
};

}  // namespace sail::vehicle_model
