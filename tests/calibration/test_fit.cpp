// fit_plant on drives simulated with known coefficients through the same dynamics: it must
// recover them, over several seeds and coefficient sets, and refuse bad requests clearly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>

#include "sail/calibration/plant_fit.hpp"
#include "sail/vehicle_model/dynamics.hpp"

namespace sail::calibration {
namespace {

// A 300 s drive like the bench's: a P controller (0.8 1/s, commands clamped to -3..1.5
// m/s^2, sent at 30 Hz) follows a setpoint ramped at 1.5 m/s^2 up and 2 m/s^2 down to a
// new random target (12..32 m/s) every 15-40 s; the speed reported at 50 Hz with noise of
// sd `noise` m/s. Simulated with `truth` through vehicle_model::advance, commands held at their own
// timestamps and taken as the cruise's (net accelerations the PCM maps to the paths).
Drive simulated_drive(const vehicle_model::VehicleParams& truth, unsigned seed, double noise = 0.02) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> target_speed(12.0, 32.0), hold(15.0, 40.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  DriveSegment seg;
  seg.engaged_s = 0.0;
  seg.start_s = 1.0;
  seg.end_s = 300.0;
  vehicle_model::DynamicsState<double> st = vehicle_model::make_state(truth, 22.0, 0.0, 0.0, 0.0, true);
  vehicle_model::DynamicsInput<double> in;
  in.command_in_history = true;
  in.net_command = true;
  double target = 22.0, ramp = 22.0, next_change = 5.0, last_tc = 0.0;
  seg.commands.push_back({0.0, 0.0});
  for (int k = 1; k <= 15000; ++k) {  // 50 Hz
    const double t = k * 0.02;
    // Commands at 30 Hz between the speed samples.
    const int c0 = static_cast<int>(std::ceil((t - 0.02) * 30.0 + 1e-9)), c1 = static_cast<int>(std::floor(t * 30.0));
    for (int c = c0; c <= c1; ++c) {
      const double tc = c / 30.0;
      if (tc >= next_change) target = target_speed(rng), next_change = tc + hold(rng);
      const double dt = tc - last_tc;
      last_tc = tc;
      ramp = std::clamp(target, ramp - 2.0 * dt, ramp + 1.5 * dt);
      const double u = std::clamp(0.8 * (ramp - st.v), -3.0, 1.5);
      st.history.hold(tc, u);
      seg.commands.push_back({tc, u});
    }
    vehicle_model::advance(st, in, truth, t - st.t);
    if (t >= seg.start_s) seg.speeds.push_back({t, st.v + noise * n01(rng)});
  }
  Drive d;
  d.segments.push_back(std::move(seg));
  d.stats.engaged_s = 299.0;
  return d;
}

struct Case {
  unsigned seed;
  double dead, pt_tau, br_tau, br_delay, coast, crr, cda;
  double compensation = 1.0;  // road_load_compensation: 0 lets the drive show the road load
};

// The windows of the fits below: 20 s after a 10 s warm-up (15 of them in 299 s).
PlantFitOptions twenty_second_windows(std::vector<std::string> fit) {
  PlantFitOptions o;
  o.window_s = 20;
  o.warmup_s = 10;
  o.fit = std::move(fit);
  return o;
}

vehicle_model::VehicleParams with(const Case& c) {
  vehicle_model::VehicleParams p = vehicle_model::documented_estimates();
  p.road_load_compensation = c.compensation;
  p.actuator_dead_time_s = c.dead;
  p.powertrain_tau_s = c.pt_tau;
  p.brake_tau_s = c.br_tau;
  p.brake_activation_delay_s = c.br_delay;
  p.coast_threshold_mps2 = c.coast;
  p.rolling_resistance = c.crr;
  p.drag_area_m2 = c.cda;
  return p;
}

// The lags, delays and the coast threshold (and, on a car whose PCM does not compensate
// road load, rolling resistance and drag too) recovered from the documented estimates'
// starting point, to within a few standard deviations and a small absolute margin, the
// residual at the noise. The drives never go below 12 m/s: nothing for the low-speed gain.
TEST(CalFit, RecoversEveryCoefficientOverSeedsAndCorners) {
  const Case cases[] = {
      {1, 0.30, 1.00, 0.60, 0.10, -0.30, 0.010, 0.86, 1.0},
      {2, 0.10, 0.25, 0.15, 0.30, -0.60, 0.012, 0.70, 1.0},
      {3, 0.45, 1.80, 1.20, 0.05, -0.15, 0.014, 1.00, 0.0},
      {4, 0.20, 0.60, 0.30, 0.20, -0.90, 0.007, 1.10, 0.0},
  };
#ifdef SAIL_SANITIZED
  // One car with the PCM's road-load compensation and one without (the branch that also
  // fits rolling resistance and drag): every path of the fit, at half the cost (the four
  // cases are 350 s under ASan+UBSan); the other two corners are the Release tree's.
  const Case* const picked[] = {&cases[0], &cases[2]};
#else
  const Case* const picked[] = {&cases[0], &cases[1], &cases[2], &cases[3]};
#endif
  for (const Case* pc : picked) {
    const Case& c = *pc;
    const vehicle_model::VehicleParams truth = with(c);
    const Drive d = simulated_drive(truth, c.seed);
    SCOPED_TRACE("case seed " + std::to_string(c.seed));
    std::vector<std::string> keys{"actuator_dead_time_s", "powertrain_tau_s", "brake_tau_s", "brake_activation_delay_s",
                                  "coast_threshold_mps2"};
    if (c.compensation == 0.0) keys.insert(keys.end(), {"rolling_resistance", "drag_area_m2"});
    const PlantFitOptions o = twenty_second_windows(keys);
    EXPECT_LT(speed_rms(d, truth, o), 0.021);  // the truth explains the drive to its noise
    vehicle_model::VehicleParams start = vehicle_model::documented_estimates();
    start.road_load_compensation = c.compensation;
    const PlantFitResult r = fit_plant(d, start, o);
    EXPECT_TRUE(r.converged) << r.report;
    ASSERT_EQ(r.coefficients.size(), keys.size());
    EXPECT_EQ(r.windows, 15u);  // 299 s in 20 s windows, the last one 19 s
    EXPECT_LT(r.rms_fitted_mps, 0.021);  // the 0.02 m/s sensor noise
    EXPECT_GT(r.rms_initial_mps, 2 * r.rms_fitted_mps);
    const double want[] = {c.dead, c.pt_tau, c.br_tau, c.br_delay, c.coast, c.crr, c.cda};
    for (std::size_t i = 0; i < r.coefficients.size(); ++i) {
      const FittedCoefficient& f = r.coefficients[i];
      EXPECT_EQ(f.key, keys[i]);
      EXPECT_TRUE(std::isfinite(f.stddev)) << f.key;
      EXPECT_NEAR(f.fitted, want[i], 4 * f.stddev + 0.002 * std::fabs(want[i]) + 1e-4) << f.key;
      EXPECT_FALSE(f.at_domain_bound) << f.key;
    }
    // The result's params are the start with the fitted values set, nothing else changed.
    EXPECT_EQ(r.params.mass_kg, start.mass_kg);
    EXPECT_EQ(r.params.powertrain_tau_s, r.coefficients[1].fitted);
    // speed_rms scores the fitted params as the fit did (its own solve of the windows'
    // starts may land a hair lower).
    EXPECT_NEAR(speed_rms(d, r.params, o), r.rms_fitted_mps, 1e-3 * r.rms_fitted_mps);
  }
}

TEST(CalFit, ASubsetIsFittedAndTheRestKeptExactly) {
  const vehicle_model::VehicleParams truth = with({5, 0.15, 0.9, 0.2, 0.1, -0.3, 0.010, 0.86});
  const Drive d = simulated_drive(truth, 5);
  const PlantFitOptions o = twenty_second_windows({"powertrain_tau_s"});
  const PlantFitResult r = fit_plant(d, vehicle_model::documented_estimates(), o);
  ASSERT_EQ(r.coefficients.size(), 1u);
  EXPECT_EQ(r.coefficients[0].key, "powertrain_tau_s");
  EXPECT_NEAR(r.coefficients[0].fitted, 0.9, 0.01);
  vehicle_model::VehicleParams expect = vehicle_model::documented_estimates();
  expect.powertrain_tau_s = r.coefficients[0].fitted;
  EXPECT_EQ(std::memcmp(&expect, &r.params, sizeof expect), 0);
}

// k-fold by window on a car of known coefficients: each fold holds out every third window,
// and the held-out windows are explained as well as the fitted ones (to the noise).
TEST(CalFit, CrossValidationScoresEachWindowWithTheFoldThatDidNotSeeIt) {
  const vehicle_model::VehicleParams truth = with({7, 0.15, 0.9, 0.2, 0.1, -0.3, 0.010, 0.86});
  const Drive d = simulated_drive(truth, 7);
  const PlantFitOptions o = twenty_second_windows({"powertrain_tau_s"});
  static int seen_folds = 0;  // the progress callback is a plain function pointer
  seen_folds = 0;
  const CrossValidation cv =
      cross_validate(d, vehicle_model::documented_estimates(), 3, o, nullptr, [](int, int folds) { seen_folds = folds; });
  EXPECT_EQ(seen_folds, 3);
  EXPECT_EQ(cv.windows, 15u);
  ASSERT_EQ(cv.folds.size(), 3u);
  std::vector<int> count(15, 0);
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(cv.folds[f].held_out.size(), 5u);
    for (std::size_t i : cv.folds[f].held_out) {
      EXPECT_EQ(i % 3, f);
      ++count[i];
    }
    ASSERT_EQ(cv.folds[f].coefficients.size(), 1u);
    EXPECT_NEAR(cv.folds[f].coefficients[0].fitted, 0.9, 0.02);
    EXPECT_LT(cv.folds[f].rms_held_out_mps, 0.022);
    EXPECT_LT(cv.folds[f].rms_train_mps, 0.022);
  }
  for (int c : count) EXPECT_EQ(c, 1);  // every window held out exactly once
  EXPECT_LT(cv.rms_in_sample_mps, 0.021);
  EXPECT_LT(cv.rms_held_out_mps, 1.1 * cv.rms_in_sample_mps);
  EXPECT_THROW(cross_validate(d, vehicle_model::documented_estimates(), 1, o), std::invalid_argument);
  try {
    cross_validate(d, vehicle_model::documented_estimates(), 16, o);
    ADD_FAILURE() << "16 folds of 15 windows accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "cross-validation: 16 folds need at least as many windows; the drive has 15 (shorten --window)");
  }
}

TEST(CalFit, BadRequestsAreRefusedWithTheirReason) {
  const Drive d = simulated_drive(vehicle_model::documented_estimates(), 6);
  auto message = [&](PlantFitOptions o, const Drive& drive) {
    try {
      fit_plant(drive, vehicle_model::documented_estimates(), o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  PlantFitOptions o;
  o.fit = {"mass_kg"};
  EXPECT_EQ(message(o, d),
            "fit: cannot fit \"mass_kg\" (fittable: actuator_dead_time_s, powertrain_tau_s, brake_tau_s, "
            "brake_activation_delay_s, coast_threshold_mps2, rolling_resistance, drag_area_m2, "
            "standstill_release_delay_s, low_speed_gain, low_speed_gain_fade_mps)");
  o.fit = {"brake_tau_s", "brake_tau_s"};
  EXPECT_EQ(message(o, d), "fit: \"brake_tau_s\" is listed twice");
  o.fit = {};
  EXPECT_EQ(message(o, d), "fit: no coefficient to fit");
  o = {};
  o.window_s = 0;
  EXPECT_EQ(message(o, d), "fit: the window must be a positive number of seconds");
  o = {};
  o.sample_period_s = -1;
  EXPECT_EQ(message(o, d), "fit: the sample period must be a positive number of seconds");
  EXPECT_EQ(message({}, Drive{}),
            "fit: the drive has no window to fit (no engaged stretch that, after a 4 s warm-up, has 5 speed samples "
            "0.1 s apart)");
  // A drive that stops in every window has nothing the lags describe.
  o = {};
  o.min_speed_mps = 40.0;
  EXPECT_EQ(message(o, d),
            "fit: the drive has no window to fit (no engaged stretch that, after a 4 s warm-up, has 5 speed samples "
            "0.1 s apart without slowing below 40 m/s)");
  o = {};
  o.warmup_s = -1;
  EXPECT_EQ(message(o, d), "fit: the warm-up must be a number of seconds >= 0");
  // A window too short to advance its edges (1e-20 s hung the fit) or to hold the lags.
  o = {};
  o.window_s = 1e-20;
  EXPECT_EQ(message(o, d), "fit: the window must be at least 0.5 s and 5 sample periods (0.5 s at 0.1 s), got 1e-20 s");
  o.sample_period_s = 0.2;
  o.window_s = 0.9;
  EXPECT_EQ(message(o, d), "fit: the window must be at least 0.5 s and 5 sample periods (1 s at 0.2 s), got 0.9 s");
  o = {};
  o.sample_period_s = 1e-20;
  EXPECT_EQ(message(o, d), "fit: the sample period must be at least 0.01 s, got 1e-20 s");
  try {
    speed_rms(d, vehicle_model::documented_estimates(), o);
    ADD_FAILURE() << "score took a sample period of 1e-20 s";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "fit: the sample period must be at least 0.01 s, got 1e-20 s");
  }
}

// Ceres converging says the steps got small, not that the drive pins anything down: with
// fewer residuals than unknowns the fit is not converged, and says why.
TEST(CalFit, AFitWithNoResidualToSpareIsNotConverged) {
  Drive d = simulated_drive(vehicle_model::documented_estimates(), 6);
  DriveSegment& seg = d.segments[0];
  seg.end_s = 4.45;  // one window after the 4 s warm-up: 5 samples 0.1 s apart, for 9 unknowns
  std::erase_if(seg.speeds, [](const SpeedPoint& p) { return p.t_s > 4.45; });
  std::erase_if(seg.commands, [](const CommandPoint& c) { return c.t_s > 4.45; });
  PlantFitOptions o;
  o.dead_time_grid = 0;
  const PlantFitResult r = fit_plant(d, vehicle_model::documented_estimates(), o);
  EXPECT_EQ(r.windows, 1u);
  EXPECT_EQ(r.residuals, 5u);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.not_identified, "5 speed residuals for 8 coefficients and 1 starting speeds: none left to measure the spread with")
      << r.report;
}

}  // namespace
}  // namespace sail::calibration
