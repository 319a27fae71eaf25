// sail-calibrate through the program: a bench drive of a car with known coefficients is
// recorded, fitted from the documented estimates, and the fitted car run again.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace sail::test {
namespace {

const std::string kBench = bin("sail-bench");
const std::string kCal = bin("sail-calibrate");

nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(slurp(path)); }

// The car of the recording: slower powertrain and brakes, a shorter dead time than the
// shipped car, and its brake path and coast threshold set (the shipped car's are at the
// model's limits).
const char* kTruth =
    " --set-param actuator_dead_time_s=0.3 --set-param powertrain_tau_s=1.0 --set-param brake_tau_s=0.6"
    " --set-param brake_activation_delay_s=0.1 --set-param coast_threshold_mps2=-0.3";
// What a highway drive pins down (it never stops, so not the low-speed gain nor the release
// delay; the PCM compensates road load, so not rolling resistance nor drag).
const char* kHighwayFit =
    " --fit actuator_dead_time_s,powertrain_tau_s,brake_tau_s,brake_activation_delay_s,coast_threshold_mps2";

#ifdef SAIL_SANITIZED
// 400 s of the drive (9 complete events, the fit 25 times slower under ASan+UBSan: 95 s in
// place of 140 s; the suite runs as one ctest test, so once): every coefficient is still pinned to its tolerance
// below; the whole 600 s (15 events) is the Release tree's.
const std::string kDriveSeconds = "400";
constexpr int kCompleteEvents = 8;
#else
const std::string kDriveSeconds = "600";
constexpr int kCompleteEvents = 10;
#endif

class CalibrateDrive : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const auto r = run(kBench + " run i24_morning --duration " + kDriveSeconds + " --quiet --out " + (*dir_ / "drive") + kTruth);
    ASSERT_EQ(r.status, 0) << r.err;
    fit_ = new RunResult(
        run(kCal + " fit " + (*dir_ / "drive") + kHighwayFit + " --folds 0 --threads 2 --out " + (*dir_ / "fitted.json")));
  }
  static void TearDownTestSuite() {
    delete fit_;
    delete dir_;
  }
  static TempDir* dir_;
  static RunResult* fit_;
};
TempDir* CalibrateDrive::dir_ = nullptr;
RunResult* CalibrateDrive::fit_ = nullptr;

TEST_F(CalibrateDrive, RecoversTheRecordedCarsCoefficients) {
  ASSERT_EQ(fit_->status, 0) << fit_->out << fit_->err;
  EXPECT_NE(fit_->out.find("converged"), std::string::npos) << fit_->out;
  const auto p = read_json(*dir_ / "fitted.json")["params"];
  // Within a few standard deviations of the bench's timing (commands applied on its 10 ms
  // step) and sensor noise, of the car that was recorded.
  EXPECT_NEAR(p["actuator_dead_time_s"]["value"].get<double>(), 0.3, 0.02);
  EXPECT_NEAR(p["powertrain_tau_s"]["value"].get<double>(), 1.0, 0.03);
  EXPECT_NEAR(p["brake_tau_s"]["value"].get<double>(), 0.6, 0.05);
  EXPECT_NEAR(p["brake_activation_delay_s"]["value"].get<double>(), 0.1, 0.04);
  EXPECT_NEAR(p["coast_threshold_mps2"]["value"].get<double>(), -0.3, 0.08);
  // What was not fitted is the starting point's (the documented estimates), source and all.
  const auto def = read_json(source("calibration/params/rav4_2020_default.json"))["params"];
  EXPECT_EQ(p["mass_kg"], def["mass_kg"]);
  EXPECT_EQ(p["low_speed_gain"]["value"], 0.0);
  EXPECT_EQ(p["powertrain_tau_s"]["source"].get<std::string>().rfind("fitted by sail-calibrate to drive: ", 0), 0u)
      << p["powertrain_tau_s"];
  EXPECT_NE(p["drag_area_m2"]["source"].get<std::string>().find(
                "not fitted to drive: the PCM compensates road load under the ACC, so an ACC drive cannot pin it down"),
            std::string::npos)
      << p["drag_area_m2"];
}

