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
            "s.json: line 1, column 2: not valid JSON: syntax error while parsing object key - unexpected end of input; "
            "expected string literal");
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

namespace {
std::string error_with(const std::string& text, const std::vector<ScenarioSet>& sets) {
  try {
    parse_scenario(text, "s.json", sets);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "no error";
}
constexpr const char* kLead = R"({"duration_s": 60, "start": {"speed_mps": 20},
  "traffic": {"vehicles": 0, "pilot": true, "lead": {"gap_m": 16, "gap_s": 2, "brake": {"t_s": 15, "decel_mps2": -6}}},
  "vsl": {"mode": "none"}})";
}  // namespace

TEST(VmScenario, ScriptedLeadAndCutInsAreReadInSi) {
  Scenario s = parse_scenario(kLead, "s.json");
  EXPECT_DOUBLE_EQ(s.start_speed_mps, 20.0);
  ASSERT_TRUE(s.traffic.lead);
  EXPECT_DOUBLE_EQ(s.traffic.lead->speed_mps, 20.0);  // the start speed by default
  EXPECT_DOUBLE_EQ(s.traffic.lead->gap_m, 16.0);
  EXPECT_DOUBLE_EQ(s.traffic.lead->gap_s, 2.0);
  EXPECT_TRUE(s.traffic.lead->brake);
  EXPECT_DOUBLE_EQ(s.traffic.lead->brake_t_s, 15.0);
  EXPECT_DOUBLE_EQ(s.traffic.lead->decel_mps2, -6.0);
  EXPECT_DOUBLE_EQ(s.traffic.lead->to_speed_mps, 0.0);
  Scenario c = parse_scenario(R"({"duration_s": 30, "traffic": {"vehicles": 2,
      "cut_ins": [{"t_s": 10, "gap_m": 5, "relative_speed_mps": -3}, {"t_s": 20, "gap_m": 12}]}})", "c.json");
  ASSERT_EQ(c.traffic.cut_ins.size(), 2u);
  EXPECT_DOUBLE_EQ(c.traffic.cut_ins[0].gap_m, 5.0);
  EXPECT_DOUBLE_EQ(c.traffic.cut_ins[0].relative_speed_mps, -3.0);
  EXPECT_DOUBLE_EQ(c.traffic.cut_ins[1].relative_speed_mps, 0.0);
}

TEST(VmScenario, ScriptedTrafficErrorsNameTheKey) {
  EXPECT_EQ(error_of(R"({"duration_s": 60, "traffic": {"vehicles": 0, "pilot": false, "lead": {}}})"),
            "s.json: traffic.lead: needs a vehicle ahead of the ego (pilot true or vehicles >= 1)");
  EXPECT_EQ(error_of(R"({"duration_s": 60, "traffic": {"lead": {"brake": {"t_s": 5, "decel_mps2": 3}}}})"),
            "s.json: traffic.lead.brake.decel_mps2: expected a number -12..-0.1, got 3");
  EXPECT_EQ(error_of(R"({"duration_s": 60, "traffic": {"lead": {"brake": {"t_s": 70, "decel_mps2": -3}}}})"),
            "s.json: traffic.lead.brake.t_s: expected a number 0..60, got 70");
  EXPECT_EQ(error_of(R"({"duration_s": 60, "traffic": {"lead": {"brake": {"decel_mps2": -3}}}})"),
            "s.json: traffic.lead.brake.t_s: missing (a number 0..60)");
  EXPECT_EQ(error_of(R"({"duration_s": 60, "start": {"speed_mps": 10},
      "traffic": {"lead": {"brake": {"t_s": 5, "decel_mps2": -3, "to_speed_mps": 12}}}})"),
            "s.json: traffic.lead.brake.to_speed_mps: must be below the lead's speed_mps (it brakes down to it)");
  EXPECT_EQ(error_of(R"({"duration_s": 60, "start": {"speed_mps": 10},
      "traffic": {"lead": {"brake": {"t_s": 5, "decel_mps2": -3, "jerk": 1}}}})"),
            "s.json: traffic.lead.brake.jerk: unknown key (known here: decel_mps2, t_s, to_speed_mps)");
  EXPECT_EQ(error_of(R"({"duration_s": 60, "traffic": {"cut_ins": [{"t_s": 5, "gap_m": 0.2}]}})"),
            "s.json: traffic.cut_ins[0].gap_m: expected a number 1..500, got 0.2");
  EXPECT_EQ(error_of(R"({"duration_s": 60, "traffic": {"cut_ins": [{"gap_m": 5}]}})"),
            "s.json: traffic.cut_ins[0].t_s: missing (a number 0..60)");
  EXPECT_EQ(error_of(R"({"duration_s": 60, "start": {"speed_mph": 30, "speed_mps": 10}})"),
            "s.json: start.speed_mps: give speed_mph or speed_mps, not both");
}

