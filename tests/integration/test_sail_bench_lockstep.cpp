// sail-bench in lockstep mode, through the program: outputs, determinism, replay, check.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <algorithm>
#include <fstream>
#include <functional>
#include <sstream>
#include <vector>
#include <cstdio>

#include "test_support.hpp"

namespace sail::test {
namespace {

namespace fs = std::filesystem;

const std::string kBench = bin("sail-bench");

nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(slurp(path)); }

// report.json with the wall_s figure blanked (std::regex trips GCC 12's
// maybe-uninitialized warning under the sanitizers, so plain string work).
std::string without_wall(std::string text) {
  const std::string key = "\"wall_s\": ";
  const std::size_t at = text.find(key);
  if (at == std::string::npos) return text;
  const std::size_t from = at + key.size();
  const std::size_t to = text.find_first_of(",\n}", from);
  std::string out = text.substr(0, from);
  out += '0';
  out.append(text, to == std::string::npos ? text.size() : to);
  return out;
}

// The sweep.csv text without its last two columns (wall_s and error).
std::string figures_only(const std::string& csv) {
  std::string out;
  std::size_t start = 0;
  while (start < csv.size()) {
    std::size_t end = csv.find('\n', start);
    if (end == std::string::npos) end = csv.size();
    const std::string line = csv.substr(start, end - start);
    const std::size_t last = line.rfind(',');
    const std::size_t second = last == std::string::npos || last == 0 ? std::string::npos : line.rfind(',', last - 1);
    out += line.substr(0, second);
    out += '\n';
    start = end + 1;
  }
  return out;
}

// One short run shared by the tests below (step_down to 170 s: 70 -> 65 mph at 60 s, 65 -> 55 mph from gantry 68 on).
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
  const std::size_t at = r.out.find("ACC_CONTROL: ");
  ASSERT_NE(at, std::string::npos) << r.out;
  unsigned recorded = 0, replayed = 0, identical = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str() + at, "ACC_CONTROL: %u recorded, %u replayed, %u identical", &recorded, &replayed,
                        &identical),
            3)
      << r.out;
  EXPECT_EQ(recorded, replayed);
  EXPECT_EQ(recorded, identical);
  EXPECT_EQ(recorded, 170u * 30u + 1u);  // 30 Hz from t = 0 to t = 170 s, both ends
}

// A real-time recording's ACC_CONTROL stream, made from the lockstep one: every frame 2 ms
// late, one ACCEL_CMD a bit (0.001 m/s^2) off, one CHECKSUM byte changed. The exact replay
// (the defaults) fails on the timing; --time-tolerance passes the timing and then fails on
// the value; --value-tolerance passes it; the checksum is never a signal error.
TEST_F(BenchRun, ReplayTolerancesForARealTimeRecording) {
  const fs::path rt = fs::path(*dir_ / "rt");
  fs::create_directories(rt);
  for (const char* f : {"gps.nmea", "vsl.jsonl", "run.json"}) fs::copy_file(fs::path(*dir_ / "a") / f, rt / f);
  std::istringstream in(slurp(*dir_ / "a/bus.log"));
  std::string out, line;
  std::size_t acc = 0;
  while (std::getline(in, line)) {
    const std::size_t id = line.find(" can0 343#");
    if (id != std::string::npos) {
      long long sec = 0, usec = 0;
      ASSERT_EQ(std::sscanf(line.c_str(), "(%lld.%lld)", &sec, &usec), 2) << line;
      usec += 2000;
      sec += usec / 1000000, usec %= 1000000;
      char stamp[40];
      std::snprintf(stamp, sizeof stamp, "(%lld.%06lld)", sec, usec);
      std::string data = line.substr(id + 10);
      ASSERT_EQ(data.size(), 16u) << line;
      auto flip_low_bit = [&](std::size_t byte) {
        const int v = std::stoi(data.substr(2 * byte, 2), nullptr, 16) ^ 1;
        char hex[3];
        std::snprintf(hex, sizeof hex, "%02X", v);
        data.replace(2 * byte, 2, hex);
      };
      if (acc == 100) flip_low_bit(1);  // ACCEL_CMD's low byte: one 0.001 m/s^2 bit
      if (acc == 200) flip_low_bit(7);  // CHECKSUM
      line = stamp + line.substr(line.find(')') + 1, id + 10 - line.find(')') - 1) + data;
      ++acc;
    }
    out += line + "\n";
  }
  ASSERT_GT(acc, 200u);
  std::ofstream(rt / "bus.log", std::ios::binary) << out;

  const auto exact = run(kBench + " replay " + rt.string());
  EXPECT_EQ(exact.status, 1) << exact.out;
  EXPECT_NE(exact.out.find("first divergence: frame 0 at t = 0.002 s, <timing>: recorded 0.002, replayed 0\n"),
            std::string::npos)
      << exact.out;

  const auto timing = run(kBench + " replay " + rt.string() + " --time-tolerance 0.005");
  EXPECT_EQ(timing.status, 1) << timing.out;
  EXPECT_NE(timing.out.find("first divergence: frame 100 at t = 3.335 s, ACCEL_CMD: recorded "), std::string::npos)
      << timing.out;
  EXPECT_NE(timing.out.find("max |time error|: 0.002000 s\n"), std::string::npos) << timing.out;

  const auto both = run(kBench + " replay " + rt.string() + " --time-tolerance 0.005 --value-tolerance 0.0015");
  EXPECT_EQ(both.status, 0) << both.out << both.err;
  const std::string n = std::to_string(acc);
  EXPECT_NE(both.out.find("ACC_CONTROL: " + n + " recorded, " + n + " replayed, 0 identical, " + n +
                          " within tolerance (time 0.005 s, value 0.0015)\n"),
            std::string::npos)
      << both.out;
  EXPECT_NE(both.out.find("CHECKSUM                            1   integrity (checksum/counter): not a signal error, "
                          "1 frame(s) differ\n"),
            std::string::npos)
      << both.out;
  EXPECT_NE(both.out.find("within tolerance: every replayed ACC_CONTROL frame matches its recorded one to 0.005 s and "
                          "0.0015 (" + n + " not byte for byte; checksum and counter signals not compared)\n"),
            std::string::npos)
      << both.out;

  // Beyond the tolerances: 1 ms is less than the 2 ms shift; half a bit less than the bit.
  const auto tight = run(kBench + " replay " + rt.string() + " --time-tolerance 0.001 --value-tolerance 0.0015");
  EXPECT_EQ(tight.status, 1);
  EXPECT_NE(tight.out.find(", <timing>: recorded 0.002, replayed 0\n"), std::string::npos) << tight.out;
  const auto value = run(kBench + " replay " + rt.string() + " --time-tolerance 0.005 --value-tolerance 0.0005");
  EXPECT_EQ(value.status, 1);
  EXPECT_NE(value.out.find("first divergence: frame 100 at t = 3.335 s, ACCEL_CMD: "), std::string::npos) << value.out;
  const auto bad = run(kBench + " replay " + rt.string() + " --time-tolerance -1");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--time-tolerance: expected a finite number in [0, 60], got -1"), std::string::npos) << bad.err;
}

