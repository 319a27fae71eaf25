// sail-bench report DIR: the report rebuilt from a bus log alone agrees with the lockstep
// run that recorded it (events by kind, time, end and constraint; the statistics), and
// says plainly what it cannot know without the plant's log.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace sail::test;
using nlohmann::json;

namespace {

bool have_bench() { return fs::exists(bin("sail-bench")); }

json read_json_file(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// A lockstep run of `scenario` in dir/lockstep, and a folder dir/rebuilt holding only its
// bus.log (plus `extra` files copied along).
void lockstep_then_copy(const TempDir& d, const std::string& scenario) {
  const auto r = run(bin("sail-bench") + " run " + scenario + " --quiet --out " + (d / "lockstep"));
  ASSERT_EQ(r.status, 0) << r.err;
  fs::create_directories(d.path / "rebuilt");
  fs::copy_file(d.path / "lockstep" / "bus.log", d.path / "rebuilt" / "bus.log");
}

void expect_same_events(const json& lockstep, const json& rebuilt) {
  ASSERT_EQ(lockstep["events"].size(), rebuilt["events"].size());
  for (std::size_t i = 0; i < lockstep["events"].size(); ++i) {
    const json& a = lockstep["events"][i];
    const json& b = rebuilt["events"][i];
    SCOPED_TRACE("event " + std::to_string(i) + " at " + a["t_s"].dump());
    EXPECT_EQ(a["kind"], b["kind"]);
    EXPECT_NEAR(a["t_s"].get<double>(), b["t_s"].get<double>(), 0.1 + 1e-9);
    EXPECT_EQ(a["end"], b["end"]);
    EXPECT_EQ(a["constrained"], b["constrained"]);
    EXPECT_EQ(a["gantry"], b["gantry"]);
    EXPECT_NEAR(a["from_mps"].get<double>(), b["from_mps"].get<double>(), 0.01);  // 0.01 m/s on the bus
    EXPECT_NEAR(a["to_mps"].get<double>(), b["to_mps"].get<double>(), 0.01);
    // One 100 ms sample apart at most (1e-9: the decimal figures' rounding).
    if (a["duration_s"].is_number()) EXPECT_NEAR(a["duration_s"].get<double>(), b["duration_s"].get<double>(), 0.1 + 1e-9);
    else EXPECT_TRUE(b["duration_s"].is_null());
  }
}

}  // namespace

TEST(BenchReport, StepUpRebuiltFromTheBusLogHasTheLockstepEvents) {
  if (!have_bench()) GTEST_SKIP() << "sail-bench is not built";
  TempDir d;
  lockstep_then_copy(d, "step_up");
  const auto r = run(bin("sail-bench") + " report " + (d / "rebuilt"));
  ASSERT_EQ(r.status, 0) << r.err;
  const json a = read_json_file(d.path / "lockstep" / "report.json");
  const json b = read_json_file(d.path / "rebuilt" / "report.json");
  expect_same_events(a, b);
  EXPECT_EQ(a["rise"]["count"], b["rise"]["count"]);
  EXPECT_EQ(a["fall"]["count"], b["fall"]["count"]);
  EXPECT_EQ(b["rise"]["count"], 3);  // 5, 10 and 15 mph up (step_up.json)
  // What the bus cannot say, and what the folder's name says.
  EXPECT_EQ(b["scenario"], "rebuilt");
  EXPECT_EQ(b["mode"], "log");
  EXPECT_EQ(b["seed"], 0);
  EXPECT_NE(r.err.find("no plant log"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("rebuilt from " + (d / "rebuilt") + "/bus.log: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" 0 bad checksum"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(d.path / "rebuilt" / "timeseries.csv"));
  EXPECT_TRUE(fs::exists(d.path / "rebuilt" / "report.html"));
  // The lockstep's own folder rebuilt keeps the scenario, seed and mode of its report.json.
  const auto again = run(bin("sail-bench") + " report --quiet " + (d / "lockstep"));
  ASSERT_EQ(again.status, 0) << again.err;
  const json c = read_json_file(d.path / "lockstep" / "report.json");
  EXPECT_EQ(c["scenario"], "step_up");
  EXPECT_EQ(c["mode"], "lockstep");
  EXPECT_EQ(c["seed"], 1);
  expect_same_events(a, c);
}

TEST(BenchReport, I24MorningRebuiltFromTheBusLogHasTheLockstepEvents) {
  if (!have_bench()) GTEST_SKIP() << "sail-bench is not built";
  TempDir d;
  lockstep_then_copy(d, "i24_morning");
  const auto r = run(bin("sail-bench") + " report --quiet --scenario i24_morning --seed 1 --mode lockstep " + (d / "rebuilt"));
  ASSERT_EQ(r.status, 0) << r.err;
  const json a = read_json_file(d.path / "lockstep" / "report.json");
  const json b = read_json_file(d.path / "rebuilt" / "report.json");
  expect_same_events(a, b);  // 36 events, constrained ones (CBF) included
  EXPECT_GE(a["events"].size(), 20u);
  EXPECT_EQ(a["rise"]["count"], b["rise"]["count"]);
  EXPECT_EQ(a["fall"]["count"], b["fall"]["count"]);
  EXPECT_EQ(b["scenario"], "i24_morning");
  EXPECT_NEAR(a["safety"]["cbf_active_fraction"].get<double>(), b["safety"]["cbf_active_fraction"].get<double>(), 0.002);
  EXPECT_NEAR(a["compliance"].get<double>(), b["compliance"].get<double>(), 0.005);
  // Without the plant's log the gaps and the pilot are unknown: null, not a made-up figure.
  EXPECT_TRUE(a["safety"]["min_gap_m"].is_number());
  EXPECT_TRUE(b["safety"]["min_gap_m"].is_null());
  EXPECT_TRUE(b["safety"]["min_time_gap_s"].is_null());
  ASSERT_EQ(b["variability"].size(), 3u);
  for (const auto& row : b["variability"]) EXPECT_TRUE(row["pilot_mean_mps"].is_null()) << row.dump();
}

TEST(BenchReport, BadInputsNameTheFileAndTheProblem) {
  if (!have_bench()) GTEST_SKIP() << "sail-bench is not built";
  TempDir d;
  fs::create_directories(d.path / "empty");
  auto r = run(bin("sail-bench") + " report " + (d / "empty"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-bench: no " + (d / "empty") + "/bus.log\n");

  // A bus log without the car's SPEED is not a log of this car.
  fs::create_directories(d.path / "other");
  std::ofstream(d.path / "other" / "bus.log") << "(1637062200.000000) can0 123#0011\n(1637062200.100000) can0 123#0012\n";
  r = run(bin("sail-bench") + " report " + (d / "other"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-bench: " + (d / "other") + "/bus.log: no SPEED frame (0xB4) in 2 frames: not a log of the car's bus\n");

  // A plant log that is not one.
  lockstep_then_copy(d, "step_up");
  std::ofstream(d.path / "rebuilt" / "plant.csv") << "t,v\n0.1,3\n";
  r = run(bin("sail-bench") + " report " + (d / "rebuilt"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("sail-bench: " + (d / "rebuilt") + "/plant.csv:1: not a sail-plant --log header"), std::string::npos)
      << r.err;
  // --plant-log none ignores it.
  r = run(bin("sail-bench") + " report --quiet --plant-log none " + (d / "rebuilt"));
  EXPECT_EQ(r.status, 0) << r.err;
}

// A line of bus.log the reader cannot read is named, and the report refused rather than
// built from a log with holes.
TEST(BenchReport, AnUnreadableBusLogLineIsNamedAndRefused) {
  if (!have_bench()) GTEST_SKIP() << "sail-bench is not built";
  TempDir d;
  fs::create_directories(d.path / "run");
  std::ofstream(d.path / "run" / "bus.log") << "(1637062200.000000) can0 0B4#0000000000000000\n"
                                               "garbage\n"
                                               "(1637062200.100000) can0 0B4#0000000000000000\n";
  const auto r = run(bin("sail-bench") + " report " + (d / "run"));
  EXPECT_EQ(r.status, 2);
  const std::string bus = d / "run/bus.log";
  const std::string why =
      bus + ":2: expected '(seconds.micros) iface ID#DATA', the line must start with '(' and the timestamp, got 'g'";
  EXPECT_EQ(r.err, "sail-bench: " + why + "\nsail-bench: " + bus + ": 1 unreadable line (the first: " + why + ")\n");
  EXPECT_FALSE(fs::exists(d.path / "run" / "report.json"));
}

// Without the plant's log the bus shows no collision and no lead gap: safety bands cannot
// be judged, and say so (collisions 0 and a null gap passed them before).
TEST(BenchReport, SafetyBandsCannotBeJudgedWithoutThePlantLog) {
  if (!have_bench()) GTEST_SKIP() << "sail-bench is not built";
  TempDir d;
  const auto l = run(bin("sail-bench") + " run lead_brake --duration 40 --quiet --out " + (d / "lockstep"));
  ASSERT_EQ(l.status, 0) << l.err;
  fs::create_directories(d.path / "rebuilt");
  fs::copy_file(d.path / "lockstep" / "bus.log", d.path / "rebuilt" / "bus.log");
  const auto r = run(bin("sail-bench") + " report --quiet --scenario lead_brake " + (d / "rebuilt") + " --bands " +
                     source("bench/bands.json"));
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("lead_brake           FAIL  (mode log, "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("    lead_brake: cannot judge safety.collisions: no plant log, and the bus shows neither a "
                       "collision nor the lead gap, band <= 0\n"
                       "    lead_brake: cannot judge safety.min_time_gap_s: no plant log, and the bus shows neither a "
                       "collision nor the lead gap, band > 1\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("lead_brake           FAIL  (mode log, rise 0, fall 0, collisions -, min time gap - s)"),
            std::string::npos)
      << r.out;
  // Whether the car collided cannot be known from the bus: null, like the gaps, not 0.
  const auto j = nlohmann::json::parse(slurp(d / "rebuilt/report.json"));
  EXPECT_TRUE(j["safety"]["collisions"].is_null()) << j["safety"];
  EXPECT_TRUE(j["safety"]["min_gap_m"].is_null()) << j["safety"];
  EXPECT_NE(slurp(d / "rebuilt/report.html").find("<td>collisions</td><td>&#8211; (no plant log)</td>"), std::string::npos);
  // The lockstep folder's own report (the plant's state) counts them.
  EXPECT_EQ(nlohmann::json::parse(slurp(d / "lockstep/report.json"))["safety"]["collisions"], 0);
}

TEST(BenchReport, PlantLogFillsPilotSpeedAndLeadGap) {
  if (!have_bench() || !fs::exists(bin("sail-plant"))) GTEST_SKIP() << "sail-bench or sail-plant is not built";
  // The plant alone (no controller: the car cruises on its own set speed) with a lead and
  // a pilot: its own recording and its state log make a folder report can read.
  TempDir d;
  fs::create_directories(d.path / "run");
  const auto p = run(bin("sail-plant") + " --scenario " + source("vehicle_model/scenarios/i24_morning.json") +
                     " --duration 30 --record " + (d / "run/bus.log") + " --log " + (d / "run/plant.csv"));
  ASSERT_EQ(p.status, 0) << p.err;
  const auto r = run(bin("sail-bench") + " report --quiet " + (d / "run"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err.find("no plant log"), std::string::npos) << r.err;
  std::ifstream csv(d.path / "run" / "timeseries.csv");
  std::string header, line;
  std::getline(csv, header);
  int rows = 0, with_gap = 0, with_pilot = 0;
  const auto col = [&](const std::string& name) {
    int i = 0;
    std::size_t start = 0;
    while (true) {
      const auto comma = header.find(',', start);
      if (header.substr(start, comma - start) == name) return i;
      if (comma == std::string::npos) return -1;
      start = comma + 1;
      ++i;
    }
  };
  const int gap = col("lead_gap_m"), pilot = col("pilot_v");
  ASSERT_GE(gap, 0) << header;
  ASSERT_GE(pilot, 0) << header;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::size_t start = 0;
    while (true) {
      const auto comma = line.find(',', start);
      f.push_back(line.substr(start, comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    ++rows;
    with_gap += !f[static_cast<std::size_t>(gap)].empty();
    with_pilot += !f[static_cast<std::size_t>(pilot)].empty();
  }
  // 30 s at 10 Hz from the first frame (0.37 ms in): the 300th sample would come after the
  // log's last frame.
  EXPECT_EQ(rows, 299);
  EXPECT_GT(with_gap, 250);
  EXPECT_GT(with_pilot, 250);
  const json b = read_json_file(d.path / "run" / "report.json");
  EXPECT_TRUE(b["safety"]["min_gap_m"].is_number()) << b["safety"].dump();
}

TEST(BenchReport, ALibpandaLogFromTheCarReadsLikeTheCandumpLog) {
  if (!have_bench() || !fs::exists(bin("sail-can"))) GTEST_SKIP() << "sail-bench or sail-can is not built";
  // The real car's logger writes libpanda CSV: the same drive in that format, named
  // bus.log, gives the same events (the format is read from the content).
  TempDir d;
  lockstep_then_copy(d, "step_up");
  fs::create_directories(d.path / "panda");
  const auto c = run(bin("sail-can") + " convert " + (d / "rebuilt/bus.log") + " " + (d / "panda/drive.csv"));
  ASSERT_EQ(c.status, 0) << c.err;
  fs::rename(d.path / "panda" / "drive.csv", d.path / "panda" / "bus.log");
  const auto r = run(bin("sail-bench") + " report --quiet " + (d / "panda"));
  ASSERT_EQ(r.status, 0) << r.err;
  expect_same_events(read_json_file(d.path / "lockstep" / "report.json"), read_json_file(d.path / "panda" / "report.json"));
}

namespace {

// Every number of `a` equal in `b` (same keys, same lengths), but the paths in `skip`.
void expect_same_numbers(const json& a, const json& b, const std::string& path, const std::vector<std::string>& skip) {
  if (std::find(skip.begin(), skip.end(), path) != skip.end()) return;
  if (a.is_object()) {
    ASSERT_TRUE(b.is_object()) << path;
    EXPECT_EQ(a.size(), b.size()) << path;
    for (const auto& [key, value] : a.items()) {
      ASSERT_TRUE(b.contains(key)) << path << "." << key;
      expect_same_numbers(value, b[key], path.empty() ? key : path + "." + key, skip);
    }
  } else if (a.is_array()) {
    ASSERT_TRUE(b.is_array()) << path;
    ASSERT_EQ(a.size(), b.size()) << path;
    for (std::size_t i = 0; i < a.size(); ++i) expect_same_numbers(a[i], b[i], path + "[" + std::to_string(i) + "]", skip);
  } else {
    EXPECT_EQ(a, b) << path;  // the report's figures are rounded decimals: equal text, equal value
  }
}

}  // namespace

// A lockstep folder holds plant.csv (the plant's state at full precision) and run.json's
// "analysis" (postings, hazards, the firmware's threshold and CBF gap): `report DIR`
// rebuilds every figure the run wrote, the variability and the gaps included.
TEST(BenchReport, ALockstepFolderRebuildsEveryFigureItsRunWrote) {
  if (!have_bench()) GTEST_SKIP() << "sail-bench is not built";
  TempDir d;
  for (const std::string scenario : {"safety_cut_in", "step_up"}) {
    SCOPED_TRACE(scenario);
    const fs::path dir = d.path / scenario;
    const auto l = run(bin("sail-bench") + " run " + scenario + " --quiet --out " + dir.string());
    ASSERT_EQ(l.status, 0) << l.err;
    ASSERT_TRUE(fs::exists(dir / "plant.csv"));
    EXPECT_EQ(slurp(dir / "plant.csv").rfind("t_s,mile_marker,s_m,v_mps,", 0), 0u);
    const json ran = read_json_file(dir / "report.json");
    const auto r = run(bin("sail-bench") + " report --quiet " + dir.string());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.err, "");
    const json rebuilt = read_json_file(dir / "report.json");
    expect_same_numbers(ran, rebuilt, "", {});  // wall_s too: report keeps the run's
    if (scenario == "safety_cut_in") {
      ASSERT_EQ(ran["variability"].size(), 3u);
      EXPECT_TRUE(ran["variability"][0]["pilot_mean_mps"].is_number()) << ran["variability"];
      EXPECT_TRUE(ran["safety"]["min_gap_m"].is_number()) << ran["safety"];
      EXPECT_TRUE(ran["safety"].contains("hazard")) << ran["safety"];
    }
  }
}

// A folder whose report.json has figures the rebuild cannot produce (its plant.csv gone):
// report names them, keeps the old files and exits 1; --force rebuilds without them.
TEST(BenchReport, RefusesToLoseFiguresTheFolderHadUnlessForced) {
  if (!have_bench()) GTEST_SKIP() << "sail-bench is not built";
  TempDir d;
  const fs::path dir = d.path / "run";
  ASSERT_EQ(run(bin("sail-bench") + " run safety_cut_in --quiet --out " + dir.string()).status, 0);
  fs::remove(dir / "plant.csv");
  const std::string before = slurp(dir / "report.json"), html = slurp(dir / "report.html");
  const auto r = run(bin("sail-bench") + " report --quiet " + dir.string());
  EXPECT_EQ(r.status, 1);
  const std::string report = (dir / "report.json").string();
  EXPECT_EQ(r.err, "sail-bench: " + report +
                       " has 20 figure(s) the rebuild from the logs cannot produce (no plant log: " +
                       (dir / "plant.csv").string() +
                       "): safety.collisions, safety.hazard.avoid_min_gap_m, safety.hazard.gap_m, "
                       "safety.hazard.lead_v_mps, safety.hazard.t_s, safety.hazard.v_mps and 14 more; kept "
                       "report.json, report.html and timeseries.csv as they were (--force rebuilds them without "
                       "those figures)\n");
  EXPECT_EQ(slurp(dir / "report.json"), before);
  EXPECT_EQ(slurp(dir / "report.html"), html);
  const auto f = run(bin("sail-bench") + " report --quiet --force " + dir.string());
  EXPECT_EQ(f.status, 0) << f.err;
  EXPECT_EQ(f.err.rfind("sail-bench: --force: 20 figure(s) of the old " + report + " dropped: safety.collisions, ", 0), 0u)
      << f.err;
  EXPECT_TRUE(read_json_file(dir / "report.json")["safety"]["min_gap_m"].is_null());
}
