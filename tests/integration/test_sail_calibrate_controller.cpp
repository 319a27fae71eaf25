// sail-calibrate fit-controller through the program: a bench run's firmware gains, the
// fitted config run again, the real stock-ACC drive of ../shared, and the refusals.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace sail::test {
namespace {

const std::string kBench = bin("sail-bench");
const std::string kCal = bin("sail-calibrate");

TEST(SailCalibrateController, FitsTheFirmwareOfABenchRunAndWritesItsConfig) {
  TempDir d;
  std::ofstream(d / "fw.json") << R"({"nominal": {"k_p_per_s": 1.1}, "ramp": {"up_rate_mps2": 1.2}})";
  auto r = run(kBench + " run i24_morning --duration 400 --quiet --firmware-config " + (d / "fw.json") + " --out " +
               (d / "run"));
  ASSERT_EQ(r.status, 0) << r.err;
  r = run(kCal + " fit-controller " + (d / "run") + " --out " + (d / "fitted.json"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("model: the SAIL firmware (telemetry frames in the log)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("command fit (converged)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("limits.u_max_mps2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("not identified: the command was held at its upper limit"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(slurp(d / "fitted.json"));
  EXPECT_NEAR(j["nominal"]["k_p_per_s"].get<double>(), 1.1, 0.022);
  EXPECT_NEAR(j["ramp"]["up_rate_mps2"].get<double>(), 1.2, 0.024);
  EXPECT_NEAR(j["ramp"]["down_rate_mps2"].get<double>(), 2.0, 0.04);
  EXPECT_FALSE(j.contains("limits")) << j;
  // The bench takes the fitted config.
  r = run(kBench + " run step_up --duration 30 --quiet --firmware-config " + (d / "fitted.json") + " --out " +
          (d / "again"));
  EXPECT_EQ(r.status, 0) << r.err;
}

TEST(SailCalibrateController, ForcingTheModelOrALogWithoutTheSignalsIsNamed) {
  TempDir d;
  auto r = run(kBench + " run step_up --duration 20 --quiet --out " + (d / "run"));
  ASSERT_EQ(r.status, 0) << r.err;
  // step_up has no lead (LEAD_DISTANCE 252): the stock model is refused with the counts.
  r = run(kCal + " fit-controller " + (d / "run") + " --model stock-acc");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_EQ(r.err, "sail-calibrate: only 0 ACC_CONTROL samples with a lead and its radar track (needs 30): too short "
                   "to fit the car following\n");
  EXPECT_NE(r.out.find("0 used of 601; skipped 61 not engaged"), std::string::npos) << r.out;
  std::ofstream(d / "speed.log") << "(0.000000) can0 0B4#00000000000000BC\n(0.010000) can0 0B4#00000000000000BC\n";
  r = run(kCal + " fit-controller " + (d / "speed.log"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "sail-calibrate: the log has no firmware telemetry (0x6F0-0x6F2) and no ACC_CONTROL (0x343), no DSU_CRUISE "
            "(0x365) frame with a good checksum: neither controller can be fitted\n");
  r = run(kCal + " fit-controller " + (d / "speed.log") + " --model firmware");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "sail-calibrate: no firmware telemetry (SAIL_FW_STATE/SPEED/ACCEL, 0x6F0-0x6F2) in the log: record the "
            "bench with telemetry.can on, or use --model stock-acc\n");
  r = run(kCal + " fit-controller " + (d / "speed.log") + " --model stock-acc");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-calibrate: no ACC_CONTROL (0x343) frame with a good checksum in the log\n");
  r = run(kCal + " fit-controller " + (d / "speed.log") + " --model pid");
  EXPECT_EQ(r.status, 2);
}

// The real RAV4 drive on its stock ACC: the fit and the shipped file agree.
TEST(SailCalibrateController, TheRealStockAccDriveGivesTheShippedGains) {
  const std::string log = shared("data/drives/rav4_2020_stock_acc_libpanda.csv");
  if (!std::filesystem::exists(log)) GTEST_SKIP() << "no " << log << " (../shared absent)";
  TempDir d;
  const auto r = run(kCal + " fit-controller " + log + " --out " + (d / "g.json"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("model: a stock ACC (no telemetry; ACC_CONTROL and DSU_CRUISE in the log)"), std::string::npos);
  EXPECT_NE(r.out.find("745 used of 1016; skipped 53 not engaged (cruise inactive, gas or brake), 13 no SPEED within "
                       "0.5 s, 81 no lead (DSU_CRUISE LEAD_DISTANCE 252, or none within 1 s), 124 no radar track "
                       "within 1 m of the lead distance (|lat| <= 0.5 m)"),
            std::string::npos)
      << r.out;
  const auto fitted = nlohmann::json::parse(slurp(d / "g.json"));
  const auto shipped = nlohmann::json::parse(slurp(source("calibration/params/rav4_2020_stock_acc_gains.json")));
  for (const char* k : {"k1", "k2", "tau_s", "min_gap_m"})
    EXPECT_NEAR(fitted["gains"][k].get<double>(), shipped["gains"][k].get<double>(), 1e-9) << k;
  // The counts exactly; the figures to 1e-12: their last bits follow the least-squares
  // solve's BLAS, which picks its kernels by CPU (this file's were written on another one).
  EXPECT_EQ(fitted["fit"]["samples"], shipped["fit"]["samples"]);
  EXPECT_EQ(fitted["fit"]["skipped"], shipped["fit"]["skipped"]);
  for (const char* k : {"accel_sd_mps2", "r2", "rms_mps2"})
    EXPECT_NEAR(fitted["fit"][k].get<double>(), shipped["fit"][k].get<double>(), 1e-12) << k;
  EXPECT_GT(fitted["fit"]["r2"].get<double>(), 0.6);
}

}  // namespace
}  // namespace sail::test