TEST_F(BenchRun, ReplayWithAChangedGainReportsTheDivergence) {
  std::ofstream(*dir_ / "kp.json") << R"({"nominal": {"k_p_per_s": 0.9}})";
  const auto r = run(kBench + " replay " + (*dir_ / "a") + " --firmware-config " + (*dir_ / "kp.json"));
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("first divergence: frame "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", ACCEL_CMD: recorded "), std::string::npos) << r.out;
}

// The file with line `n` (from 1) replaced by edit(line), or a line inserted before it.
void edit_line(const std::string& path, std::size_t n, const std::function<std::string(const std::string&)>& edit,
               bool insert = false) {
  std::istringstream in(slurp(path));
  std::string out, line;
  for (std::size_t k = 1; std::getline(in, line); ++k) {
    if (k == n && insert) out += edit(line) + "\n" + line + "\n";
    else out += (k == n ? edit(line) : line) + "\n";
  }
  std::ofstream(path, std::ios::binary | std::ios::trunc) << out;
}

// Every recorded input the replay cannot give the firmware as recorded is named by file
// and line: a bus.log line the reader skips (then the replay is not exact), an NMEA
// sentence or a VSL body the firmware skips (it only counts them; their counters shown).
TEST_F(BenchRun, ReplayNamesEachInputItCannotUse) {
  const std::string bus_dir = *dir_ / "bad_bus";
  std::filesystem::copy(*dir_ / "a", bus_dir);
  edit_line(bus_dir + "/bus.log", 3, [](const std::string&) { return std::string("garbage"); }, true);
  auto r = run(kBench + " replay " + bus_dir);
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_EQ(r.err, "sail-bench: " + bus_dir +
                       "/bus.log:3: expected '(seconds.micros) iface ID#DATA', the line must start with '(' and the "
                       "timestamp, got 'g'\n");
  EXPECT_NE(r.out.find("not exact: 1 line(s) of " + bus_dir + "/bus.log could not be read (named on stderr): the "
                       "firmware was not given every recorded input\n"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("exact: the firmware reproduces"), std::string::npos) << r.out;

  const std::string in_dir = *dir_ / "bad_inputs";
  std::filesystem::copy(*dir_ / "a", in_dir);
  edit_line(in_dir + "/gps.nmea", 2, [](std::string l) {
    l.back() = l.back() == '0' ? '1' : '0';  // the '*hh' no longer matches
    return l;
  });
  edit_line(in_dir + "/vsl.jsonl", 2, [](const std::string& l) {
    nlohmann::json j = nlohmann::json::parse(l);
    j.erase("snapshot");
    j["status"] = 200;
    j["body"] = "<html>";
    return j.dump();
  });
  r = run(kBench + " replay " + in_dir);
  EXPECT_NE(r.err.find("sail-bench: " + in_dir + "/gps.nmea:2: NMEA sentence skipped (bad_checksum): "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("sail-bench: " + in_dir + "/vsl.jsonl:2: VSL body rejected: "), std::string::npos) << r.err;
  EXPECT_NE(r.out.find(", nmea_bad_checksum 1, "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", vsl_parse_errors 1, "), std::string::npos) << r.out;

  // run.json's epoch must be whole nanoseconds, and the file is named.
  const std::string epoch_dir = *dir_ / "bad_epoch";
  std::filesystem::copy(*dir_ / "a", epoch_dir);
  nlohmann::json run_json = read_json(epoch_dir + "/run.json");
  run_json["epoch_ns"] = "soon";
  std::ofstream(epoch_dir + "/run.json", std::ios::trunc) << run_json.dump();
  r = run(kBench + " replay " + epoch_dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-bench: " + epoch_dir + "/run.json: epoch_ns: expected an integer of nanoseconds >= 0, got "
                   "\"soon\"\n");
}

// --settle-tolerance: the same drive measured to a tighter tolerance has every counted fall
// at least as long; report.json, the summary and report.html say which tolerance, and
// `report DIR` rebuilds to the run's own tolerance. The shipped bands refuse the report.
TEST_F(BenchRun, SettleToleranceIsAppliedRecordedAndKeptByReport) {
  const auto r = run(kBench + " run step_down --duration 170 --settle-tolerance 0.2 --out " + (*dir_ / "tol"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("(to within 0.20 m/s of v_gr; "), std::string::npos) << r.out;
  const auto loose = read_json(*dir_ / "a/report.json");
  const auto tight = read_json(*dir_ / "tol/report.json");
  EXPECT_EQ(loose["settle_tolerance_mps"], 0.5);
  EXPECT_EQ(tight["settle_tolerance_mps"], 0.2);
  // The same drive (the bus is the same), other durations.
  EXPECT_EQ(slurp(*dir_ / "a/bus.log"), slurp(*dir_ / "tol/bus.log"));
  ASSERT_EQ(loose["events"].size(), tight["events"].size());
  int longer = 0;
  for (std::size_t i = 0; i < loose["events"].size(); ++i) {
    const auto& a = loose["events"][i];
    const auto& b = tight["events"][i];
    EXPECT_EQ(a["t_s"], b["t_s"]);
    if (a["complete"].get<bool>() && b["complete"].get<bool>()) {
      EXPECT_GE(b["duration_s"].get<double>(), a["duration_s"].get<double>()) << "event " << i;
      longer += b["duration_s"].get<double>() > a["duration_s"].get<double>();
    }
  }
  EXPECT_GE(longer, 2) << "both falls take longer to come within 0.2 m/s than within 0.5 m/s";
  EXPECT_NE(slurp(*dir_ / "tol/report.html").find("first within 0.2 m/s of it"), std::string::npos);

  // report DIR keeps the run's tolerance from its report.json; --settle-tolerance overrides.
  // (With the folder's plant.csv: without it the rebuild would lose the gap figures, and
  // report refuses that.)
  std::filesystem::copy(*dir_ / "tol", *dir_ / "tol2");
  auto rb = run(kBench + " report " + (*dir_ / "tol2") + " --quiet");
  ASSERT_EQ(rb.status, 0) << rb.err;
  const auto rebuilt = read_json(*dir_ / "tol2/report.json");
  EXPECT_EQ(rebuilt["settle_tolerance_mps"], 0.2);
  EXPECT_EQ(rebuilt["fall"], tight["fall"]);
  rb = run(kBench + " report " + (*dir_ / "tol2") + " --quiet --settle-tolerance 0.5");
  ASSERT_EQ(rb.status, 0) << rb.err;
  EXPECT_EQ(read_json(*dir_ / "tol2/report.json")["fall"], loose["fall"]);

  // The shipped bands are written for 0.5 m/s: a 0.2 m/s report is not compared with them.
  const auto chk = run(kBench + " report " + (*dir_ / "tol") + " --quiet --bands " + source("bench/bands.json"));
  EXPECT_EQ(chk.status, 1) << chk.out << chk.err;
  EXPECT_NE(chk.out.find("step_down: report measured rise/fall to within 0.2 m/s of v_gr, the bands to 0.5 m/s "
                         "(rerun with --settle-tolerance 0.5)"),
            std::string::npos)
      << chk.out;

  for (const char* bad : {"0", "-1", "inf"}) {
    const auto e = run(kBench + " run step_down --duration 5 --quiet --out " + (*dir_ / "bad") + " --settle-tolerance " + bad);
    EXPECT_EQ(e.status, 2) << bad;
    EXPECT_EQ(e.err, std::string("sail-bench: --settle-tolerance: must be a speed above 0 m/s, got ") + bad + "\n");
  }
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "bad")) << "nothing runs after a refused tolerance";
}

// The events' three starts on the step scenarios. step_up's postings come at t = 60, 150
// and 240 s at gantries the ego already holds, so each event is triggered by the feed;
// step_down's first and last too, while its 10 mph step is in the feed (from 130 s) before
// the ego crosses gantry 68's threshold, which triggers it. With the default firmware a
// fetch follows each gantry change and then every 5 s, so a feed-triggered ingestion lags
// the posting by where that 5 s grid falls; with paper_deployment.json the firmware polls on
// a 5 s grid from t = 0 that meets the feed's 15 s snapshot grid at each posting, so the lag
// is the 80 ms round trip rounded up to the next 10 Hz sample, and a crossing waits for the
// 1 Hz detection.
TEST(SailBench, EventStartsOnTheStepScenarios) {
  TempDir d;
  const std::string paper = " --firmware-config " + source("firmware/configs/paper_deployment.json");
  struct Case {
    const char* scenario;
    std::string options;
    std::vector<double> t_s;
    std::vector<double> posted;
    std::vector<const char*> trigger;
  };
  const std::vector<double> up_posted{60.0, 150.0, 240.0}, down_posted{60.0, 130.0, 240.0};
  const std::vector<const char*> all_feed{"feed", "feed", "feed"}, crossing{"feed", "gantry", "feed"};
  const std::vector<Case> cases = {{"step_up", "", {60.3, 150.9, 241.8}, up_posted, all_feed},
                                   {"step_up", paper, {60.1, 150.1, 240.1}, up_posted, all_feed},
                                   {"step_down", "", {61.9, 145.8, 240.4}, down_posted, crossing},
                                   {"step_down", paper, {60.1, 146.0, 240.1}, down_posted, crossing}};
  int n = 0;
  for (const Case& c : cases) {
    const std::string out = d / ("run" + std::to_string(n++));
    const auto r = run(kBench + " run " + c.scenario + c.options + " --quiet --out " + out);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = read_json(out + "/report.json");
    const std::string kind = std::string(c.scenario) == "step_up" ? "rise" : "fall";
    const auto& ev = j["events"];
    ASSERT_EQ(ev.size(), 3u) << c.scenario << c.options;
    double lag_sum = 0, lag_max = 0;
    int by_feed = 0, by_gantry = 0;
    for (std::size_t i = 0; i < 3; ++i) {
      const auto& e = ev[i];
      SCOPED_TRACE(std::string(c.scenario) + c.options + " event " + std::to_string(i));
      EXPECT_EQ(e["kind"], kind);
      EXPECT_EQ(e["end"], "reached");
      EXPECT_EQ(e["trigger"], c.trigger[i]);
      EXPECT_DOUBLE_EQ(e["t_s"].get<double>(), c.t_s[i]);
      EXPECT_DOUBLE_EQ(e["t_feed_s"].get<double>(), c.posted[i]);
      ASSERT_TRUE(e["t_gantry_s"].is_number());
      const double t_gantry = e["t_gantry_s"].get<double>();
      if (std::string(c.trigger[i]) == "feed") {
        // The gantry's threshold was crossed long before (a held gantry), and before both.
        EXPECT_LT(t_gantry, c.posted[i]);
        EXPECT_TRUE(e["duration_from_gantry_s"].is_null());
        const double lag = c.t_s[i] - c.posted[i];
        EXPECT_NEAR(e["duration_from_feed_s"].get<double>(), e["duration_s"].get<double>() + lag, 2e-4);
        lag_sum += lag;
        lag_max = std::max(lag_max, lag);
        ++by_feed;
      } else {
        // The posting was waiting in the feed; the crossing came just before the ingestion.
        EXPECT_GT(t_gantry, c.posted[i]);
        EXPECT_LE(t_gantry, c.t_s[i]);
        EXPECT_TRUE(e["duration_from_feed_s"].is_null());
        EXPECT_NEAR(e["duration_from_gantry_s"].get<double>(), e["duration_s"].get<double>() + c.t_s[i] - t_gantry, 2e-4);
        ++by_gantry;
      }
    }
    const auto& from_feed = j[kind + "_from_feed"];
    EXPECT_EQ(from_feed["count"], by_feed);
    EXPECT_NEAR(from_feed["lag_mean_s"].get<double>(), lag_sum / by_feed, 1e-4);
    EXPECT_NEAR(from_feed["lag_max_s"].get<double>(), lag_max, 1e-4);
    EXPECT_EQ(j[kind + "_from_gantry"]["count"], by_gantry);
    // The summary shows the same rows.
    const auto again = run(kBench + " run " + c.scenario + c.options + " --out " + out);
    EXPECT_NE(again.out.find(kind + "   feed           " + std::to_string(by_feed) + " "), std::string::npos)
        << again.out;
  }
}

// i24_morning with the deployed timing: both triggers occur; a crossing is ingested at the
// next whole second of the 1 Hz detection (plus the GPS's and the samples' 0.1 s); every
// start comes before the ingestion it led to (the deployed timing detects late), but for
// the GPS's noise, which can place the car past the threshold a 10 Hz fix early.
TEST(SailBench, EventStartsOnTheMorningDriveWithTheDeployedTiming) {
  TempDir d;
  const auto r = run(kBench + " run i24_morning --quiet --firmware-config " +
                     source("firmware/configs/paper_deployment.json") + " --out " + (d / "p"));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = read_json(d / "p/report.json");
  int gantry = 0, feed = 0;
  for (const auto& e : j["events"]) {
    const double t = e["t_s"].get<double>();
    if (e["t_feed_s"].is_number()) {
      EXPECT_LE(e["t_feed_s"].get<double>(), t);
    }
    if (e["trigger"] == "gantry") {
      ++gantry;
      const double lag = t - e["t_gantry_s"].get<double>();
      EXPECT_GE(lag, -0.1) << t;  // the GPS's noise can show the crossing a sample early
      EXPECT_LE(lag, 1.0 + 0.1 + 0.1 + 1e-6) << t;
      if (e["complete"] == true) {
        EXPECT_NEAR(e["duration_from_gantry_s"].get<double>(), e["duration_s"].get<double>() + lag, 2e-4);
      }
    } else if (e["trigger"] == "feed") {
      ++feed;
      EXPECT_LE(t - e["t_feed_s"].get<double>(), 15.0 + 5.0 + 0.1 + 0.1) << t;
    }
  }
  EXPECT_GT(gantry, 5);
  EXPECT_GT(feed, 5);
  for (const char* kind : {"rise", "fall"})
    EXPECT_LE(j[std::string(kind) + "_from_gantry"]["count"].get<int>() + j[std::string(kind) + "_from_feed"]["count"].get<int>(),
              j[kind]["count"].get<int>())
        << kind;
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

TEST(SailBench, CheckGatesAControllerOrPlantChange) {
  // step_down passes its bands with the defaults (above). A controller change that ramps
  // down at 0.5 m/s^2 instead of 2 fails the 10 mph fall's band; a much slower car under
  // the same firmware fails the 20 mph fall's.
  TempDir d;
  std::ofstream(d / "fw.json") << R"({"ramp": {"down_rate_mps2": 0.5}})";
  const auto ramp = run(kBench + " check step_down --firmware-config " + (d / "fw.json"));
  EXPECT_EQ(ramp.status, 1) << ramp.out << ramp.err;
  EXPECT_NE(ramp.out.find("step_down            FAIL"), std::string::npos) << ramp.out;
  EXPECT_NE(ramp.out.find("(29.0576 -> 24.5872 m/s): duration_s = "), std::string::npos) << ramp.out;
  EXPECT_NE(ramp.out.find(", band [2.2, 8.3]"), std::string::npos) << ramp.out;
  // The fitted car coasts at its road load when the brakes are late, and the P controller
  // asks for more: only a powertrain and brakes many times slower miss the fall bands.
  const auto brakes = run(kBench + " check step_down --set-param brake_tau_s=20 --set-param powertrain_tau_s=5");
  EXPECT_EQ(brakes.status, 1) << brakes.out << brakes.err;
  EXPECT_NE(brakes.out.find("(24.5872 -> 15.6464 m/s): duration_s = "), std::string::npos) << brakes.out;
  EXPECT_NE(brakes.out.find(", band [4.4, 10.5]"), std::string::npos) << brakes.out;
  const auto missing = run(kBench + " check step_down --params " + (d / "none.json"));
  EXPECT_EQ(missing.status, 2) << missing.out;
  EXPECT_NE(missing.err.find("none.json: cannot open"), std::string::npos) << missing.err;
}

// Files from anywhere: a firmware config nested 100,000 deep crashed `sail-bench run
// --firmware-config` (SIGSEGV); a scenario, bands or a matrix of /dev/zero was read without
// end. Each is refused with the file and the place.
TEST(SailBench, RefusesHostileFilesWithThePlace) {
  TempDir d;
  std::ofstream(d / "deep.json") << std::string(100000, '[') << std::string(100000, ']');
  const auto deep = run(kBench + " run step_up --duration 5 --quiet --out " + (d / "o1") + " --firmware-config " + (d / "deep.json"));
  EXPECT_EQ(deep.status, 2) << deep.out << deep.err;  // sail-bench: bad input is exit 2
  EXPECT_NE(deep.err.find("firmware config: line 1, column 257: nested deeper than 256 levels"), std::string::npos) << deep.err;
  const auto scenario = run(kBench + " run " + (d / "deep.json") + " --quiet --out " + (d / "o2"));
  EXPECT_NE(scenario.status, 0);
  EXPECT_NE(scenario.err.find((d / "deep.json") + ": line 1, column 257: nested deeper than 256 levels"), std::string::npos)
      << scenario.err;
  const auto device = run(kBench + " run /dev/zero --quiet --out " + (d / "o3"));
  EXPECT_NE(device.status, 0);
  EXPECT_NE(device.err.find("/dev/zero: is larger than 64 MiB, the most read from one file"), std::string::npos) << device.err;
  const auto bands = run(kBench + " check step_up --bands /dev/zero");
  EXPECT_NE(bands.status, 0);
  EXPECT_NE(bands.err.find("/dev/zero: is larger than 64 MiB, the most read from one file"), std::string::npos) << bands.err;
  const auto matrix = run(kBench + " sweep --matrix /dev/zero --out " + (d / "o4"));
  EXPECT_NE(matrix.status, 0);
  EXPECT_NE(matrix.err.find("/dev/zero: is larger than 64 MiB, the most read from one file"), std::string::npos) << matrix.err;
}

TEST(SailBench, CheckFiguresSelectsBandGroupsAndRefusesAnEmptySelection) {
  TempDir d;
  std::ofstream(d / "bands.json") << R"({"scenarios": {"step_up": {"rise": {"count_min": 50},
    "safety": {"collisions_max": 0}}}})";
  const auto safety = run(kBench + " check --bands " + (d / "bands.json") + " --figures safety step_up");
  EXPECT_EQ(safety.status, 0) << safety.out << safety.err;
  const auto none = run(kBench + " check --bands " + (d / "bands.json") + " --figures variability step_up");
  EXPECT_EQ(none.status, 1) << none.out;
  EXPECT_NE(none.out.find("step_up: no bands for --figures variability (nothing would be checked)"), std::string::npos)
      << none.out;
  const auto bad = run(kBench + " check --figures speed step_up");
  EXPECT_EQ(bad.status, 2) << bad.out << bad.err;
  EXPECT_NE(bad.err.find("--figures"), std::string::npos) << bad.err;
  // A bands file of no scenario checks nothing: not a pass.
  std::ofstream(d / "empty.json") << R"({"scenarios": {}})";
  const auto empty = run(kBench + " check --bands " + (d / "empty.json"));
  EXPECT_EQ(empty.status, 1) << empty.out << empty.err;
  EXPECT_EQ(empty.out, "cannot judge anything: " + (d / "empty.json") + " has no scenario (nothing would be checked)\n");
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

