// Scenario files: every shipped one loads; every mistake names the file and the key.
#include <gtest/gtest.h>

#include <filesystem>

#include "sail/vehicle_model/scenario.hpp"

using namespace sail::vehicle_model;

namespace {
std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "s.json");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(VmScenario, ShippedScenariosLoad) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(scenarios_dir())) {
    if (e.path().extension() != ".json") continue;
    SCOPED_TRACE(e.path().string());
    Scenario s = load_scenario(e.path().string());
    EXPECT_EQ(s.name, e.path().stem().string());
    EXPECT_GT(s.duration_s, 0);
    ++n;
  }
  EXPECT_GE(n, 6);
  Scenario m = load_scenario(scenarios_dir() + "/i24_morning.json");
  EXPECT_EQ(m.vsl.mode, VslSpec::Mode::rule);
  EXPECT_TRUE(m.traffic.pilot);
  EXPECT_DOUBLE_EQ(m.start_speed_mps, 55 * 0.44704);
  Scenario f = load_scenario(scenarios_dir() + "/fault_acc_timeout.json");
  ASSERT_EQ(f.faults.size(), 1u);
  EXPECT_EQ(f.faults[0].message, "ACC_CONTROL");
}

TEST(VmScenario, ErrorsNameTheKey) {
  EXPECT_EQ(error_of("{"),
            "s.json: not valid JSON: [json.exception.parse_error.101] parse error at line 1, column 2: syntax error "
            "while parsing object key - unexpected end of input; expected string literal");
  EXPECT_EQ(error_of("{}"), "s.json: duration_s: missing (a number 1..86400)");
  EXPECT_EQ(error_of(R"({"duration_s": 10, "durration": 3})"),
            "s.json: durration: unknown key (known here: description, duration_s, events, faults, name, params, seed, sensors, start, traffic, vsl)");
  EXPECT_EQ(error_of(R"({"duration_s": 10, "traffic": {"vehicles": -3}})"),
            "s.json: traffic.vehicles: expected a whole number 0..500, got -3");
  EXPECT_EQ(error_of(R"({"duration_s": 10, "traffic": {"vehicles": "many"}})"),
            "s.json: traffic.vehicles: expected a whole number 0..500, got the string \"many\"");
  EXPECT_EQ(error_of(R"({"duration_s": 10, "traffic": {"head": {"kind": "sine"}}})"),
            "s.json: traffic.head.kind: expected one of constant, waves, trace, file, got \"sine\"");
  EXPECT_EQ(error_of(R"({"duration_s": 10, "vsl": {"mode": "schedule", "schedule": [{"t_s": 1, "gantry": 45, "mph": 42}]}})"),
            "s.json: vsl.schedule[0].mph: expected a multiple of 5 (30..70), got 42");
  EXPECT_EQ(error_of(R"({"duration_s": 10, "events": [{"kind": "set"}]})"), "s.json: events[0].t_s: missing (a number 0..86400)");
  EXPECT_EQ(error_of(R"({"duration_s": 10, "faults": [{"kind": "frame_drop", "start_s": 1, "end_s": 2}]})"),
            "s.json: faults[0].message: missing: a frame fault names a DBC message (e.g. ACC_CONTROL)");
  EXPECT_EQ(error_of(R"({"duration_s": 10, "faults": [{"kind": "gps_outage", "start_s": 3, "end_s": 2}]})"),
            "s.json: faults[0].end_s: must be after start_s");
  EXPECT_EQ(error_of(R"({"duration_s": 10, "start": {"mile_marker": 80}})"),
            "s.json: start.mile_marker: expected a number 53..70.5, got 80");
  EXPECT_EQ(error_of("[1, 2]"), "s.json: expected an object, got a list");
  EXPECT_THROW(load_scenario("/nonexistent.json"), ScenarioError);
}
