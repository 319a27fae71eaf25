#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdio>
#include <cstdint>
#include <functional>
#include <random>
#include <utility>
#include <vector>

#include "sail/vehicle_model/internal/dynamics.hpp"
#include "sail/vehicle_model/params.hpp"

namespace dual {
// A one-derivative dual number shaped like a Ceres Jet (members a and v, explicit
// construction from a scalar, no comparison operators): the dynamics must compile for it
// and give the derivatives finite differences give.
struct Dual {
  double a = 0.0;
  double v = 0.0;
  Dual() = default;
  explicit Dual(double x) : a(x) {}
  Dual(double x, double d) : a(x), v(d) {}
};
inline Dual operator+(const Dual& x, const Dual& y) { return {x.a + y.a, x.v + y.v}; }
inline Dual operator-(const Dual& x, const Dual& y) { return {x.a - y.a, x.v - y.v}; }
inline Dual operator*(const Dual& x, const Dual& y) { return {x.a * y.a, x.v * y.a + x.a * y.v}; }
inline Dual operator/(const Dual& x, const Dual& y) { return {x.a / y.a, (x.v * y.a - x.a * y.v) / (y.a * y.a)}; }
inline Dual operator-(const Dual& x) { return {-x.a, -x.v}; }
// Scalar operands must be exactly double, as with Ceres' templated Jet operators (an int
// literal would not compile against a real Jet).
template <typename S>
concept Scalar = std::same_as<S, double>;
template <Scalar S> Dual operator+(const Dual& x, S s) { return {x.a + s, x.v}; }
template <Scalar S> Dual operator+(S s, const Dual& x) { return {x.a + s, x.v}; }
template <Scalar S> Dual operator-(const Dual& x, S s) { return {x.a - s, x.v}; }
template <Scalar S> Dual operator-(S s, const Dual& x) { return {s - x.a, -x.v}; }
template <Scalar S> Dual operator*(const Dual& x, S s) { return {x.a * s, x.v * s}; }
template <Scalar S> Dual operator*(S s, const Dual& x) { return {x.a * s, x.v * s}; }
template <Scalar S> Dual operator/(const Dual& x, S s) { return {x.a / s, x.v / s}; }
template <Scalar S> Dual operator/(S s, const Dual& x) { return {s / x.a, -s * x.v / (x.a * x.a)}; }
inline Dual exp(const Dual& x) {
  const double e = std::exp(x.a);
  return {e, e * x.v};
}
inline Dual log(const Dual& x) { return {std::log(x.a), x.v / x.a}; }
inline Dual log1p(const Dual& x) { return {std::log1p(x.a), x.v / (1.0 + x.a)}; }
inline Dual expm1(const Dual& x) { return {std::expm1(x.a), std::exp(x.a) * x.v}; }
inline Dual sqrt(const Dual& x) {
  const double r = std::sqrt(x.a);
  return {r, x.v / (2.0 * r)};
}
inline Dual sin(const Dual& x) { return {std::sin(x.a), std::cos(x.a) * x.v}; }
inline Dual cos(const Dual& x) { return {std::cos(x.a), -std::sin(x.a) * x.v}; }
inline Dual tan(const Dual& x) {
  const double t = std::tan(x.a);
  return {t, (1.0 + t * t) * x.v};
}
inline Dual atan(const Dual& x) { return {std::atan(x.a), x.v / (1.0 + x.a * x.a)}; }
inline Dual sinh(const Dual& x) { return {std::sinh(x.a), std::cosh(x.a) * x.v}; }
inline Dual cosh(const Dual& x) { return {std::cosh(x.a), std::sinh(x.a) * x.v}; }
inline Dual tanh(const Dual& x) {
  const double t = std::tanh(x.a);
  return {t, (1.0 - t * t) * x.v};
}
}  // namespace dual