TEST(SailBench, SweepShardsMergeToTheSameRowsAsOneRun) {
  TempDir d;
  std::ofstream(d / "m.json") << R"({"scenarios": ["step_up"], "seeds": {"from": 1, "count": 3},
    "variations": [{"name": "base"}, {"name": "kp1", "firmware": {"nominal": {"k_p_per_s": 1.0}}}]})";
  auto whole = run(kBench + " sweep --matrix " + (d / "m.json") + " --jobs 2 --out " + (d / "all"));
  ASSERT_EQ(whole.status, 0) << whole.out << whole.err;
  // stderr is a pipe here, not a terminal: no progress line.
  EXPECT_EQ(whole.err.find('\r'), std::string::npos) << whole.err;
  EXPECT_EQ(whole.err.find(" jobs, "), std::string::npos) << whole.err;
  // On a terminal (script(1) gives the sweep a pty): one line, rewritten, ended once.
  if (run("command -v script").status == 0) {
    const auto tty = run("script -qec \"" + kBench + " sweep --matrix " + (d / "m.json") + " --out " + (d / "tty") +
                         " >/dev/null\" /dev/null");
    EXPECT_EQ(tty.status, 0) << tty.out;
    EXPECT_EQ(tty.out.rfind("\rsail-bench: sweep 0/6 jobs, 0:00 elapsed\r", 0), 0u) << tty.out;
    EXPECT_NE(tty.out.find("\rsail-bench: sweep 6/6 jobs, "), std::string::npos) << tty.out;
    EXPECT_NE(tty.out.find(" elapsed, done"), std::string::npos) << tty.out;
  }
  EXPECT_NE(whole.out.find("6 of 6 jobs on 2 threads"), std::string::npos) << whole.out;
  for (const char* shard : {"0/2", "1/2"}) {
    std::string out = "s";
    out += shard[0];  // s0, s1 (built by append: GCC 12 warns on the concatenation chain)
    std::string cmd = kBench;
    cmd.append(" sweep --matrix ").append(d / "m.json").append(" --shard ").append(shard).append(" --out ").append(d / out);
    const auto r = run(cmd);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("3 of 6 jobs"), std::string::npos) << r.out;
  }
  const auto m = run(kBench + " merge " + (d / "s0") + " " + (d / "s1") + " -o " + (d / "merged.csv"));
  ASSERT_EQ(m.status, 0) << m.err;
  // Same jobs, same figures (the wall time column differs).
  EXPECT_EQ(figures_only(slurp(d / "merged.csv")), figures_only(slurp(d / "all/sweep.csv")));
  EXPECT_TRUE(std::filesystem::exists(d.path / "all/step_up/kp1/seed-3/report.json"));
  // The gain changes the drive: the two variations' rows differ.
  EXPECT_NE(m.out.find("step_up / base"), std::string::npos) << m.out;
  EXPECT_NE(m.out.find("step_up / kp1"), std::string::npos) << m.out;
  // A shard left out is named, and fails the merge unless --allow-missing says so.
  auto part = run(kBench + " merge " + (d / "s0") + " -o " + (d / "part.csv"));
  EXPECT_EQ(part.status, 1) << part.out << part.err;
  EXPECT_EQ(part.err, "sail-bench: merge: 2 job(s) missing below job 4: 1, 3 (a shard not merged, or not run?)\n");
  part = run(kBench + " merge " + (d / "s0") + " --allow-missing -o " + (d / "part.csv"));
  EXPECT_EQ(part.status, 0) << part.out << part.err;
  EXPECT_EQ(part.err, "sail-bench: merge: 2 job(s) missing below job 4: 1, 3 (a shard not merged, or not run?); "
                      "merged without them (--allow-missing)\n");
  // No row at all is nothing merged.
  std::ofstream(d / "none.csv") << slurp(d / "all/sweep.csv").substr(0, slurp(d / "all/sweep.csv").find('\n') + 1);
  const auto none = run(kBench + " merge " + (d / "none.csv") + " --allow-missing");
  EXPECT_EQ(none.status, 1) << none.out << none.err;
  EXPECT_EQ(none.err, "sail-bench: merge: no rows in the shards given: nothing merged\n");
}

