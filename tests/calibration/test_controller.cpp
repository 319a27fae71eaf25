// fit_firmware on the lockstep bench's own telemetry (run in process, with its sensor
// noise), with the shipped firmware defaults and with a non-default config: every gain the
// drive identifies within 2% of the config that ran; fit_stock_acc on car following
// simulated with known gains; and the refusals, word for word.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>

#include "sail/bench/lockstep.hpp"
#include "sail/calibration/controller_fit.hpp"
#include "sail/can/integrity.hpp"
#include "sail/vehicle_model/acc_gains.hpp"

namespace sail::calibration {
namespace {

std::string source(const std::string& rel) { return std::string(SAIL_SOURCE_DIR) + "/" + rel; }

// The telemetry of a lockstep run of i24_morning (speed, radar and GPS noise; posted-speed
// steps both ways; Gunter traffic whose waves bring the CBF in).
std::vector<FirmwareSample> bench_telemetry(const std::string& firmware_json, double duration_s) {
  bench::LockstepOptions o;
  o.scenario_path = source("vehicle_model/scenarios/i24_morning.json");
  o.duration_s = duration_s;
  o.firmware_config_text = firmware_json;
  FirmwareLogBuilder b;
  bench::LockstepRecorders rec;
  rec.bus = [&](const can::Frame& f) { b.add(f); };
  bench::run_lockstep(o, rec);
  return b.take();
}

struct Truth {
  const char* key;
  double value;
};

void expect_recovered(const FirmwareFitResult& r, const std::vector<Truth>& truth, const std::string& what) {
  for (const Truth& t : truth) {
    const FittedGain& g = r.gain(t.key);
    if (!g.identified) {
      ADD_FAILURE() << what << ": " << t.key << " not identified: " << g.why_not;
      continue;
    }
    const double err = std::fabs(g.value - t.value);
    EXPECT_LE(err, 0.02 * std::fabs(t.value)) << what << ": " << t.key << " = " << g.value << " +- " << g.stddev
                                              << " (config " << t.value << ", " << g.samples << " samples)";
    // The interval is honest: the error within 3 of its standard deviations, or below the
    // telemetry's resolution.
    EXPECT_TRUE(err <= 3 * g.stddev || err <= 0.002 * std::fabs(t.value) + 1e-3)
        << what << ": " << t.key << " = " << g.value << " +- " << g.stddev << " (config " << t.value << ")";
  }
}

TEST(ControllerFit, RecoversTheShippedDefaultsFromABenchRun) {
  const auto samples = bench_telemetry("", 600);
  const FirmwareFitResult r = fit_firmware(samples);
  ASSERT_TRUE(r.converged);
  EXPECT_GT(r.nominal_samples, 1000u);
  EXPECT_GT(r.cbf_samples, 20u);
  EXPECT_LT(r.rms_nominal_mps2, 0.005);
  expect_recovered(r,
                   {{"nominal.k_p_per_s", 0.8},
                    {"cbf.k_cbf", 0.1},
                    {"cbf.t_min_s", 2.0},
                    {"cbf.s_min_m", 15.0},
                    {"ramp.up_rate_mps2", 1.5},
                    {"ramp.down_rate_mps2", 2.0}},
                   "defaults");
  // The defaults' limits (-3.5..2.0) are never reached on this drive: said, not guessed.
  for (const char* key : {"limits.u_min_mps2", "limits.u_max_mps2"}) {
    const FittedGain& g = r.gain(key);
    EXPECT_FALSE(g.identified) << key << " = " << g.value;
    EXPECT_NE(g.why_not.find("it never saturated"), std::string::npos) << g.why_not;
  }
}

TEST(ControllerFit, RecoversANonDefaultConfigFromABenchRun) {
  const std::string cfg = R"({"nominal": {"k_p_per_s": 1.2},
    "ramp": {"up_rate_mps2": 1.0, "down_rate_mps2": 2.5},
    "cbf": {"k_cbf": 0.2, "t_min_s": 1.6, "s_min_m": 10.0},
    "limits": {"u_min_mps2": -1.2, "u_max_mps2": 0.8}})";
  const auto samples = bench_telemetry(cfg, 600);
  const FirmwareFitResult r = fit_firmware(samples);
  ASSERT_TRUE(r.converged);
  expect_recovered(r,
                   {{"nominal.k_p_per_s", 1.2},
                    {"cbf.k_cbf", 0.2},
                    {"cbf.t_min_s", 1.6},
                    {"cbf.s_min_m", 10.0},
                    {"ramp.up_rate_mps2", 1.0},
                    {"ramp.down_rate_mps2", 2.5},
                    {"limits.u_min_mps2", -1.2},
                    {"limits.u_max_mps2", 0.8}},
                   "non-default");
  // The fitted gains as a firmware config take the bench's config keys.
  const std::string json = firmware_config_json(r);
  EXPECT_NE(json.find("\"k_p_per_s\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"u_max_mps2\""), std::string::npos) << json;
}