namespace sail::vehicle_model {
namespace {

using dual::Dual;

VehicleParams no_road_load() {
  VehicleParams p = documented_estimates();
  p.rolling_resistance = 0.0;
  p.drag_area_m2 = 0.0;
  p.drivetrain_power_w = 1.0e6;
  p.traction_limit_mps2 = 15.0;
  return p;
}

// Runs from `st` to t_end with a command function of time (evaluated mid-step, so a
// profile that is piecewise constant on a 50 ms grid is the same signal for every dt that
// divides 50 ms), calling `probe` after each step.
template <typename Probe>
void run(DynamicsState<double>& st, const VehicleParams& p, double dt, double t_end,
         const std::function<double(double)>& cmd, double grade, Probe&& probe) {
  const long n = std::lround((t_end - st.t) / dt);
  for (long k = 0; k < n; ++k) {
    DynamicsInput<double> in;
    in.accel_cmd = cmd(st.t + 0.5 * dt);
    in.grade_rad = grade;
    advance(st, in, p, dt);
    probe(st);
  }
}

// Closed form of a first-order lag with dead time d to a command step u at t = 0 from 0:
// a(t) = u (1 - exp(-(t - d) / tau)) and its first and second integrals.
struct LagClosed {
  double d, tau, u;
  double tp(double t) const { return std::max(0.0, t - d); }
  double a(double t) const { return u * (1.0 - std::exp(-tp(t) / tau)); }
  double dv(double t) const { return u * (tp(t) - tau * (1.0 - std::exp(-tp(t) / tau))); }
  double ds(double t) const {
    const double x = tp(t);
    return u * (0.5 * x * x - tau * x + tau * tau * (1.0 - std::exp(-x / tau)));
  }
};

TEST(VmDynamics, HistoryInterpolatesHoldsAndRamps) {
  CommandHistory<double> h(0.5);
  EXPECT_EQ(h.at(3.0), 0.5);
  h.hold(1.0, 2.0);  // 0.5 until 1, then 2
  EXPECT_EQ(h.size(), 2u);
  EXPECT_EQ(h.at(0.0), 0.5);
  EXPECT_EQ(h.at(0.999), 0.5);
  EXPECT_EQ(h.at(1.0), 2.0);  // right-continuous
  EXPECT_EQ(h.at(5.0), 2.0);
  h.hold(2.0, 2.0);  // no change: nothing stored
  EXPECT_EQ(h.size(), 2u);
  h.push(3.0, 4.0);  // ramp 2 -> 4 over [1, 3]
  EXPECT_DOUBLE_EQ(h.at(2.0), 3.0);
  EXPECT_DOUBLE_EQ(h.at(2.5), 3.5);
  h.hold(3.0, -1.0);  // jump at the corner
  EXPECT_DOUBLE_EQ(h.at(2.999999), 4.0 - 2.0 * 0.000001 / 2.0);
  EXPECT_EQ(h.at(3.0), -1.0);
  h.hold(3.0, -2.0);  // a second command at the same instant replaces the first
  EXPECT_EQ(h.at(3.0), -2.0);
  EXPECT_THROW(h.hold(2.0, 1.0), std::invalid_argument);

  // Pieces over [0.5, 3.5]: flat 0.5 to 1, ramp to 3, flat -2 after.
  std::vector<std::array<double, 3>> pieces;
  h.pieces(0.5, 3.5, [&](double len, double u0, double slope) { pieces.push_back({len, u0, slope}); });
  ASSERT_EQ(pieces.size(), 3u);
  EXPECT_DOUBLE_EQ(pieces[0][0], 0.5);
  EXPECT_DOUBLE_EQ(pieces[0][1], 0.5);
  EXPECT_DOUBLE_EQ(pieces[0][2], 0.0);
  EXPECT_DOUBLE_EQ(pieces[1][0], 2.0);
  EXPECT_DOUBLE_EQ(pieces[1][1], 2.0);
  EXPECT_DOUBLE_EQ(pieces[1][2], 1.0);
  EXPECT_DOUBLE_EQ(pieces[2][0], 0.5);
  EXPECT_DOUBLE_EQ(pieces[2][1], -2.0);
  EXPECT_DOUBLE_EQ(pieces[2][2], 0.0);

  h.forget_before(2.0);  // keeps the point at 1 (the ramp's start) and later
  EXPECT_DOUBLE_EQ(h.at(2.5), 3.5);
  EXPECT_EQ(h.at(3.0), -2.0);
  h.forget_before(10.0);
  EXPECT_EQ(h.size(), 1u);
  EXPECT_EQ(h.at(10.0), -2.0);
}

TEST(VmDynamics, HistoryRingGrowsAndStaysSmall) {
  CommandHistory<double> h;
  for (int k = 0; k < 100000; ++k) {
    h.hold(k * 0.01, (k % 7) * 0.1);
    h.forget_before(k * 0.01 - 1.5);
    ASSERT_LE(h.size(), 2u * 152u);
  }
  EXPECT_DOUBLE_EQ(h.at(99999 * 0.01), (99999 % 7) * 0.1);
  EXPECT_DOUBLE_EQ(h.at(99998 * 0.01 + 0.005), (99998 % 7) * 0.1);
}

TEST(VmDynamics, DeadTimeNothingHappensBefore) {
  const VehicleParams p = no_road_load();
  for (double dt : {0.001, 0.01, 0.04}) {
    auto st = make_state(p, 20.0);
    bool moved_early = false;
    run(st, p, dt, 0.6, [](double) { return 1.0; }, 0.0, [&](const DynamicsState<double>& s) {
      if (s.t <= 0.15 - 1e-9 && (s.a_pt != 0.0 || s.v != 20.0 || s.a != 0.0)) moved_early = true;
      const LagClosed lag{0.15, p.powertrain_tau_s, 1.0};
      EXPECT_NEAR(s.a_pt, lag.a(s.t), 1e-12) << "dt " << dt << " t " << s.t;
    });
    EXPECT_FALSE(moved_early) << "dt " << dt;
    EXPECT_GT(st.a_pt, 0.0);
  }
}

TEST(VmDynamics, LagStepResponseAndConstantCommandClosedForm) {
  const VehicleParams p = no_road_load();
  for (double u : {0.5, 1.0, 2.0}) {
    for (double dt : {0.001, 0.01, 0.05}) {
      auto st = make_state(p, 10.0, 0.0, 100.0);
      const LagClosed lag{p.actuator_dead_time_s, p.powertrain_tau_s, u};
      run(st, p, dt, 10.0, [u](double) { return u; }, 0.0, [&](const DynamicsState<double>& s) {
        ASSERT_NEAR(s.a_pt, lag.a(s.t), 1e-12) << "u " << u << " dt " << dt << " t " << s.t;
        ASSERT_NEAR(s.a, lag.a(s.t), 1e-12);
        ASSERT_EQ(s.a_br, 0.0);
        ASSERT_NEAR(s.v, 10.0 + lag.dv(s.t), 1e-9) << "u " << u << " dt " << dt << " t " << s.t;
        ASSERT_NEAR(s.s, 100.0 + 10.0 * s.t + lag.ds(s.t), 1e-8) << "u " << u << " dt " << dt << " t " << s.t;
      });
      // Long after the lag: v = v0 + u (t - d - tau).
      EXPECT_NEAR(st.v, 10.0 + u * (10.0 - p.actuator_dead_time_s - p.powertrain_tau_s), 1e-9);
    }
  }
}

TEST(VmDynamics, BrakePathCoastThresholdAndActivationDelay) {
  const VehicleParams p = no_road_load();
  // Between the coast threshold and 0: powertrain only, no brake.
  {
    auto st = make_state(p, 20.0);
    run(st, p, 0.01, 5.0, [](double) { return -0.2; }, 0.0, [&](const DynamicsState<double>& s) {
      ASSERT_EQ(s.a_br, 0.0);
      const LagClosed pt{p.actuator_dead_time_s, p.powertrain_tau_s, -0.2};
      ASSERT_NEAR(s.v, 20.0 + pt.dv(s.t), 1e-9);
    });
  }
  // Below it: the powertrain goes to the threshold, the brake takes the rest after its
  // extra delay and with its own lag.
  for (double u : {-1.0, -2.0, -3.5}) {
    for (double dt : {0.001, 0.02, 0.05}) {
      auto st = make_state(p, 30.0);
      const double c = p.coast_threshold_mps2;
      const LagClosed pt{p.actuator_dead_time_s, p.powertrain_tau_s, c};
      const LagClosed br{p.actuator_dead_time_s + p.brake_activation_delay_s, p.brake_tau_s, u - c};
      run(st, p, dt, 6.0, [u](double) { return u; }, 0.0, [&](const DynamicsState<double>& s) {
        ASSERT_NEAR(s.a_pt, pt.a(s.t), 1e-12);
        ASSERT_NEAR(s.a_br, br.a(s.t), 1e-12) << "u " << u << " dt " << dt << " t " << s.t;
        if (s.t <= p.actuator_dead_time_s + p.brake_activation_delay_s - 1e-9) {
          ASSERT_EQ(s.a_br, 0.0) << "u " << u << " dt " << dt << " t " << s.t;
        }
        ASSERT_NEAR(s.v, 30.0 + pt.dv(s.t) + br.dv(s.t), 1e-9);
      });
      EXPECT_NEAR(st.a, u, 1e-6);  // steady state: net = command
    }
  }
  // The brake never exceeds its maximum.
  VehicleParams q = p;
  q.max_brake_decel_mps2 = 2.0;
  auto st = make_state(q, 30.0);
  run(st, q, 0.01, 4.0, [](double) { return -3.5; }, 0.0,
      [&](const DynamicsState<double>& s) { ASSERT_GE(s.a_br, -2.0); });
  EXPECT_NEAR(st.a_br, -2.0, 1e-4);
}

TEST(VmDynamics, RampCommandThroughTheInterpolatingHistory) {
  const VehicleParams p = no_road_load();
  const double r = 0.5;  // m/s^3
  for (double dt : {0.001, 0.013, 0.05}) {
    auto st = make_state(p, 5.0);
    st.history.push(0.0, 0.0);
    st.history.push(100.0, 100.0 * r);
    DynamicsInput<double> in;
    in.command_in_history = true;
    const double d = p.actuator_dead_time_s, tau = p.powertrain_tau_s;
    for (int k = 0; k < std::lround(4.0 / dt); ++k) {
      advance(st, in, p, dt);
      const double x = std::max(0.0, st.t - d);
      const double a = r * (x - tau + tau * std::exp(-x / tau));
      const double v = 5.0 + r * (0.5 * x * x - tau * x + tau * tau * (1.0 - std::exp(-x / tau)));
      ASSERT_NEAR(st.a_pt, a, 1e-12) << "dt " << dt << " t " << st.t;
      ASSERT_NEAR(st.v, v, 1e-9) << "dt " << dt << " t " << st.t;
    }
  }
}

TEST(VmDynamics, CoastDownMatchesAnalyticSolution) {
  // m dv/dt = -(c_rr m g + rho CdA v^2 / 2): v(t) = sqrt(A/B) tan(atan(v0 sqrt(B/A)) - sqrt(AB) t).
  // The step solves this Riccati equation exactly, so the tolerance is rounding: 1e-9 m/s
  // and 1e-6 m over the whole coast-down (about 190 s to a stop from 30 m/s).
  const VehicleParams p = documented_estimates();
  const double a = p.rolling_resistance * p.gravity_mps2;
  const double b = 0.5 * p.air_density_kgpm3 * p.drag_area_m2 / p.mass_kg;
  const double v0 = 30.0;
  const double phi = std::atan(v0 * std::sqrt(b / a));
  const double k = std::sqrt(a * b);
  const double t_stop = phi / k;
  auto v_exact = [&](double t) { return t >= t_stop ? 0.0 : std::sqrt(a / b) * std::tan(phi - k * t); };
  auto s_exact = [&](double t) {
    const double x = k * std::min(t, t_stop);
    return std::log(std::cos(x) + v0 * std::sqrt(b / a) * std::sin(x)) / b;
  };
  ASSERT_GT(t_stop, 150.0);
  for (double dt : {0.01, 0.05, 1.0}) {
    auto st = make_state(p, v0);
    double prev_s = 0.0;
    run(st, p, dt, 220.0, [](double) { return 0.0; }, 0.0, [&](const DynamicsState<double>& s) {
      ASSERT_NEAR(s.v, v_exact(s.t), 1e-9) << "dt " << dt << " t " << s.t;
      ASSERT_NEAR(s.s, s_exact(s.t), 1e-6) << "dt " << dt << " t " << s.t;
      ASSERT_GE(s.s, prev_s);
      ASSERT_EQ(s.a_pt, 0.0);
      ASSERT_EQ(s.a_br, 0.0);
      prev_s = s.s;
    });
    EXPECT_EQ(st.v, 0.0);
    EXPECT_EQ(st.a, 0.0);
  }
}

TEST(VmDynamics, StandstillHoldsAndNeverReverses) {
  const VehicleParams p = documented_estimates();
  // Braked at rest on the flat, uphill and downhill (5%): stays put.
  for (double grade : {0.0, 0.05, -0.05}) {
    for (double cmd : {-1.0, -3.5}) {
      auto st = make_state(p, 0.0, cmd, 50.0);
      run(st, p, 0.01, 10.0, [cmd](double) { return cmd; }, grade, [&](const DynamicsState<double>& s) {
        ASSERT_EQ(s.v, 0.0);
        ASSERT_EQ(s.s, 50.0);
        ASSERT_EQ(s.a, 0.0);
      });
    }
  }
  // No command on an uphill: does not roll back.
  auto st = make_state(p, 0.0, 0.0, 50.0);
  run(st, p, 0.01, 10.0, [](double) { return 0.0; }, 0.05, [&](const DynamicsState<double>& s) {
    ASSERT_EQ(s.v, 0.0);
    ASSERT_EQ(s.s, 50.0);
  });
  // Braking to a stop: speed reaches 0 and stays; position never decreases.
  for (double dt : {0.001, 0.01, 0.05}) {
    auto b = make_state(p, 8.0);
    double prev = 0.0;
    run(b, p, dt, 15.0, [](double) { return -2.0; }, 0.0, [&](const DynamicsState<double>& s) {
      ASSERT_GE(s.v, 0.0);
      ASSERT_GE(s.s, prev);
      prev = s.s;
    });
    EXPECT_EQ(b.v, 0.0);
    // Stopping distance is close to v0^2 / (2 * 2) plus the delay and lag travel.
    EXPECT_NEAR(b.s, 8.0 * 8.0 / 4.0 + 8.0 * 0.4, 2.0);
  }
}

TEST(VmDynamics, PowerLimitAtHighSpeed) {
  // With no road load and the propulsion at its power limit, v dv/dt = P / m, so
  // v(t)^2 = v0^2 + 2 P t / m. The limit's mean over a step is Simpson's rule on a
  // second-order speed prediction: within 1e-6 m/s over 20 s for dt <= 50 ms.
  VehicleParams p = no_road_load();
  p.drivetrain_power_w = 60000.0;
  for (double dt : {0.001, 0.01, 0.05}) {
    auto st = make_state(p, 30.0, 2.0);
    ASSERT_LT(max_accel(p, 30.0), 2.0);
    run(st, p, dt, 20.0, [](double) { return 2.0; }, 0.0, [&](const DynamicsState<double>& s) {
      const double v = std::sqrt(30.0 * 30.0 + 2.0 * p.drivetrain_power_w * s.t / p.mass_kg);
      ASSERT_NEAR(s.v, v, 1e-6) << "dt " << dt << " t " << s.t;
      ASSERT_NEAR(s.a, p.drivetrain_power_w / (p.mass_kg * s.v), 1e-9);
    });
  }
  // Reaching the power limit inside a step (a_pt = 2 meets P / (m v) at v = 18.45 m/s).
  for (double dt : {0.001, 0.01, 0.05}) {
    auto st = make_state(p, 15.0, 2.0);
    const double vs = p.drivetrain_power_w / (p.mass_kg * 2.0);
    const double ts = (vs - 15.0) / 2.0;
    run(st, p, dt, 10.0, [](double) { return 2.0; }, 0.0, [&](const DynamicsState<double>& s) {
      const double v =
          s.t < ts ? 15.0 + 2.0 * s.t : std::sqrt(vs * vs + 2.0 * p.drivetrain_power_w / p.mass_kg * (s.t - ts));
      ASSERT_NEAR(s.v, v, 1e-6) << "dt " << dt << " t " << s.t;
    });
  }
  // At low speed the traction limit holds instead.
  p.traction_limit_mps2 = 1.0;
  EXPECT_EQ(max_accel(p, 5.0), 1.0);
  EXPECT_NEAR(max_accel(p, 50.0), 60000.0 / (p.mass_kg * 50.0), 1e-12);
  auto st = make_state(p, 2.0, 2.0);
  run(st, p, 0.01, 3.0, [](double) { return 2.0; }, 0.0, [](const DynamicsState<double>&) {});
  EXPECT_NEAR(st.v, 5.0, 1e-9);
  // With the defaults the RAV4 is power-limited above P / (m a_max) = 36.9 m/s at 2 m/s^2.
  const VehicleParams d = documented_estimates();
  EXPECT_EQ(max_accel(d, 36.0), d.traction_limit_mps2 < d.drivetrain_power_w / (d.mass_kg * 36.0)
                                    ? d.traction_limit_mps2
                                    : d.drivetrain_power_w / (d.mass_kg * 36.0));
  EXPECT_LT(max_accel(d, 40.0), 2.0);
}

// The command profile of the step-size test: piecewise constant on a 50 ms grid.
double profile(double t) {
  if (t < 2.0) return -1.0;    // held at rest on the grade
  if (t < 27.0) return 2.0;    // launch, power-limited at the end (above 36.9 m/s)
  if (t < 31.0) return 0.0;    // coast
  if (t < 32.5) return -0.2;   // powertrain-only deceleration
  if (t < 48.0) return -3.0;   // brake to a stop and hold
  if (t < 51.0) return 1.0;    // move off
  if (t < 54.3) return -0.5;   // light brake
  if (t < 56.15) return 1.5;
  return -3.5;                 // hard stop
}

TEST(VmDynamics, StepSizeIndependence) {
  // The stated tolerance of the integration: dt = 1, 10 and 50 ms agree within 1e-6 m/s
  // and 1e-5 m over this 60 s profile (grade 1%).
  const VehicleParams p = documented_estimates();
  const double grade = 0.01;
  std::vector<std::vector<std::array<double, 2>>> runs;
  for (double dt : {0.001, 0.01, 0.05}) {
    auto st = make_state(p, 0.0, -1.0);
    std::vector<std::array<double, 2>> samples;
    const long per_second = std::lround(1.0 / dt);
    long k = 0;
    run(st, p, dt, 60.0, profile, grade, [&](const DynamicsState<double>& s) {
      ++k;
      ASSERT_GE(s.v, 0.0);
      if (k % per_second == 0) samples.push_back({s.v, s.s});
    });
    ASSERT_EQ(samples.size(), 60u);
    runs.push_back(samples);
  }
  double max_dv = 0.0, max_ds = 0.0, vmax = 0.0;
  for (std::size_t i = 0; i < 60; ++i) {
    vmax = std::max(vmax, runs[0][i][0]);
    for (std::size_t r = 1; r < runs.size(); ++r) {
      max_dv = std::max(max_dv, std::fabs(runs[r][i][0] - runs[0][i][0]));
      max_ds = std::max(max_ds, std::fabs(runs[r][i][1] - runs[0][i][1]));
    }
  }
  RecordProperty("max_dv", std::to_string(max_dv));
  RecordProperty("max_ds", std::to_string(max_ds));
  std::printf("step-size independence: max |dv| %.3g m/s, max |ds| %.3g m (vmax %.1f m/s)\n", max_dv, max_ds, vmax);
  EXPECT_GT(vmax, 37.0);  // the profile reaches the power limit
  EXPECT_EQ(runs[0][46][0], 0.0);  // stopped and held at t = 47 s
  EXPECT_EQ(runs[0][59][0], 0.0);  // and at the end
  EXPECT_LT(max_dv, 1e-6);
  EXPECT_LT(max_ds, 1e-5);
}

TEST(VmDynamics, StepSizeIndependenceRandomProfiles) {
  // 20 seeds: piecewise-constant commands on a 50 ms grid (0.5-5 s segments in
  // -3.5..2.0 m/s^2, a fifth of them in the coast band), a random grade in +-3% and a
  // random start speed. Same tolerance: 1e-6 m/s and 1e-5 m.
  const VehicleParams p = documented_estimates();
  double worst_v = 0.0, worst_s = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    auto uni = [&](double a, double b) { return a + (b - a) * static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    std::vector<std::pair<double, double>> segs;
    for (double t = 0.0; t < 60.0;) {
      const double len = std::round(uni(0.5, 5.0) / 0.05) * 0.05;
      double u = uni(-3.5, 2.0);
      if (uni(0.0, 1.0) < 0.2) u = uni(-0.3, 0.0);
      segs.push_back({t, u});
      t += len;
    }
    const double grade = uni(-0.03, 0.03), v0 = uni(0.0, 35.0);
    auto cmd = [&](double t) {
      double u = segs[0].second;
      for (const auto& sg : segs) {
        if (sg.first <= t) u = sg.second;
      }
      return u;
    };
    std::vector<std::vector<std::array<double, 2>>> runs;
    for (double dt : {0.001, 0.01, 0.05}) {
      auto st = make_state(p, v0);
      std::vector<std::array<double, 2>> samples;
      const long per_second = std::lround(1.0 / dt);
      long k = 0;
      run(st, p, dt, 60.0, cmd, grade, [&](const DynamicsState<double>& s) {
        ++k;
        if (k % per_second == 0) samples.push_back({s.v, s.s});
      });
      runs.push_back(samples);
    }
    for (std::size_t i = 0; i < runs[0].size(); ++i) {
      for (std::size_t r = 1; r < runs.size(); ++r) {
        worst_v = std::max(worst_v, std::fabs(runs[r][i][0] - runs[0][i][0]));
        worst_s = std::max(worst_s, std::fabs(runs[r][i][1] - runs[0][i][1]));
      }
    }
  }
  std::printf("random profiles: max |dv| %.3g m/s, max |ds| %.3g m\n", worst_v, worst_s);
  EXPECT_LT(worst_v, 1e-6);
  EXPECT_LT(worst_s, 1e-5);
}

TEST(VmDynamics, ExactWithoutAeroForAnyCommandShape) {
  // With B = 0 every part of the step is exact (lags, thresholds, rolling resistance,
  // grade): ramps crossing the coast threshold and the brake limit give the same state
  // for any dt to rounding.
  VehicleParams p = documented_estimates();
  p.drag_area_m2 = 0.0;
  p.drivetrain_power_w = 1.0e6;
  p.max_brake_decel_mps2 = 2.5;
  std::vector<double> finals;
  for (double dt : {0.001, 0.008, 0.05}) {
    auto st = make_state(p, 25.0);
    st.history.push(0.0, 0.0);
    st.history.push(4.0, -4.0);   // ramp down through c and c - b_max
    st.history.push(6.0, -4.0);
    st.history.push(8.0, 1.5);    // and back up
    st.history.push(100.0, 1.5);
    DynamicsInput<double> in;
    in.command_in_history = true;
    in.grade_rad = -0.02;
    for (int k = 0; k < std::lround(12.0 / dt); ++k) advance(st, in, p, dt);
    EXPECT_GT(st.v, 1.0);
    finals.push_back(st.v);
    finals.push_back(st.s);
  }
  EXPECT_NEAR(finals[2], finals[0], 1e-9);
  EXPECT_NEAR(finals[4], finals[0], 1e-9);
  EXPECT_NEAR(finals[3], finals[1], 1e-8);
  EXPECT_NEAR(finals[5], finals[1], 1e-8);
}

TEST(VmDynamics, PureStepEqualsAdvance) {
  const VehicleParams p = documented_estimates();
  auto a = make_state(p, 12.0);
  auto b = a;
  for (int k = 0; k < 500; ++k) {
    DynamicsInput<double> in;
    in.accel_cmd = std::sin(k * 0.05);
    advance(a, in, p, 0.01);
    b = step(std::move(b), in, p, 0.01);
    ASSERT_EQ(a.v, b.v);
    ASSERT_EQ(a.s, b.s);
  }
  DynamicsInput<double> in;
  auto c = step(a, in, p, 0.0);
  EXPECT_EQ(c.v, a.v);
  EXPECT_THROW(advance(a, in, p, -0.01), std::invalid_argument);
}

// v after a braking-and-accelerating profile as a function of one coefficient.
template <typename T>
T final_speed(const VehicleParamsT<T>& p, double dt) {
  auto st = make_state<T>(p, T(25.0));
  for (int k = 0; k < std::lround(8.0 / dt); ++k) {
    const double t = k * dt + 0.5 * dt;
    DynamicsInput<T> in;
    in.accel_cmd = T(t < 2.0 ? -2.0 : (t < 4.0 ? 1.5 : -0.1));
    in.grade_rad = T(0.01);
    advance(st, in, p, dt);
  }
  return st.v;
}

TEST(VmDynamics, CompilesForJetLikeTypesAndDifferentiates) {
  const VehicleParams p = documented_estimates();
  // Dead time 0.153 so its breakpoints fall inside the 10 ms steps.
  VehicleParams base = p;
  base.actuator_dead_time_s = 0.153;
  for (const auto& [name, ptr] : std::vector<std::pair<const char*, double VehicleParams::*>>{
           {"mass_kg", &VehicleParams::mass_kg},
           {"actuator_dead_time_s", &VehicleParams::actuator_dead_time_s},
           {"powertrain_tau_s", &VehicleParams::powertrain_tau_s},
           {"brake_tau_s", &VehicleParams::brake_tau_s},
           {"brake_activation_delay_s", &VehicleParams::brake_activation_delay_s},
           {"drag_area_m2", &VehicleParams::drag_area_m2},
           {"rolling_resistance", &VehicleParams::rolling_resistance}}) {
    // Derivative through the dual type: seed the member.
    VehicleParamsT<Dual> pd = params_cast<Dual>(base);
    const std::size_t offset = static_cast<std::size_t>(reinterpret_cast<const char*>(&(base.*ptr)) -
                                                        reinterpret_cast<const char*>(&base)) /
                               sizeof(double);
    reinterpret_cast<Dual*>(&pd)[offset].v = 1.0;
    const Dual vd = final_speed(pd, 0.01);
    // Central difference in double.
    const double h = 1e-6 * std::max(1.0, std::fabs(base.*ptr));
    VehicleParams plus = base, minus = base;
    plus.*ptr += h;
    minus.*ptr -= h;
    const double fd = (final_speed(plus, 0.01) - final_speed(minus, 0.01)) / (2.0 * h);
    EXPECT_NEAR(vd.a, final_speed(base, 0.01), 1e-12) << name;
    EXPECT_NEAR(vd.v, fd, 1e-5 * std::max(1.0, std::fabs(fd))) << name;
    EXPECT_NE(vd.v, 0.0) << name;
  }
}

}  // namespace
}  // namespace sail::vehicle_model
