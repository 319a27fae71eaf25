#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "sail/firmware/firmware.hpp"
#include "sail/firmware/shell.hpp"

namespace sail::firmware {
namespace {

std::string error_of(const std::string& text) {
  try {
    FirmwareConfig::from_text(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(FwConfig, DefaultsArePaperFacts) {
  const FirmwareConfig c;
  EXPECT_DOUBLE_EQ(c.gps2vsl.threshold_mi, 0.15);
  EXPECT_DOUBLE_EQ(c.posted_speed.lookup_period_s, 5.0);
  EXPECT_DOUBLE_EQ(c.posted_speed.stale_after_s, 30.0);
  EXPECT_DOUBLE_EQ(c.chain.ramp.up_rate_mps2, 1.5);
  EXPECT_DOUBLE_EQ(c.chain.ramp.down_rate_mps2, 2.0);
  EXPECT_DOUBLE_EQ(c.chain.nominal.k_p_per_s, 0.8);
  EXPECT_DOUBLE_EQ(c.chain.cbf.k_cbf, 0.1);
  EXPECT_DOUBLE_EQ(c.chain.cbf.t_min_s, 2.0);
  EXPECT_DOUBLE_EQ(c.chain.cbf.s_min_m, 15.0);
  EXPECT_DOUBLE_EQ(c.chain.limits.u_min_mps2, -3.5);
  EXPECT_DOUBLE_EQ(c.chain.limits.u_max_mps2, 2.0);
  EXPECT_DOUBLE_EQ(c.lead.no_lead_distance_m, 252.0);
  EXPECT_DOUBLE_EQ(c.acc_period_s, 1.0 / 30.0);
  EXPECT_DOUBLE_EQ(c.control_period_s, 0.01);
  EXPECT_TRUE(c.telemetry_can);
  EXPECT_FALSE(c.chain.mux.cap_vsl_at_set_speed);
}

TEST(FwConfig, RoundTripsThroughJson) {
  FirmwareConfig c;
  c.posted_speed.stale_after_s = 12.5;
  c.gps2vsl.eastbound = false;
  c.chain.cbf.second_barrier = true;
  c.telemetry_can = false;
  c.corridor_file = "/etc/sail/corridor.json";
  const nlohmann::json j = c.to_json();
  EXPECT_EQ(j["gps2vsl"]["directions"], nlohmann::json::array({"w"}));
  const FirmwareConfig back = FirmwareConfig::from_json(j);
  EXPECT_EQ(back.to_json(), j);
  EXPECT_DOUBLE_EQ(back.posted_speed.stale_after_s, 12.5);
  EXPECT_FALSE(back.gps2vsl.eastbound);
  // A partial file keeps the defaults elsewhere.
  const FirmwareConfig partial = FirmwareConfig::from_text(R"({"ramp": {"up_rate_mps2": 1.0}})");
  EXPECT_DOUBLE_EQ(partial.chain.ramp.up_rate_mps2, 1.0);
  EXPECT_DOUBLE_EQ(partial.chain.ramp.down_rate_mps2, 2.0);
}

TEST(FwConfig, DeployedTimingKeysDefaultToTodaysPipeline) {
  const FirmwareConfig c;
  EXPECT_DOUBLE_EQ(c.gps2vsl.detection_period_s, 0.0);
  EXPECT_EQ(c.posted_speed.fetch_mode, FetchMode::on_gantry_change);
  EXPECT_DOUBLE_EQ(c.chain.ramp.output_period_s, 0.0);
  EXPECT_EQ(c.chain.nominal.u_min_mps2, -INFINITY);
  EXPECT_EQ(c.chain.nominal.u_max_mps2, INFINITY);
  EXPECT_TRUE(c.permit_braking);
  EXPECT_EQ(c.accel_cmd_alt, FirmwareConfig::AccelCmdAlt::zero);
  const nlohmann::json j = c.to_json();
  EXPECT_EQ(j["gps2vsl"]["detection_period_s"], 0.0);
  EXPECT_EQ(j["posted_speed"]["fetch_mode"], "on_gantry_change");
  EXPECT_EQ(j["ramp"]["output_period_s"], 0.0);
  EXPECT_TRUE(j["nominal"]["u_min_mps2"].is_null());  // unbounded: JSON has no infinity
  EXPECT_EQ(j["acc_control"]["accel_cmd_alt"], "zero");
  EXPECT_EQ(FirmwareConfig::from_json(j).to_json(), j);
}

TEST(FwConfig, ThePaperDeploymentConfigParsesAndSaysWhereEachValueComesFrom) {
  std::ifstream in(std::string(SAIL_SOURCE_DIR) + "/firmware/configs/paper_deployment.json");
  ASSERT_TRUE(in);
  const nlohmann::json j = nlohmann::json::parse(in);
  const FirmwareConfig c = FirmwareConfig::from_json(j);
  EXPECT_DOUBLE_EQ(c.gps2vsl.detection_period_s, 1.0);
  EXPECT_DOUBLE_EQ(c.gps2vsl.threshold_mi, 0.15);
  EXPECT_EQ(c.posted_speed.fetch_mode, FetchMode::poll);
  EXPECT_DOUBLE_EQ(c.posted_speed.lookup_period_s, 5.0);
  EXPECT_DOUBLE_EQ(c.chain.ramp.output_period_s, 0.1);
  EXPECT_DOUBLE_EQ(c.chain.ramp.up_rate_mps2, 1.5);
  EXPECT_DOUBLE_EQ(c.chain.ramp.down_rate_mps2, 2.0);
  EXPECT_DOUBLE_EQ(c.chain.nominal.u_min_mps2, -3.0);
  EXPECT_DOUBLE_EQ(c.chain.nominal.u_max_mps2, 1.5);
  EXPECT_TRUE(c.permit_braking);
  EXPECT_EQ(c.accel_cmd_alt, FirmwareConfig::AccelCmdAlt::zero);
  // Every value it sets names its source (repository and file), and every source a value.
  std::set<std::string> set_keys, sourced;
  for (const auto& [section, keys] : j.items())
    if (keys.is_object() && section != "sources")
      for (const auto& [key, value] : keys.items()) set_keys.insert(section + "." + key);
  for (const auto& [key, why] : j.at("sources").items()) {
    sourced.insert(key);
    const std::string text = why.get<std::string>();
    EXPECT_TRUE(text.find(".py") != std::string::npos || text.find(".cpp") != std::string::npos ||
                text.find("PAPER_FACTS") != std::string::npos)
        << key << ": " << text;
  }
  EXPECT_EQ(set_keys, sourced);
  Firmware fw(c);  // every stage takes it
}

TEST(FwConfig, HostileTextIsRefusedWithItsPlace) {
  EXPECT_EQ(error_of(std::string(100000, '[') + std::string(100000, ']')),
            "firmware config: line 1, column 257: nested deeper than 256 levels");
  EXPECT_EQ(error_of("{\"ramp\":\n {\"up_mps2\": 1e400}}"), "firmware config: line 2, column 14: number 1e400 is out of range");
  EXPECT_EQ(error_of("{\"ramp\": {}"), "firmware config: line 1, column 12: not valid JSON: syntax error while parsing object - "
                                       "unexpected end of input; expected '}'");
  FirmwareConfig c;
  c.corridor_file = "/dev/zero";
  try {
    load_corridor(c);
    ADD_FAILURE() << "read /dev/zero as a corridor";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "corridor: /dev/zero: is larger than 64 MiB, the most read from one file");
  }
}

TEST(FwConfig, ErrorsNameTheKey) {
  EXPECT_EQ(error_of(R"({"posted_speed": {"stale_after_s": "x"}})"),
            "firmware config: posted_speed.stale_after_s: expected a number > 0, got \"x\"");
  EXPECT_EQ(error_of(R"({"posted_speed": {"stale_after_s": 0}})"),
            "firmware config: posted_speed.stale_after_s: expected a number > 0, got 0");
  EXPECT_EQ(error_of(R"({"ramp": {"foo": 1}})"), "firmware config: ramp.foo: unknown key");
  EXPECT_EQ(error_of(R"({"rampp": {}})").rfind("firmware config: rampp: unknown key (sections: ", 0), 0u);
  EXPECT_EQ(error_of(R"({"ramp": 3})"), "firmware config: ramp: expected an object, got 3");
  EXPECT_EQ(error_of(R"({"mux": {"cap_vsl_at_set_speed": 1}})"),
            "firmware config: mux.cap_vsl_at_set_speed: expected true or false, got 1");
  EXPECT_EQ(error_of(R"({"gps2vsl": {"directions": ["w", "north"]}})"),
            "firmware config: gps2vsl.directions: expected \"w\" or \"e\", got \"north\"");
  EXPECT_EQ(error_of(R"({"engagement": {"cruise_state_engaged": 16}})"),
            "firmware config: engagement.cruise_state_engaged: expected an integer 0..15, got 16");
  EXPECT_EQ(error_of(R"({"limits": {"u_min_mps2": 1}})"),
            "firmware config: limits.u_min_mps2: expected u_min_mps2 <= 0 <= u_max_mps2");
  EXPECT_EQ(error_of(R"({"posted_speed": {"min_mph": 90}})"),
            "firmware config: posted_speed.min_mph: expected min_mph <= max_mph");
  EXPECT_EQ(error_of(R"({"shell": {"corridor_file": 5}})"),
            "firmware config: shell.corridor_file: expected a string, got 5");
  EXPECT_EQ(error_of(R"({"posted_speed": {"fetch_mode": "sometimes"}})"),
            "firmware config: posted_speed.fetch_mode: expected \"on_gantry_change\" or \"poll\", got \"sometimes\"");
  EXPECT_EQ(error_of(R"({"gps2vsl": {"detection_period_s": -1}})"),
            "firmware config: gps2vsl.detection_period_s: expected a number >= 0, got -1");
  EXPECT_EQ(error_of(R"({"nominal": {"u_max_mps2": -1}})"),
            "firmware config: nominal.u_min_mps2: expected u_min_mps2 <= 0 <= u_max_mps2");
  EXPECT_EQ(error_of(R"({"nominal": {"u_min_mps2": "low"}})"),
            "firmware config: nominal.u_min_mps2: expected a number or null, got \"low\"");
  EXPECT_EQ(error_of(R"({"acc_control": {"accel_cmd_alt": 1}})"),
            "firmware config: acc_control.accel_cmd_alt: expected \"zero\" or \"accel_cmd\", got 1");
  EXPECT_EQ(error_of(R"({"sources": {"ramp.up_rate_mps2": 3}})"),
            "firmware config: sources.ramp.up_rate_mps2: expected a string, got 3");
  EXPECT_EQ(error_of(R"({"description": 3})"), "firmware config: description: expected a string, got 3");
  EXPECT_EQ(error_of("[1]"), "firmware config: (top level): expected an object, got [1]");
  EXPECT_EQ(error_of("{").rfind("firmware config: line 1, column 2: not valid JSON: ", 0), 0u);
}

}  // namespace
}  // namespace sail::firmware