TEST(SailBench, SetParamChangesThePlantAndSweepsGiveTheSameFigures) {
  // step_down's three falls with the slowest brake path of the default file's ranges: the
  // falls take longer, run.json says what was set, and a sweep variation with the same
  // set_params gives exactly the run's figures.
  TempDir d;
  const std::string slow = " --set-param brake_tau_s=1.5 --set-param brake_activation_delay_s=0.5";
  ASSERT_EQ(run(kBench + " run step_down --quiet --out " + (d / "base")).status, 0);
  const auto r = run(kBench + " run step_down --quiet --out " + (d / "slow") + slow);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto base = read_json(d / "base/report.json");
  const auto slowed = read_json(d / "slow/report.json");
  ASSERT_EQ(base["fall"]["count"], 3) << base["fall"].dump();
  ASSERT_EQ(slowed["fall"]["count"], 3) << slowed["fall"].dump();
  EXPECT_GT(slowed["fall"]["mean_s"].get<double>(), base["fall"]["mean_s"].get<double>());
  EXPECT_GT(slowed["fall"]["min_s"].get<double>(), base["fall"]["min_s"].get<double>());
  EXPECT_FALSE(read_json(d / "base/run.json").contains("set_params"));
  EXPECT_EQ(read_json(d / "slow/run.json")["set_params"],
            (nlohmann::json{{"brake_tau_s", 1.5}, {"brake_activation_delay_s", 0.5}}));

  std::ofstream(d / "m.json") << R"({"scenarios": ["step_down"], "variations": [{"name": "base"},
    {"name": "slow", "set_params": {"brake_tau_s": 1.5, "brake_activation_delay_s": 0.5}}]})";
  const auto sw = run(kBench + " sweep --matrix " + (d / "m.json") + " --out " + (d / "sweep"));
  ASSERT_EQ(sw.status, 0) << sw.out << sw.err;
  for (const char* v : {"base", "slow"}) {
    const auto row = read_json((d.path / "sweep/step_down" / v / "seed-1/report.json").string());
    const auto& ran = std::string(v) == "base" ? base : slowed;
    EXPECT_EQ(row["fall"], ran["fall"]) << v;
    EXPECT_EQ(row["rise"], ran["rise"]) << v;
  }
}