TEST_F(CalibrateDrive, TheFittedCarExplainsTheDriveAndRunsLikeIt) {
  ASSERT_EQ(fit_->status, 0) << fit_->err;
  auto rms = [](const std::string& out) {
    const std::size_t at = out.find("m/s (windows");
    const std::size_t from = out.rfind(": ", at);
    return std::stod(out.substr(from + 2, at - from - 2));
  };
  const auto before = run(kCal + " score " + (*dir_ / "drive"));
  const auto after = run(kCal + " score " + (*dir_ / "drive") + " --params " + (*dir_ / "fitted.json"));
  ASSERT_EQ(before.status, 0) << before.err;
  ASSERT_EQ(after.status, 0) << after.err;
  EXPECT_GT(rms(before.out), 0.1) << before.out;  // the estimates are not this car
  EXPECT_LT(rms(after.out), 0.03) << after.out;   // the fitted car is, to the sensor noise

  // The bench on the fitted car gives the recorded car's rise and fall times.
  const auto r = run(kBench + " run i24_morning --duration " + kDriveSeconds + " --quiet --out " + (*dir_ / "refit") +
                     " --params " + (*dir_ / "fitted.json"));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto a = read_json(*dir_ / "drive/report.json");
  const auto b = read_json(*dir_ / "refit/report.json");
  // Event by event (the same postings are ingested at the same instants; a closed loop
  // may classify an odd event differently, constrained or not, so match them by time).
  int matched = 0, complete = 0;
  for (const auto& e : a["events"]) {
    if (!e["complete"].get<bool>()) continue;
    ++complete;
    for (const auto& f : b["events"]) {
      if (f["kind"] != e["kind"] || std::fabs(f["t_s"].get<double>() - e["t_s"].get<double>()) > 0.15 ||
          !f["complete"].get<bool>())
        continue;
      ++matched;
      EXPECT_NEAR(f["duration_s"].get<double>(), e["duration_s"].get<double>(), 0.2) << e;
    }
  }
  EXPECT_GE(complete, kCompleteEvents);
  EXPECT_GE(matched, complete * 9 / 10) << "events of the recorded car found again on the fitted one";
}

