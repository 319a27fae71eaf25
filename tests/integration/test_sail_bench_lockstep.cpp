// sail-bench in lockstep mode, through the program: outputs, determinism, replay, check.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <fstream>
#include <regex>

#include "cli_util.hpp"

namespace sail::test {
namespace {

const std::string kBench = bin("sail-bench");

nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(slurp(path)); }

std::string without_wall(std::string text) {
  return std::regex_replace(text, std::regex(R"("wall_s": [-0-9.e+]+)"), "\"wall_s\": 0");
}

// One short run shared by the tests below (step_down to 170 s: 70 -> 65 mph at 60 s, 65 -> 55 mph at 150 s).
class BenchRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const auto r = run(kBench + " run step_down --duration 170 --quiet --out " + (*dir_ / "a"));
    ASSERT_EQ(r.status, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static TempDir* dir_;
};
TempDir* BenchRun::dir_ = nullptr;

TEST_F(BenchRun, WritesEveryOutputWithTheDocumentedKeys) {
  for (const char* f : {"bus.log", "gps.nmea", "vsl.jsonl", "timeseries.csv", "report.json", "report.html", "run.json"})
    EXPECT_TRUE(std::filesystem::file_size(*dir_ / ("a/" + std::string(f))) > 0) << f;
  const auto j = read_json(*dir_ / "a/report.json");
  for (const char* k : {"scenario", "seed", "mode", "simulated_s", "wall_s", "events", "rise", "fall", "variability",
                        "safety", "compliance"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["scenario"], "step_down");
  EXPECT_EQ(j["mode"], "lockstep");
  EXPECT_DOUBLE_EQ(j["simulated_s"].get<double>(), 170.0);
  // Two falls, both counted.
  EXPECT_GE(j["fall"]["count"].get<int>(), 2);
  EXPECT_EQ(j["safety"]["collisions"], 0);
  // The bus carries the car's messages, ACC_CONTROL at 30 Hz and the firmware telemetry.
  const std::string bus = slurp(*dir_ / "a/bus.log");
  EXPECT_NE(bus.find(" 343#"), std::string::npos);
  EXPECT_NE(bus.find(" 6F0#"), std::string::npos);
  EXPECT_NE(bus.find(" 0B4#"), std::string::npos);
  const std::string gps = slurp(*dir_ / "a/gps.nmea");
  EXPECT_NE(gps.find(") $GPRMC,"), std::string::npos);
  EXPECT_NE(gps.find(") $GPGGA,"), std::string::npos);
}

TEST_F(BenchRun, SameSeedGivesByteIdenticalReportButWallTime) {
  const auto r = run(kBench + " run step_down --duration 170 --quiet --out " + (*dir_ / "b"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(without_wall(slurp(*dir_ / "a/report.json")), without_wall(slurp(*dir_ / "b/report.json")));
  EXPECT_EQ(slurp(*dir_ / "a/bus.log"), slurp(*dir_ / "b/bus.log"));
  EXPECT_EQ(slurp(*dir_ / "a/timeseries.csv"), slurp(*dir_ / "b/timeseries.csv"));
}

TEST_F(BenchRun, AnotherSeedGivesAnotherDrive) {
  const auto r = run(kBench + " run step_down --duration 170 --seed 99 --quiet --out " + (*dir_ / "c"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(read_json(*dir_ / "c/report.json")["seed"], 99);
  EXPECT_NE(slurp(*dir_ / "a/bus.log"), slurp(*dir_ / "c/bus.log"));
}

TEST_F(BenchRun, ReplayReproducesTheAccControlStreamExactly) {
  const auto r = run(kBench + " replay " + (*dir_ / "a"));
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("exact: the firmware reproduces the recorded ACC_CONTROL stream"), std::string::npos) << r.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex(R"(ACC_CONTROL: (\d+) recorded, (\d+) replayed, (\d+) identical)")));
  EXPECT_EQ(m[1], m[2]);
  EXPECT_EQ(m[1], m[3]);
  EXPECT_EQ(std::stoi(m[1]), 170 * 30 + 1);  // 30 Hz from t = 0 to t = 170 s, both ends
}

TEST_F(BenchRun, ReplayWithAChangedGainReportsTheDivergence) {
  std::ofstream(*dir_ / "kp.json") << R"({"nominal": {"k_p_per_s": 0.9}})";
  const auto r = run(kBench + " replay " + (*dir_ / "a") + " --firmware-config " + (*dir_ / "kp.json"));
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("first divergence: frame "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", ACCEL_CMD: recorded "), std::string::npos) << r.out;
}

TEST(SailBench, CheckPassesTheGatedScenariosAndNamesFailures) {
  const auto ok = run(kBench + " check step_up step_down");
  EXPECT_EQ(ok.status, 0) << ok.out << ok.err;
  EXPECT_NE(ok.out.find("step_up              ok"), std::string::npos) << ok.out;
  // A band the run cannot meet fails with the figure, its value and its band.
  TempDir d;
  std::ofstream(d / "bands.json") << R"({"scenarios": {"step_up": {"rise": {"count_min": 50}}}})";
  const auto bad = run(kBench + " check --bands " + (d / "bands.json") + " step_up");
  EXPECT_EQ(bad.status, 1) << bad.out << bad.err;
  EXPECT_NE(bad.out.find("step_up: rise.count = 3, band >= 50"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("band >= 50"), std::string::npos) << bad.out;
}

TEST(SailBench, BadInputsGiveClearErrors) {
  auto r = run(kBench + " run no_such_scenario --quiet");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("sail-bench: no scenario no_such_scenario"), std::string::npos) << r.err;
  TempDir d;
  std::ofstream(d / "fw.json") << R"({"ramp": {"up_rate_mps2": "fast"}})";
  r = run(kBench + " run step_up --duration 5 --quiet --out " + (d / "o") + " --firmware-config " + (d / "fw.json"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("fw.json: firmware config: ramp.up_rate_mps2"), std::string::npos) << r.err;
  r = run(kBench + " replay " + (d / "missing.log"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("missing.log"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sail::test