// A drive without a lead and at a constant setpoint: synthetic samples.
std::vector<FirmwareSample> cruising(std::size_t n, double wobble) {
  std::vector<FirmwareSample> xs;
  for (std::size_t i = 0; i < n; ++i) {
    FirmwareSample s;
    s.t_s = 0.1 * static_cast<double>(i);
    s.v_gr_mps = s.ramp_mps = 25.0;
    s.v_mps = 25.0 + wobble * std::sin(0.05 * static_cast<double>(i));
    s.u_nom_mps2 = s.u_cmd_mps2 = 0.8 * (s.ramp_mps - s.v_mps);
    s.controls_allowed = s.engaged = true;
    xs.push_back(s);
  }
  return xs;
}

TEST(ControllerFit, SaysWhichGainsALogCannotIdentify) {
  const FirmwareFitResult r = fit_firmware(cruising(600, 1.0));
  EXPECT_NEAR(r.gain("nominal.k_p_per_s").value, 0.8, 0.002);
  EXPECT_EQ(r.gain("cbf.k_cbf").why_not, "no lead in the log: the CBF never constrained the command");
  EXPECT_EQ(r.gain("cbf.s_min_m").why_not, "no lead in the log: the CBF never constrained the command");
  EXPECT_EQ(r.gain("ramp.up_rate_mps2").why_not,
            "the setpoint rose rate-limited in only 0 samples (needs 20): the log needs a raised setpoint");
  EXPECT_EQ(r.gain("limits.u_max_mps2").why_not,
            "the command was held at its upper limit in 0 samples (needs 20): it never saturated (commands sent "
            "-0.800..0.800 m/s^2)");
  // Only what was identified goes into the firmware config.
  const std::string json = firmware_config_json(r);
  EXPECT_NE(json.find("\"nominal\""), std::string::npos) << json;
  EXPECT_EQ(json.find("\"cbf\""), std::string::npos) << json;
  EXPECT_EQ(json.find("\"limits\""), std::string::npos) << json;
}

using sail::test::error_of;

TEST(ControllerFit, RefusesLogsWithoutWhatTheFitNeeds) {
  EXPECT_EQ(error_of([] { fit_firmware({}); }),
            "no firmware telemetry (SAIL_FW_STATE/SPEED/ACCEL, 0x6F0-0x6F2) in the log: record the bench with "
            "telemetry.can on, or use --model stock-acc");
  auto off = cruising(100, 1.0);
  for (auto& s : off) s.engaged = false;
  EXPECT_EQ(error_of([&] { fit_firmware(off); }),
            "no telemetry sample with the controls allowed and the chain's own command (WHY_ENGAGE active) among 100: "
            "the controller never drove");
  EXPECT_EQ(error_of([] { fit_firmware(cruising(10, 1.0)); }),
            "only 10 samples on the nominal branch that the limits left alone (needs 20): too short to fit k_p");
  EXPECT_EQ(error_of([] { fit_firmware(cruising(600, 0.0)); }),
            "no excitation: ramp - v varied by only 0 m/s (sd) on the nominal branch (constant speed on a constant "
            "setpoint): k_p is not identified; the log needs setpoint changes");
}