TEST(SailCalibrate, ASubsetIsFittedAndBadInputsAreNamed) {
  TempDir d;
  auto r = run(kBench + " run step_down --duration 170 --quiet --out " + (d / "drive"));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string shipped = source("calibration/params/rav4_2020_default.json");
  r = run(kCal + " fit " + (d / "drive") + " --params " + shipped + " --fit powertrain_tau_s --folds 0 --out " +
          (d / "f.json"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const auto p = read_json(d / "f.json")["params"];
  const auto def = read_json(shipped)["params"];
  for (const auto& [key, entry] : def.items()) {
    if (key == "powertrain_tau_s") continue;
    EXPECT_EQ(p[key], entry) << key;
  }
  // The bench ran the shipped car.
  EXPECT_NEAR(p["powertrain_tau_s"]["value"].get<double>(), def["powertrain_tau_s"]["value"].get<double>(), 0.02);

  r = run(kCal + " fit " + (d / "drive") + " --fit mass_kg");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-calibrate: fit: cannot fit \"mass_kg\" (fittable: actuator_dead_time_s, powertrain_tau_s, "
                   "brake_tau_s, brake_activation_delay_s, coast_threshold_mps2, rolling_resistance, drag_area_m2, "
                   "standstill_release_delay_s, low_speed_gain, low_speed_gain_fade_mps)\n");
  r = run(kCal + " fit " + (d / "missing.log"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("missing.log"), std::string::npos) << r.err;
  // A window too short to move its edges hung the fit; a line the reader cannot read is
  // named and the drive refused.
  r = run(kCal + " score " + (d / "drive") + " --window 1e-20");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-calibrate: fit: the window must be at least 0.5 s and 5 sample periods (0.5 s at 0.1 s), got "
                   "1e-20 s\n");
  {
    std::string log = slurp(d / "drive/bus.log");
    log.insert(log.find('\n') + 1, "not a frame\n");
    std::ofstream(d / "damaged.log") << log;
  }
  r = run(kCal + " fit " + (d / "damaged.log") + " --folds 0");
  EXPECT_EQ(r.status, 2);
  const std::string why = (d / "damaged.log") +
                          ":2: expected '(seconds.micros) iface ID#DATA', the line must start with '(' and the timestamp, "
                          "got 'n'";
  EXPECT_EQ(r.err, "sail-calibrate: " + why + "\nsail-calibrate: " + (d / "damaged.log") +
                       ": 1 unreadable line (the first: " + why + ")\n");
  r = run(kCal + " fit-controller " + (d / "damaged.log"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-calibrate: " + why + "\nsail-calibrate: " + (d / "damaged.log") +
                       ": 1 unreadable line (the first: " + why + ")\n");
  // A drive that never engages has nothing to fit.
  std::ofstream(d / "idle.log") << "(0.000000) can0 0B4#00000000000000BC\n(0.010000) can0 0B4#00000000000000BC\n";
  r = run(kCal + " fit " + (d / "idle.log"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("idle.log: no ACC_CONTROL (0x343) frame with a good checksum"), std::string::npos) << r.err;
}

// The real RAV4 recording of ../shared has SPEED frames only, and one line a spreadsheet
// mangled: the tool names the line and refuses the log instead of fitting what is left.
TEST(SailCalibrate, TheRealSpeedOnlyRecordingIsRefusedWithTheReason) {
  const std::string log = shared("data/drives/rav4_speed_libpanda.csv");
  if (!std::filesystem::exists(log)) GTEST_SKIP() << "no " << log << " (../shared absent)";
  const auto r = run(kCal + " fit " + log);
  EXPECT_EQ(r.status, 2);
  // Its line 141 is a payload a spreadsheet turned into a number: named, and the log refused
  // before any fit (it has no ACC_CONTROL either).
  EXPECT_NE(r.err.find("rav4_speed_libpanda.csv:141: expected 'Time,Bus,MessageID,Message,MessageLength'"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("rav4_speed_libpanda.csv: 1 unreadable line (the first: "), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sail::test

namespace sail::test {
namespace {

// The real RAV4 answering its stock ACC (../shared): the whole engaged drive is fitted,
// stop-and-go included; held-out windows are explained nearly as well as the fitted ones;
// the shipped car is this fit's result.
TEST(SailCalibrate, TheRealStockAccDriveIsFittedWholeAndTheShippedCarIsItsResult) {
  const std::string log = shared("data/drives/rav4_2020_stock_acc_libpanda.csv");
  if (!std::filesystem::exists(log)) GTEST_SKIP() << "no " << log << " (../shared absent)";
  TempDir d;
#ifdef SAIL_SANITIZED
  // The same fit without its ten cross-validation refits (565 s under the sanitizers): the
  // held-out figures are the Release tree's to check, cross_validate's code CalFit's.
  const bool cross_validated = false;
  const std::string folds = " --folds 0";
#else
  const bool cross_validated = true;
  const std::string folds;
#endif
  const auto r =
      run(kCal + " fit " + log + folds + " --out " + (d / "fitted.json") + " --report " + (d / "fit.html"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  // 105.9 s engaged; residuals from the 4 s warm-up after the trim on, in 10 s windows.
  EXPECT_NE(r.out.find("1 engaged stretches, 105.9 s engaged"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fit: 10 windows of 10 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("SPEED reads 0 below 0.375 m/s"), std::string::npos) << r.out;
  if (cross_validated) {
    const std::size_t cv = r.out.find("cross-validation, 5 folds by window: in-sample ");
    ASSERT_NE(cv, std::string::npos) << r.out;
    const double in_sample = std::stod(r.out.substr(cv + 47));
    const std::size_t ho = r.out.find("held-out ", cv);
    const double held_out = std::stod(r.out.substr(ho + 9));
    EXPECT_LE(held_out, 0.15) << r.out;
    EXPECT_LE(held_out, 1.5 * in_sample) << r.out;
    EXPECT_GT(held_out, in_sample) << r.out;
  }
  // The car answers what it is asked with the brakes where the recording says it did.
  const std::size_t brk = r.out.find("ACC_BRAKING agrees on ");
  ASSERT_NE(brk, std::string::npos) << r.out;
  EXPECT_GT(std::stod(r.out.substr(brk + 22)), 85.0) << r.out;

  const auto fitted = read_json(d / "fitted.json")["params"];
  const auto shipped = read_json(source("calibration/params/rav4_2020_default.json"))["params"];
  for (const char* key : {"actuator_dead_time_s", "powertrain_tau_s", "brake_tau_s", "brake_activation_delay_s",
                          "coast_threshold_mps2", "standstill_release_delay_s", "low_speed_gain",
                          "low_speed_gain_fade_mps"}) {
    const double a = fitted[key]["value"].get<double>(), b = shipped[key]["value"].get<double>();
    EXPECT_NEAR(a, b, 1e-3 * std::max(1.0, std::fabs(b))) << key;
    EXPECT_EQ(shipped[key]["source"].get<std::string>().rfind(
                  "fitted by sail-calibrate to rav4_2020_stock_acc_libpanda.csv: ", 0),
              0u)
        << key;
  }
  EXPECT_EQ(fitted["drag_area_m2"], shipped["drag_area_m2"]);  // an ACC drive cannot pin it down
  const std::string html = slurp(d / "fit.html");
  EXPECT_NE(html.find("<h3>Window 10: "), std::string::npos);
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg"));  // nothing fetched
}

}  // namespace
}  // namespace sail::test