TEST(VmScenario, SetsApplyBeforeTheChecks) {
  Scenario s = parse_scenario(kLead, "s.json",
                              {{"traffic.lead.brake.decel_mps2", -8.0}, {"start.speed_mps", std::int64_t{35}}, {"seed", std::int64_t{9}}});
  EXPECT_DOUBLE_EQ(s.traffic.lead->decel_mps2, -8.0);
  EXPECT_DOUBLE_EQ(s.start_speed_mps, 35.0);
  EXPECT_DOUBLE_EQ(s.traffic.lead->speed_mps, 35.0);
  EXPECT_EQ(s.seed, 9u);
  // Missing objects are created; list elements are addressed with [N].
  Scenario c = parse_scenario(R"({"duration_s": 30, "traffic": {"cut_ins": [{"t_s": 10, "gap_m": 5}]}})", "c.json",
                              {{"traffic.cut_ins[0].gap_m", 25.0}, {"sensors.radar_noise_m", 0.0}});
  EXPECT_DOUBLE_EQ(c.traffic.cut_ins[0].gap_m, 25.0);
  EXPECT_DOUBLE_EQ(c.sensors.radar_noise_m, 0.0);
  // The scenario's checks judge the set values; a bad path names the set.
  EXPECT_EQ(error_with(kLead, {{"traffic.lead.brake.decel_mps2", std::string("hard")}}),
            "s.json: traffic.lead.brake.decel_mps2: expected a number -12..-0.1, got the string \"hard\"");
  EXPECT_EQ(error_with(kLead, {{"traffic.lead.brake.decle_mps2", -3.0}}),
            "s.json: traffic.lead.brake.decle_mps2: unknown key (known here: decel_mps2, t_s, to_speed_mps)");
  EXPECT_EQ(error_with(kLead, {{"traffic.cut_ins[0].gap_m", 5.0}}),
            "s.json: set traffic.cut_ins[0].gap_m: cut_ins has no element [0] (not a list)");
  EXPECT_EQ(error_with(kLead, {{"duration_s.x", 5.0}}), "s.json: set duration_s.x: \"x\" is inside a value that is not an object");
  EXPECT_EQ(error_with(kLead, {{"traffic..lead", 5.0}}), "s.json: set traffic..lead: empty key between dots");
  EXPECT_EQ(error_with(kLead, {{"vsl.schedule[x].mph", 5.0}}),
            "s.json: set vsl.schedule[x].mph: expected NAME[N] with a whole number N, got \"schedule[x]\"");
}

