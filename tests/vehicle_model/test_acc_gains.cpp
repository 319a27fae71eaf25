// ACC driver gains files (sail.acc_gains/1) and the scenario key that loads them,
// traffic.acc_gains_file: the traffic's ACC drivers run with the file's gains; every
// mistake names the file and the key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "sail/vehicle_model/acc_gains.hpp"
#include "sail/vehicle_model/plant.hpp"
#include "sail/vehicle_model/route.hpp"
#include "sail/vehicle_model/scenario.hpp"

using namespace sail::vehicle_model;
namespace fs = std::filesystem;

namespace {

std::string parse_error(const std::string& text) {
  try {
    parse_acc_gains(text, "g.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

struct Dir {
  fs::path p = fs::temp_directory_path() / ("sail_acc_gains_" + std::to_string(::getpid()));
  Dir() { fs::create_directories(p); }
  ~Dir() { fs::remove_all(p); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(p / name) << text; }
};

const char* kScenario = R"({"duration_s": 5, "start": {"speed_mph": 50},
  "traffic": {"model": "gunter", "vehicles": 3, "driver_variation": 0, "acc_gains_file": "%s"},
  "vsl": {"mode": "none"}})";

std::string scenario_with(const std::string& file) {
  char b[512];
  std::snprintf(b, sizeof b, kScenario, file.c_str());
  return b;
}

}  // namespace

TEST(VmAccGains, ParsesTheGainsAndNamesEveryMistake) {
  const AccGains g = parse_acc_gains(
      R"({"format": "sail.acc_gains/1", "model": "gunter_linear", "gains": {"k1": 0.05, "k2": 0.3, "tau_s": 1.2,
          "min_gap_m": 4}, "stddev": {"k1": 0.01}, "fit": {"samples": 10}, "source": "a drive"})",
      "g.json");
  EXPECT_DOUBLE_EQ(g.k1, 0.05);
  EXPECT_DOUBLE_EQ(g.k2, 0.3);
  EXPECT_DOUBLE_EQ(g.tau_s, 1.2);
  EXPECT_DOUBLE_EQ(g.min_gap_m, 4);
  EXPECT_EQ(g.source, "a drive");
  EXPECT_DOUBLE_EQ(parse_acc_gains(R"({"gains": {"k1": 0.05, "k2": 0.3, "tau_s": 1.2}})", "g.json").min_gap_m, 2.0);
  EXPECT_EQ(parse_error(R"({"gains": {"k1": 0.05, "k2": 0.3}})"), "g.json: gains.tau_s: missing");
  EXPECT_EQ(parse_error(R"({"gains": {"k1": -0.05, "k2": 0.3, "tau_s": 1}})"),
            "g.json: gains.k1: expected a number 0..5, got -0.05");
  EXPECT_EQ(parse_error(R"({"gains": {"k1": 0.05, "k2": 0.3, "tau_s": 1, "k3": 1}})"),
            "g.json: gains.k3: unknown key (expected k1, k2, tau_s, min_gap_m)");
  EXPECT_EQ(parse_error(R"({"model": "idm", "gains": {}})"),
            "g.json: model: expected \"gunter_linear\" (the traffic's ACC driver model), got \"idm\"");
  EXPECT_EQ(parse_error(R"({"gain": {}})"),
            "g.json: gain: unknown key (expected format, model, form, gains, stddev, fit, source, description)");
}

TEST(VmAccGains, AScenarioRunsItsAccDriversWithTheFilesGains) {
  Dir d;
  d.write("gains.json", R"({"gains": {"k1": 0.07, "k2": 0.22, "tau_s": 1.8, "min_gap_m": 3.5}})");
  d.write("s.json", scenario_with("gains.json"));
  Scenario sc = load_scenario((d.p / "s.json").string());
  EXPECT_EQ(sc.traffic.acc_gains_file, "gains.json");
  Plant plant(sc, params_for(sc), default_route());
  ASSERT_NE(plant.traffic(), nullptr);
  int followers = 0;
  for (const Vehicle& v : plant.traffic()->vehicles()) {
    if (v.role != VehicleRole::follower) continue;
    ++followers;
    EXPECT_EQ(v.driver.model, FollowerModel::gunter_linear);
    EXPECT_DOUBLE_EQ(v.driver.linear.k1, 0.07);
    EXPECT_DOUBLE_EQ(v.driver.linear.k2, 0.22);
    EXPECT_DOUBLE_EQ(v.driver.linear.tau_s, 1.8);
    EXPECT_DOUBLE_EQ(v.driver.linear.min_gap_m, 3.5);
  }
  EXPECT_GT(followers, 0);
}

TEST(VmAccGains, TheShippedFittedFileLoadsFromTheRepository) {
  Dir d;
  d.write("s.json", scenario_with("calibration/params/rav4_2020_stock_acc_gains.json"));
  Scenario sc = load_scenario((d.p / "s.json").string());
  const AccGains g = acc_gains_for(sc);
  EXPECT_GT(g.k1, 0);
  EXPECT_NE(g.source.find("rav4_2020_stock_acc_libpanda.csv"), std::string::npos) << g.source;
}

TEST(VmAccGains, ABadGainsFileOrKeyIsNamed) {
  Dir d;
  d.write("s.json", scenario_with("nope.json"));
  Scenario sc = load_scenario((d.p / "s.json").string());
  try {
    acc_gains_for(sc);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind((d.p / "s.json").string() + ": traffic.acc_gains_file: no file nope.json (looked at ", 0), 0u)
        << e.what();
  }
  d.write("bad.json", R"({"gains": {"k1": 0.1}})");
  d.write("s2.json", scenario_with("bad.json"));
  sc = load_scenario((d.p / "s2.json").string());
  try {
    acc_gains_for(sc);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), (d.p / "s2.json").string() + ": traffic.acc_gains_file: " +
                                         (d.p / "bad.json").string() + ": gains.k2: missing");
  }
  try {
    parse_scenario(R"({"duration_s": 5, "traffic": {"acc_gains_file": "g.json"}})", "s.json");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              "s.json: traffic.acc_gains_file: needs \"model\": \"gunter\" (the gains are the linear ACC model's), got "
              "\"idm\"");
  }
}