TEST(SailBench, ShippedSensitivityMatrixRuns) {
  // bench/sweeps/plant_lag_sensitivity.json: 48 corners of the lag ranges x 3 seeds; one
  // shard of 48 runs three of its jobs (variations 0, 16 and 32, seed 2020).
  TempDir d;
  const auto r = run(kBench + " sweep --matrix " SAIL_SOURCE_DIR "/bench/sweeps/plant_lag_sensitivity.json --shard 0/48 --out " +
                     (d / "s"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("3 of 144 jobs"), std::string::npos) << r.out;
  const auto rows = slurp(d / "s/sweep.csv");
  EXPECT_NE(rows.find("dead0.15_pt0.4_brake0.2_bdelay0.1_coast-0.3,2020"), std::string::npos) << rows;
  EXPECT_NE(rows.find("dead0.15_pt2_brake0.2_bdelay0.1_coast-0.3,2020"), std::string::npos) << rows;
  EXPECT_NE(rows.find("dead0.5_pt1_brake0.2_bdelay0.1_coast-0.3,2020"), std::string::npos) << rows;
}

TEST(SailBench, SetParamRefusesBadKeysValuesAndModes) {
  TempDir d;
  const std::string head = kBench + " run step_up --duration 5 --quiet --out " + (d / "o");
  auto r = run(head + " --set-param powertrain_tau_s=0");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-bench: --set-param: powertrain_tau_s: 0 is outside the model's domain 0.001..60 (s)\n");
  r = run(head + " --set-param powertrain_tau_s");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-bench: --set-param: expected KEY=VALUE (e.g. powertrain_tau_s=1.0), got \"powertrain_tau_s\"\n");
  r = run(head + " --set-param powertrain_tau_s=1s");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("got \"powertrain_tau_s=1s\""), std::string::npos) << r.err;
  r = run(head + " --set-param tau=1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("sail-bench: --set-param: unknown coefficient \"tau\" (known: mass_kg, "), std::string::npos)
      << r.err;
  r = run(head + " --mode processes --set-param powertrain_tau_s=1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--set-param: lockstep mode only"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.path / "o")) << "nothing runs after a refused --set-param";

  std::ofstream(d / "m.json") << R"({"scenarios": ["step_up"], "variations": [{"name": "a"},
    {"name": "b", "set_params": {"brake_tau_s": "slow"}}]})";
  r = run(kBench + " sweep --matrix " + (d / "m.json") + " --out " + (d / "s"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("m.json: variations[1].set_params.brake_tau_s: expected a number, got string"), std::string::npos)
      << r.err;
  std::ofstream(d / "m2.json") << R"({"scenarios": ["step_up"], "variations": [{"name": "b", "set_params": {"mass_kg": 1e6}}]})";
  r = run(kBench + " sweep --matrix " + (d / "m2.json") + " --out " + (d / "s"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("m2.json: variations[0].set_params: mass_kg: 1000000 is outside the model's domain"),
            std::string::npos)
      << r.err;
  std::ofstream(d / "m3.json") << R"({"scenarios": ["step_up"], "variations": [{"name": "b", "set_params": {}}]})";
  r = run(kBench + " sweep --matrix " + (d / "m3.json") + " --out " + (d / "s"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("m3.json: variations[0].set_params: expected an object {coefficient: value, ...}"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.path / "s")) << "a refused matrix runs no job";
}

TEST(SailBench, SweepGridSetsScenarioValuesAndJudgesEachCollision) {
  TempDir d;
  std::ofstream(d / "m.json") << R"({"scenarios": ["safety_lead_brake", "safety_cut_in"], "seeds": [1],
    "variations": [
      {"name": "b", "scenarios": ["safety_lead_brake"], "set_scenario": {"duration_s": 25, "start.speed_mps": 15},
       "grid": {"set_scenario": {"traffic.lead.brake.decel_mps2": [-1, -3.5]}}},
      {"name": "c", "scenarios": ["safety_cut_in"], "firmware": {"mux": {"cap_vsl_at_set_speed": true}},
       "set_scenario": {"duration_s": 20, "traffic.cut_ins[0].gap_m": 5, "traffic.cut_ins[0].relative_speed_mps": -5}}]})";
  const auto r = run(kBench + " sweep --matrix " + (d / "m.json") + " --out " + (d / "s"));
  EXPECT_NE(r.out.find("3 of 3 jobs"), std::string::npos) << r.out << r.err;
  const std::string csv = slurp(d / "s/sweep.csv");
  EXPECT_NE(csv.find("0,safety_lead_brake,b_decel_mps2=-1,1,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("1,safety_lead_brake,b_decel_mps2=-3.5,1,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("2,safety_cut_in,c,1,"), std::string::npos) << csv;
  // Each job's run used its values: the lead braked at 15 s from 15 m/s, the cut-in came 5 m ahead.
  auto soft = read_json((d.path / "s/safety_lead_brake/b_decel_mps2=-1/seed-1/report.json").string());
  EXPECT_EQ(soft["simulated_s"], 25.0);
  EXPECT_EQ(soft["safety"]["hazard"]["t_s"], 15.0);
  EXPECT_NEAR(soft["safety"]["hazard"]["v_mps"].get<double>(), 15.0, 0.5);
  EXPECT_EQ(soft["safety"]["hazard"]["avoidable"], true);
  EXPECT_EQ(soft["safety"]["collisions"], 0);
  auto cut = read_json((d.path / "s/safety_cut_in/c/seed-1/report.json").string());
  EXPECT_NEAR(cut["safety"]["hazard"]["gap_m"].get<double>(), 5.0, 0.5);
  EXPECT_NEAR(cut["safety"]["hazard"]["v_mps"].get<double>(), 20.0, 0.3);  // held at its set speed
  // 5 m closing at 5 m/s: 5 x the car's lag plus 25 / 7 m of braking is more than 5 m.
  EXPECT_EQ(cut["safety"]["hazard"]["avoidable"], false);
  EXPECT_GT(cut["safety"]["cbf_violation_max_m"].get<double>(), 30.0);  // 5 m where 2 x 20 + 15 m is safe
  const auto summary = read_json((d.path / "s/safety.json").string());
  EXPECT_EQ(summary["runs"], 3);
  EXPECT_EQ(summary["unavoidable"], 1);
  EXPECT_EQ(summary["bound"]["avoidable_runs"], 2);
  EXPECT_TRUE(summary["bound"]["cbf_violation_max_m"].is_number());
  EXPECT_EQ(r.status, summary["collisions_avoidable"] == 0 ? 0 : 1) << r.out;
  EXPECT_NE(r.out.find("bound over the 2 avoidable runs"), std::string::npos) << r.out;
  // merge reads the new columns back and states the same bound.
  const auto m = run(kBench + " merge " + (d / "s") + " -o " + (d / "all.csv"));
  EXPECT_NE(m.out.find("bound over the 2 avoidable runs"), std::string::npos) << m.out << m.err;
  EXPECT_EQ(slurp(d / "all.csv"), csv);
}

TEST(SailBench, SweepRefusesBadScenarioSetsBeforeRunning) {
  TempDir d;
  std::ofstream(d / "m.json") << R"({"scenarios": ["safety_lead_brake"],
    "variations": [{"name": "b", "set_scenario": {"traffic.lead.brake.decle_mps2": -3}}]})";
  auto r = run(kBench + " sweep --matrix " + (d / "m.json") + " --out " + (d / "s"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("m.json: variation b: set_scenario: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("safety_lead_brake.json: traffic.lead.brake.decle_mps2: unknown key (known here: decel_mps2, t_s, "
                       "to_speed_mps)"),
            std::string::npos)
      << r.err;
  std::ofstream(d / "m2.json") << R"({"scenarios": ["safety_lead_brake"],
    "variations": [{"name": "b", "grid": {"set_scenario": {"traffic.lead.brake.decel_mps2": [-3, 2]}}}]})";
  r = run(kBench + " sweep --matrix " + (d / "m2.json") + " --out " + (d / "s"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("traffic.lead.brake.decel_mps2: expected a number -12..-0.1, got 2"), std::string::npos) << r.err;
  std::ofstream(d / "m3.json") << R"({"scenarios": ["safety_lead_brake"],
    "variations": [{"name": "b", "scenarios": ["cut_in"]}]})";
  r = run(kBench + " sweep --matrix " + (d / "m3.json") + " --out " + (d / "s"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("m3.json: variations[0].scenarios[0]: \"cut_in\" is not one of the matrix's scenarios"),
            std::string::npos)
      << r.err;
  std::ofstream(d / "m4.json") << R"({"scenarios": ["safety_lead_brake"],
    "variations": [{"name": "b", "grid": {"set_scenario": {"start.speed_mps": []}}}]})";
  r = run(kBench + " sweep --matrix " + (d / "m4.json") + " --out " + (d / "s"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("m4.json: variations[0].grid.set_scenario.start.speed_mps: expected a non-empty list of values"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.path / "s")) << "a refused matrix runs no job";
}

