// The fault matrix runner: a bad matrix is refused naming the key; an entry's expectations
// are checked against the real run (a wrong one fails with the reason); the table's rows.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "sail/bench/faults.hpp"
#include "test_support.hpp"

namespace sail::bench {
namespace {

using nlohmann::json;
using sail::test::TempDir;

// A 50 s base (the shipped matrix's, shortened) and one vsl_down entry.
json small_matrix(json expect) {
  std::ifstream in(sail::test::source("bench/faults/matrix.json"));
  json base = json::parse(in)["base"];
  base["duration_s"] = 50;
  return {{"format", "sail.fault_matrix/1"},
          {"settle_s", 10},
          {"base", base},
          {"entries", json::array({{{"name", "down"},
                                    {"faults", json::parse(R"([{"kind": "vsl_down", "start_s": 10, "end_s": 30}])")},
                                    {"expected", "falls back to the set speed"},
                                    {"expect", expect}}})}};
}

std::string write(const TempDir& d, const json& m) {
  std::ofstream(d.path / "m.json") << m.dump();
  return d / "m.json";
}

TEST(BenchFaults, ChecksTheEntryAgainstTheRun) {
  TempDir d;
  const auto ok = run_fault_matrix(write(d, small_matrix(json::parse(R"({
      "states": ["active vsl_stale fetch_failures"], "log": ["VSL fetch failing: connection refused"],
      "final_state": "active vsl fresh"})"))),
                                   d.path / "out");
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_TRUE(ok[0].failures.empty()) << ok[0].failures.front();
  EXPECT_EQ(ok[0].faults, "vsl_down");
  EXPECT_NE(ok[0].observed.find("states: active vsl_stale fetch_failures -> active vsl fresh"), std::string::npos)
      << ok[0].observed;
  EXPECT_NE(ok[0].observed.find("collisions 0"), std::string::npos);
  EXPECT_NE(sail::test::slurp(d.path / "out/down/firmware.log").find("VSL fetch failing: connection refused"),
            std::string::npos);
  EXPECT_NE(fault_table_markdown(ok).find("| down (vsl_down) | falls back to the set speed. Enters: active vsl_stale "
                                          "fetch_failures. Ends: active vsl fresh. | states: "),
            std::string::npos)
      << fault_table_markdown(ok);

  // Wrong expectations fail, each with its reason.
  const auto bad = run_fault_matrix(write(d, small_matrix(json::parse(R"({
      "only_states": ["active vsl fresh"], "log": ["GPS lost"], "cruise_log": ["cruise: faulted"],
      "counters_min": {"vsl_http_errors": 1}, "final_state": "active outside_corridor idle"})"))),
                                    d.path / "out");
  ASSERT_EQ(bad.size(), 1u);
  const std::vector<std::string> want = {
      "unexpected state \"active vsl_stale fetch_failures\" in 10..40 s",
      "final state \"active vsl fresh\", expected \"active outside_corridor idle\"",
      "no firmware line \"GPS lost\" in the window",
      "no cruise line \"cruise: faulted\" in the window",
      "counter vsl_http_errors = 0 < 1"};
  EXPECT_EQ(bad[0].failures, want);
  EXPECT_NE(fault_table_markdown(bad).find("| FAIL: unexpected state"), std::string::npos);
}

TEST(BenchFaults, ABadMatrixIsRefusedNamingTheKey) {
  TempDir d;
  auto error = [&](const json& m) {
    return sail::test::error_of([&] { run_fault_matrix(write(d, m), d.path / "out"); });
  };
  const std::string src = d / "m.json";
  json m = small_matrix(json::object());
  m["format"] = "sail.faults/0";
  EXPECT_EQ(error(m), src + ": format: expected \"sail.fault_matrix/1\"");
  m = small_matrix(json::object());
  m["entries"][0]["expect"] = json::parse(R"({"state": []})");
  EXPECT_EQ(error(m), src + ": entries[0].expect.state: unknown key (known here: states, only_states, final_state, log, "
                            "cruise_log, counters_min, cbf)");
  m = small_matrix(json::object());
  m["entries"][0].erase("expected");
  EXPECT_EQ(error(m), src + ": entries[0].expected: missing (the expected behaviour in words)");
  m = small_matrix(json::object());
  m["entries"].push_back(m["entries"][0]);
  EXPECT_EQ(error(m), src + ": entries[1].name: repeated: down");
  m = small_matrix(json::object());
  m["base"]["faults"] = json::array();
  EXPECT_EQ(error(m), src + ": base.faults: the base has no faults: each entry gives its own");
  m = small_matrix(json::object());
  EXPECT_EQ(sail::test::error_of([&] { run_fault_matrix(write(d, m), d.path / "out", {"up"}); }), src + ": no entry named up");
  // A bad fault is the scenario parser's error, naming the variant's file and key.
  m = small_matrix(json::object());
  m["entries"][0]["faults"][0]["delay_s"] = 1;
  std::string scenario_error = "(no error)";
  try {
    run_fault_matrix(write(d, m), d.path / "out");
  } catch (const std::exception& e) {
    scenario_error = e.what();
  }
  EXPECT_EQ(scenario_error, (d.path / "out/down/scenario.json").string() +
                                ": faults[0].delay_s: only frame_delay and vsl_slow take it (this fault is vsl_down)");
}

}  // namespace
}  // namespace sail::bench