// Frames too short for their message are dropped and counted, not lost without a trace.
TEST(ControllerFit, FramesTooShortToDecodeAreCounted) {
  can::Frame f;
  f.id = 0x6F0;  // SAIL_FW_STATE
  f.len = 2;
  f.data[1] = can::toyota_checksum(f);
  FirmwareLogBuilder fw;
  fw.add(f);
  EXPECT_EQ(fw.telemetry_frames, 1u);
  EXPECT_EQ(fw.bad_checksum, 0u);
  EXPECT_EQ(fw.bad_length, 1u);
  f.id = 0xB4;  // SPEED
  f.data[1] = can::toyota_checksum(f);
  AccLogBuilder acc;
  acc.add(f);
  EXPECT_EQ(acc.bad_checksum, 0u);
  EXPECT_EQ(acc.bad_length, 1u);
  EXPECT_EQ(acc.speed_frames, 0u);
}

// Car following simulated with the traffic's own model and known gains, the command
// quantised like ACCEL_CMD and the inputs like the car's signals.
std::vector<AccSample> following(double k1, double k2, double tau, double min_gap, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  std::vector<AccSample> xs;
  double v = 10, s = 25, vl = 10;
  for (int i = 0; i < 1200; ++i) {
    const double t = 0.11 * i;
    vl = std::max(0.0, 12 + 8 * std::sin(0.05 * t) + 2 * std::sin(0.31 * t));
    const double a = k1 * (s - min_gap - tau * v) + k2 * (vl - v);
    AccSample x;
    x.t_s = t;
    x.v_mps = std::round(v * 360) / 360;  // 0.01 km/h
    x.gap_m = std::round(s);              // whole metres
    x.lead_speed_mps = x.v_mps + std::round((vl - v) / 0.025) * 0.025;
    x.accel_cmd_mps2 = std::round((a + 0.02 * n01(rng)) * 1000) / 1000;
    xs.push_back(x);
    v = std::max(0.0, v + a * 0.11);
    s += (vl - v) * 0.11;
  }
  return xs;
}

TEST(ControllerFit, RecoversTheLinearAccModelsGains) {
  const AccFitResult r = fit_stock_acc(following(0.12, 0.35, 1.4, 3.0, 1));
  EXPECT_NEAR(r.gain("k1").value, 0.12, 0.12 * 0.05);
  EXPECT_NEAR(r.gain("k2").value, 0.35, 0.35 * 0.05);
  EXPECT_NEAR(r.gain("tau_s").value, 1.4, 1.4 * 0.05);
  EXPECT_NEAR(r.gain("min_gap_m").value, 3.0, 1.0);
  EXPECT_GT(r.r2, 0.9);
  EXPECT_EQ(r.samples, 1200u);
  // The gains file reads back into the traffic's parameters.
  const vehicle_model::AccGains g = vehicle_model::parse_acc_gains(acc_gains_json(r, "a test", {}), "g.json");
  EXPECT_DOUBLE_EQ(g.k1, r.gain("k1").value);
  EXPECT_DOUBLE_EQ(g.tau_s, r.gain("tau_s").value);
  EXPECT_EQ(g.source, "a test");
}

TEST(ControllerFit, RefusesCarFollowingWithoutWhatItNeeds) {
  auto few = following(0.1, 0.4, 1.5, 2, 1);
  few.resize(10);
  EXPECT_EQ(error_of([&] { fit_stock_acc(few); }),
            "only 10 ACC_CONTROL samples with a lead and its radar track (needs 30): too short to fit the car following");
  std::vector<AccSample> steady(100, AccSample{0, 0.1, 20, 30, 20});
  for (std::size_t i = 0; i < steady.size(); ++i) steady[i].v_mps = steady[i].lead_speed_mps = 15 + 0.1 * i;
  EXPECT_EQ(error_of([&] { fit_stock_acc(steady); }),
            "no excitation: the lead gap (m) varied by only 0 (sd): k1 and min_gap_m are not identified");
  for (std::size_t i = 0; i < steady.size(); ++i) steady[i].gap_m = 20 + (i % 7);
  EXPECT_EQ(error_of([&] { fit_stock_acc(steady); }),
            "no excitation: the relative speed (m/s) varied by only 0 (sd): k2 is not identified");
}

}  // namespace
}  // namespace sail::calibration