TEST(SailBench, SweepRefusesBadMatricesAndShards) {
  TempDir d;
  std::ofstream(d / "m.json") << R"({"scenarios": ["step_up"], "seeds": [1, -2]})";
  auto r = run(kBench + " sweep --matrix " + (d / "m.json") + " --out " + (d / "o"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("m.json: seeds[1]: expected an integer >= 0"), std::string::npos) << r.err;
  std::ofstream(d / "m2.json") << R"({"scenarios": ["step_up"], "variations": [{"name": "a"}, {"name": "a"}]})";
  r = run(kBench + " sweep --matrix " + (d / "m2.json") + " --out " + (d / "o"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("variations[1].name: \"a\" is used twice"), std::string::npos) << r.err;
  std::ofstream(d / "m3.json") << R"({"scenarios": ["step_up"]})";
  r = run(kBench + " sweep --matrix " + (d / "m3.json") + " --shard 2/2 --out " + (d / "o"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--shard: expected I/N with 0 <= I < N"), std::string::npos) << r.err;
  // The same job in two shards is refused by merge.
  ASSERT_EQ(run(kBench + " sweep --matrix " + (d / "m3.json") + " --out " + (d / "x")).status, 0);
  r = run(kBench + " merge " + (d / "x") + " " + (d / "x"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("job 0 appears in two shards"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sail::test
