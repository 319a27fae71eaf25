#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>

#include "sail/vehicle_model/driver.hpp"
#include "sail/vehicle_model/dynamics.hpp"
#include "sail/vehicle_model/params.hpp"

namespace sail::vehicle_model {
namespace {

// The driver driving the RAV4 model behind a lead whose speed is a function of time.
struct ClosedLoop {
  VehicleParams vp = default_params();
  HumanDriver driver;
  DynamicsState<double> car;
  bool has_lead = false;
  double lead_s = 0.0;
  double lead_v = 0.0;
  double min_gap = 1e9;
  bool pedals_both = false;

  ClosedLoop(DriverParams dp, double v0, std::optional<double> gap0 = std::nullopt, double lead_v0 = 0.0)
      : driver(dp), car(make_state(vp, v0)) {
    if (gap0) {
      has_lead = true;
      lead_s = *gap0;
      lead_v = lead_v0;
    }
  }

  template <typename LeadAccel>
  void run(double seconds, LeadAccel&& lead_accel, double dt = 0.01) {
    for (long k = 0; k < std::lround(seconds / dt); ++k) {
      DriverInputs in;
      in.speed_mps = car.v;
      in.road_load_mps2 = road_load_accel(vp, car.v, 0.0);
      if (has_lead) in.lead = DriverLead{lead_s - car.s, lead_v};
      const auto o = driver.step(in, dt);
      if (o.gas_pressed && o.brake_pressed) pedals_both = true;
      DynamicsInput<double> din;
      din.accel_cmd = o.accel_cmd_mps2;
      advance(car, din, vp, dt);
      if (has_lead) {
        const double a = lead_accel(car.t);
        const double v1 = std::max(0.0, lead_v + a * dt);
        lead_s += 0.5 * (lead_v + v1) * dt;
        lead_v = v1;
        min_gap = std::min(min_gap, lead_s - car.s);
      }
    }
  }
};

TEST(VmDriver, IdmFormula) {
  DriverParams p;
  // Free road: a (1 - (v / v0)^4).
  EXPECT_DOUBLE_EQ(idm_accel(p, 20.0, 25.0, std::nullopt), 1.0 * (1.0 - std::pow(0.8, 4.0)));
  EXPECT_DOUBLE_EQ(idm_accel(p, 0.0, 25.0, std::nullopt), 1.0);
  // With a lead: s* = s0 + v T + v dv / (2 sqrt(a b)).
  const double v = 20.0, vl = 15.0, gap = 40.0;
  const double s_star = 2.0 + v * 1.5 + v * (v - vl) / (2.0 * std::sqrt(1.0 * 1.5));
  EXPECT_DOUBLE_EQ(idm_accel(p, v, 25.0, DriverLead{gap, vl}),
                   1.0 * (1.0 - std::pow(v / 25.0, 4.0) - (s_star / gap) * (s_star / gap)));
  // A faster lead cannot make s* smaller than s0 + ... (the max(0, .) term).
  EXPECT_DOUBLE_EQ(idm_accel(p, 1.0, 25.0, DriverLead{10.0, 30.0}),
                   1.0 * (1.0 - std::pow(1.0 / 25.0, 4.0) - std::pow(2.0 / 10.0, 2.0)));
}

TEST(VmDriver, PedalsFollowTheCommand) {
  DriverParams p;
  p.pedal_tau_s = 0.0;
  HumanDriver d(p);
  DriverInputs in;
  in.speed_mps = 10.0;
  in.road_load_mps2 = 0.2;
  auto o = d.step(in, 0.01);  // far below the desired speed: accelerate
  EXPECT_GT(o.accel_cmd_mps2, 0.05);
  EXPECT_TRUE(o.gas_pressed);
  EXPECT_FALSE(o.brake_pressed);
  in.lead = DriverLead{5.0, 0.0};  // stopped car close ahead: brake hard
  o = d.step(in, 0.01);
  EXPECT_EQ(o.accel_cmd_mps2, -p.max_decel_mps2);
  EXPECT_TRUE(o.brake_pressed);
  EXPECT_FALSE(o.gas_pressed);
  // In the coast band: neither pedal.
  in.lead.reset();
  in.speed_mps = p.desired_speed_mps * std::pow(1.1, 0.25);  // a_idm = -0.1
  in.road_load_mps2 = 0.0;
  o = d.step(in, 0.01);
  EXPECT_NEAR(o.accel_cmd_mps2, -0.1, 1e-12);
  EXPECT_FALSE(o.gas_pressed);
  EXPECT_FALSE(o.brake_pressed);
}

TEST(VmDriver, PedalLagIsExact) {
  DriverParams p;
  p.pedal_tau_s = 0.5;
  HumanDriver d(p, 0.0);
  DriverInputs in;
  in.speed_mps = 0.0;
  in.lead.reset();
  // At rest with no lead: a_idm = a_max = 1 -> target 1.
  double t = 0.0;
  for (int k = 0; k < 100; ++k) {
    const auto o = d.step(in, 0.01);
    t += 0.01;
    ASSERT_NEAR(o.accel_cmd_mps2, 1.0 - std::exp(-t / 0.5), 1e-12);
  }
}

TEST(VmDriver, StandstillHoldsTheBrake) {
  HumanDriver d;
  DriverInputs in;
  in.speed_mps = 0.0;
  in.lead = DriverLead{2.0, 0.0};
  DriverOutputs o;
  for (int k = 0; k < 300; ++k) o = d.step(in, 0.01);
  EXPECT_TRUE(o.brake_pressed);
  EXPECT_LE(o.accel_cmd_mps2, -0.999);  // -hold_decel after the pedal lag
}

TEST(VmDriver, FreeRoadSettlesAtTheDesiredSpeed) {
  DriverParams p;
  p.desired_speed_mps = 25.0;
  ClosedLoop loop(p, 10.0);
  loop.run(150.0, [](double) { return 0.0; });
  EXPECT_NEAR(loop.car.v, 25.0, 0.05);  // the road-load feed-forward removes the offset
  EXPECT_FALSE(loop.pedals_both);
  // The override of the desired speed (e.g. a posted limit).
  HumanDriver d(p);
  DriverInputs in;
  in.speed_mps = 20.0;
  in.desired_speed_mps = 20.0;
  d.reset(0.0);
  DriverOutputs o;
  for (int k = 0; k < 500; ++k) o = d.step(in, 0.01);
  EXPECT_NEAR(o.idm_accel_mps2, 0.0, 1e-12);
}

TEST(VmDriver, FollowsASteadyLeadAtTheEquilibriumGap) {
  DriverParams p;
  ClosedLoop loop(p, 20.0, 60.0, 20.0);
  loop.run(200.0, [](double) { return 0.0; });
  const double v = 20.0;
  const double s_e = (p.min_gap_m + v * p.time_headway_s) / std::sqrt(1.0 - std::pow(v / p.desired_speed_mps, 4.0));
  EXPECT_NEAR(loop.car.v, 20.0, 0.02);
  EXPECT_NEAR(loop.lead_s - loop.car.s, s_e, 0.3);
}

TEST(VmDriver, NoCollisionWhenTheLeadBrakesForManyDrivers) {
  // The lead brakes at 4 m/s^2 from 25 m/s to a stop and later drives off; 30 sampled
  // drivers (20% spread) following at their equilibrium distance never touch it.
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    std::mt19937_64 rng(seed);
    const DriverParams p = sample_driver(DriverParams{}, 0.2, rng);
    const double v = 25.0;
    const double ratio = std::min(0.95, v / p.desired_speed_mps);
    const double s_e = (p.min_gap_m + v * p.time_headway_s) / std::sqrt(1.0 - std::pow(ratio, 4.0));
    ClosedLoop loop(p, v, s_e, v);
    loop.run(60.0, [](double t) { return t > 10.0 && t < 16.25 ? -4.0 : (t > 40.0 ? 1.0 : 0.0); });
    EXPECT_GT(loop.min_gap, 0.5) << "seed " << seed;
    EXPECT_FALSE(loop.pedals_both);
  }
}

TEST(VmDriver, DeterministicForTheSameParameters) {
  std::mt19937_64 a(7), b(7);
  const DriverParams pa = sample_driver(DriverParams{}, 0.3, a);
  const DriverParams pb = sample_driver(DriverParams{}, 0.3, b);
  EXPECT_EQ(pa.desired_speed_mps, pb.desired_speed_mps);
  EXPECT_EQ(pa.time_headway_s, pb.time_headway_s);
  ClosedLoop x(pa, 15.0, 30.0, 10.0), y(pb, 15.0, 30.0, 10.0);
  auto lead = [](double t) { return std::sin(0.3 * t); };
  x.run(30.0, lead);
  y.run(30.0, lead);
  EXPECT_EQ(x.car.v, y.car.v);
  EXPECT_EQ(x.car.s, y.car.s);
}

TEST(VmDriver, SampledDriversStayWithinTheSpread) {
  const DriverParams mean;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    std::mt19937_64 rng(seed);
    const DriverParams p = sample_driver(mean, 0.25, rng);
    ASSERT_GE(p.desired_speed_mps, 0.75 * mean.desired_speed_mps);
    ASSERT_LE(p.desired_speed_mps, 1.25 * mean.desired_speed_mps);
    ASSERT_GE(p.time_headway_s, 0.75 * mean.time_headway_s);
    ASSERT_LE(p.time_headway_s, 1.25 * mean.time_headway_s);
    ASSERT_GE(p.comfort_decel_mps2, 0.75 * mean.comfort_decel_mps2);
    ASSERT_EQ(p.max_decel_mps2, mean.max_decel_mps2);
  }
  std::mt19937_64 rng(1);
  EXPECT_THROW((void)sample_driver(mean, 1.0, rng), std::invalid_argument);
}

TEST(VmDriver, InvalidParamsNameTheField) {
  DriverParams p;
  p.time_headway_s = -1.0;
  try {
    HumanDriver d(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(std::string(e.what()).starts_with("driver params: time_headway_s must be >= 0")) << e.what();
  }
  DriverParams q;
  q.brake_threshold_mps2 = 0.1;
  EXPECT_THROW(q.validate(), std::invalid_argument);
  DriverParams r;
  r.desired_speed_mps = 0.0;
  EXPECT_THROW(r.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace sail::vehicle_model