TEST(VmScenario, FaultKindsTakeTheirOwnKeys) {
  Scenario s = parse_scenario(R"({"duration_s": 10, "faults": [
      {"kind": "frame_duplicate", "message": "SPEED", "start_s": 1, "end_s": 2, "probability": 0.5},
      {"kind": "gps_jump", "start_s": 1, "end_s": 2, "jump_north_m": 3000},
      {"kind": "radar_ghost", "start_s": 1, "end_s": 2, "ghost_distance_m": 25, "ghost_rel_speed_mps": -1},
      {"kind": "vsl_down", "start_s": 1, "end_s": 2},
      {"kind": "vsl_slow", "start_s": 1, "end_s": 2},
      {"kind": "vsl_error", "start_s": 1, "end_s": 2},
      {"kind": "vsl_malformed", "start_s": 1, "end_s": 2}]})",
                              "s.json");
  ASSERT_EQ(s.faults.size(), 7u);
  EXPECT_EQ(s.faults[0].kind, Fault::Kind::frame_duplicate);
  EXPECT_TRUE(is_frame_fault(s.faults[0].kind));
  EXPECT_DOUBLE_EQ(s.faults[0].probability, 0.5);
  EXPECT_EQ(s.faults[1].kind, Fault::Kind::gps_jump);
  EXPECT_DOUBLE_EQ(s.faults[1].jump_north_m, 3000);
  EXPECT_DOUBLE_EQ(s.faults[1].jump_east_m, 0);
  EXPECT_EQ(s.faults[2].kind, Fault::Kind::radar_ghost);
  EXPECT_DOUBLE_EQ(s.faults[2].ghost_distance_m, 25);
  EXPECT_DOUBLE_EQ(s.faults[2].ghost_rel_speed_mps, -1);
  EXPECT_EQ(s.faults[3].kind, Fault::Kind::vsl_down);
  EXPECT_EQ(s.faults[4].kind, Fault::Kind::vsl_slow);
  EXPECT_DOUBLE_EQ(s.faults[4].delay_s, 5.0);  // past the firmware's 3 s fetch timeout
  EXPECT_EQ(s.faults[5].kind, Fault::Kind::vsl_error);
  EXPECT_EQ(s.faults[5].http_status, 500);
  EXPECT_EQ(s.faults[6].kind, Fault::Kind::vsl_malformed);
  for (std::size_t i = 3; i < 7; ++i) EXPECT_TRUE(is_vsl_fault(s.faults[i].kind)) << i;
  EXPECT_FALSE(is_vsl_fault(Fault::Kind::gps_jump));
  EXPECT_EQ(active_fault(s.faults, Fault::Kind::gps_jump, 1.5), &s.faults[1]);
  EXPECT_EQ(active_fault(s.faults, Fault::Kind::gps_jump, 2.0), nullptr);  // end_s is outside
  EXPECT_EQ(active_fault(s.faults, Fault::Kind::gps_outage, 1.5), nullptr);

  auto fault = [](const std::string& body) { return error_of(R"({"duration_s": 10, "faults": [)" + body + "]}"); };
  EXPECT_EQ(fault(R"({"kind": "vsl_flaky", "start_s": 1, "end_s": 2})"),
            "s.json: faults[0].kind: expected one of frame_drop, frame_delay, frame_corrupt, frame_duplicate, radar_outage, "
            "radar_ghost, gps_outage, gps_jump, vsl_down, vsl_slow, vsl_error, vsl_malformed, process_restart, got \"vsl_flaky\"");
  EXPECT_EQ(fault(R"({"start_s": 1, "end_s": 2})"),
            "s.json: faults[0].kind: missing (frame_drop, frame_delay, frame_corrupt, frame_duplicate, radar_outage, "
            "radar_ghost, gps_outage, gps_jump, vsl_down, vsl_slow, vsl_error, vsl_malformed, process_restart)");
  EXPECT_EQ(fault(R"({"kind": "gps_jump", "start_s": 1, "end_s": 2})"),
            "s.json: faults[0].jump_north_m: missing: a gps_jump moves the position (jump_north_m and/or jump_east_m, m, not both 0)");
  EXPECT_EQ(fault(R"({"kind": "radar_ghost", "start_s": 1, "end_s": 2})"),
            "s.json: faults[0].ghost_distance_m: missing (a number 1..200, m)");
  EXPECT_EQ(fault(R"({"kind": "radar_ghost", "start_s": 1, "end_s": 2, "ghost_distance_m": 0})"),
            "s.json: faults[0].ghost_distance_m: expected a number 1..200, got 0");
  EXPECT_EQ(fault(R"({"kind": "vsl_error", "start_s": 1, "end_s": 2, "http_status": 200})"),
            "s.json: faults[0].http_status: expected an error status (not 200 or 304), got 200");
  EXPECT_EQ(fault(R"({"kind": "vsl_error", "start_s": 1, "end_s": 2, "http_status": 700})"),
            "s.json: faults[0].http_status: expected a whole number 100..599, got 700");
  EXPECT_EQ(fault(R"({"kind": "vsl_down", "start_s": 1, "end_s": 2, "delay_s": 3})"),
            "s.json: faults[0].delay_s: only frame_delay and vsl_slow take it (this fault is vsl_down)");
  EXPECT_EQ(fault(R"({"kind": "gps_outage", "start_s": 1, "end_s": 2, "probability": 0.5})"),
            "s.json: faults[0].probability: only frame_drop, frame_corrupt and frame_duplicate take it (this fault is gps_outage)");
  EXPECT_EQ(fault(R"({"kind": "vsl_down", "start_s": 1, "end_s": 2, "http_status": 503})"),
            "s.json: faults[0].http_status: only vsl_error faults take it (this fault is vsl_down)");
  EXPECT_EQ(fault(R"({"kind": "vsl_down", "message": "SPEED", "start_s": 1, "end_s": 2})"),
            "s.json: faults[0].message: only frame faults name a message");
  EXPECT_EQ(fault(R"({"kind": "frame_duplicate", "message": "SPEED", "start_s": 1, "end_s": 2, "jump_m": 1})"),
            "s.json: faults[0].jump_m: unknown key (known here: delay_s, end_s, ghost_distance_m, ghost_rel_speed_mps, "
            "http_status, jump_east_m, jump_north_m, kind, message, probability, process, start_s)");
  EXPECT_EQ(fault(R"({"kind": "process_restart", "start_s": 1, "end_s": 2})"),
            "s.json: faults[0].process: missing (firmware or vsl: the program to kill and start again)");
  EXPECT_EQ(fault(R"({"kind": "process_restart", "process": "plant", "start_s": 1, "end_s": 2})"),
            "s.json: faults[0].process: expected one of firmware, vsl, got \"plant\"");
  EXPECT_EQ(fault(R"({"kind": "gps_outage", "process": "vsl", "start_s": 1, "end_s": 2})"),
            "s.json: faults[0].process: only process_restart faults take it (this fault is gps_outage)");
  EXPECT_EQ(parse_scenario(R"({"duration_s": 10, "faults": [{"kind": "process_restart", "process": "firmware", "start_s": 1, "end_s": 2}]})",
                           "s.json").faults[0].process, "firmware");
}
