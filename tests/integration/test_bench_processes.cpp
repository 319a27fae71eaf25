// sail-bench run --mode processes: sail-vsl serve, sail-plant --realtime and sail-firmware
// as separate processes in real time (udp:// loopback, GPS over a pty, HTTP on loopback).
// One short real-time run (45 s) checked against bench/bands.json's step_up bands,
// loosened for real time; a firmware that cannot start is reported with its stderr.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace sail::test;
using nlohmann::json;

namespace {

bool have_programs() { return built({"sail-bench", "sail-plant", "sail-firmware", "sail-vsl"}); }

json read_json_file(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// step_up cut to 45 s: 40 mph at t = 0, one 5 mph step up at t = 20 on the gantries the
// car passes first (73, 72). The feed rebuilds its snapshot every 15 s, so the firmware
// ingests the step about 10 s later and the rise has 10 s to finish.
void write_short_scenario(const fs::path& path) {
  json s = read_json_file(source("vehicle_model/scenarios/step_up.json"));
  s["name"] = "step_up_short";
  s["duration_s"] = 45;
  json schedule = json::array();
  for (const auto& p : s["vsl"]["schedule"])
    if (p["t_s"] == 0) schedule.push_back(p);
  for (int g : {73, 72, 71}) schedule.push_back({{"t_s", 20}, {"gantry", g}, {"mph", 45}});
  s["vsl"]["schedule"] = schedule;
  std::ofstream(path) << s.dump(1);
}

// bench/bands.json's step_up bands for the one 5 mph step this scenario has, and the
// file's loosening for real-time modes.
void write_short_bands(const fs::path& path) {
  const json all = read_json_file(source("bench/bands.json"));
  json band = all["scenarios"]["step_up"];
  json steps = json::array();
  for (const auto& st : band["rise"]["steps"])
    if (std::abs(st["step_mps"].get<double>() - 2.2352) < 1e-6) steps.push_back(st);
  EXPECT_EQ(steps.size(), 1u);
  band["rise"]["steps"] = steps;
  band["rise"]["count_min"] = 1;
  json out = {{"loosened", all["loosened"]}, {"scenarios", {{"step_up_short", band}}}};
  std::ofstream(path) << out.dump(1);
}

std::size_t count_lines_with(const std::string& text, const std::string& needle) {
  std::size_t n = 0, at = 0;
  while ((at = text.find(needle, at)) != std::string::npos) ++n, at += needle.size();
  return n;
}

}  // namespace

TEST(BenchProcesses, ShortStepUpInRealTimeHoldsTheLoosenedBands) {
  if (!have_programs()) GTEST_SKIP() << "sail-bench, sail-plant, sail-firmware or sail-vsl is not built";
  TempDir d;
  write_short_scenario(d.path / "step_up_short.json");
  write_short_bands(d.path / "bands.json");
  const fs::path out = d.path / "out";
  const auto r = run(bin("sail-bench") + " run " + (d / "step_up_short.json") + " --mode processes --seed 3 --out " +
                     out.string());
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("sail-bench: running step_up_short in real time (udp:// loopback, 3 processes)"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("run failed"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << "no progress line off a terminal: " << r.err;

  for (const char* f : {"bus.log", "plant.csv", "gps.nmea", "postings.jsonl", "telemetry.log", "vsl.jsonl",
                        "timeseries.csv", "report.json", "report.html", "logs/sail-plant.stderr",
                        "logs/sail-firmware.stderr", "logs/sail-vsl.stderr"})
    EXPECT_TRUE(fs::exists(out / f)) << f;

  const json rep = read_json_file(out / "report.json");
  EXPECT_EQ(rep["scenario"], "step_up_short");
  EXPECT_EQ(rep["mode"], "processes");
  EXPECT_EQ(rep["seed"], 3);
  EXPECT_GT(rep["simulated_s"].get<double>(), 44.0);
  EXPECT_GT(rep["wall_s"].get<double>(), 44.0);  // real time
  EXPECT_EQ(rep["safety"]["collisions"], 0);

  // The whole bus is in the plant's recording: its own frames and the firmware's.
  const std::string bus = slurp(out / "bus.log");
  EXPECT_GT(count_lines_with(bus, " can0 0B4#"), 2000u);  // SPEED at 50 Hz
  EXPECT_GT(count_lines_with(bus, " can0 343#"), 1000u);  // ACC_CONTROL at 30 Hz
  EXPECT_GT(count_lines_with(bus, " can0 6F0#"), 350u);   // telemetry at 10 Hz
  // The postings went to sail-vsl over HTTP (t = 0 and t = 20: two POSTs).
  const std::string plant_err = slurp(out / "logs/sail-plant.stderr");
  EXPECT_NE(plant_err.find("sail-plant: VSL postings: 2 POSTs accepted, 0 failed, 0 not sent"), std::string::npos)
      << plant_err;
  // Every posting of the schedule, one line each: step_up's at t = 0 and our 3 at t = 20.
  EXPECT_EQ(count_lines_with(slurp(out / "postings.jsonl"), "\n"),
            read_json_file(d.path / "step_up_short.json")["vsl"]["schedule"].size());

  // Every NMEA sentence the plant wrote to the pty, stamped like candump (gps.nmea).
  const std::string nmea = slurp(out / "gps.nmea");
  EXPECT_EQ(nmea.rfind("(", 0), 0u);
  EXPECT_NE(nmea.find(") $GPRMC,"), std::string::npos);
  EXPECT_GT(count_lines_with(nmea, ") $GPGGA,"), 400u);  // 10 Hz

  // Every VSL response sail-firmware got over HTTP (--vsl-log), one JSON object a line,
  // stamped within the run: at least the first full snapshot, then 200s or 304s.
  std::ifstream vin(out / "vsl.jsonl");
  std::size_t responses = 0, snapshots = 0;
  for (std::string line; std::getline(vin, line); ++responses) {
    const json r = json::parse(line);
    EXPECT_GT(r.at("t_ns").get<std::int64_t>(), 1'600'000'000'000'000'000) << line;  // Unix ns
    EXPECT_EQ(r.at("id").get<std::int64_t>(), static_cast<std::int64_t>(responses + 1)) << line;
    const int status = r.at("status").get<int>();
    EXPECT_TRUE(status == 200 || status == 304) << line;
    if (r.contains("snapshot")) {
      EXPECT_TRUE(r["snapshot"].at("gantries").is_array()) << line.substr(0, 200);
      ++snapshots;
    }
  }
  EXPECT_GE(snapshots, 1u);
  EXPECT_GE(responses, 4u);  // every 5 s once a gantry is set, over 45 s
  // Replay reads them beside the log (the real-time run does not replay exactly).
  const auto rp = run(bin("sail-bench") + " replay " + out.string());
  EXPECT_NE(rp.out.find(" NMEA sentences, " + std::to_string(responses) + " VSL responses in"), std::string::npos)
      << rp.out << rp.err;

  // The step: exactly one counted 5 mph rise, and the loosened bands hold.
  ASSERT_EQ(rep["rise"]["count"], 1) << rep.dump(1);
  const auto b = run(bin("sail-bench") + " report --quiet --bands " + (d / "bands.json") + " " + out.string());
  EXPECT_EQ(b.status, 0) << b.out << b.err;
  EXPECT_EQ(b.out.rfind("step_up_short        ok    (mode processes, rise 1, fall 0, collisions 0", 0), 0u) << b.out;
}

TEST(BenchProcesses, AProcessThatDiesIsReportedWithItsStatusAndStderr) {
  if (!have_programs()) GTEST_SKIP() << "sail-bench, sail-plant, sail-firmware or sail-vsl is not built";
  TempDir d;
  std::ofstream(d.path / "fw.json") << R"({"no_such_key": 1})";
  const auto r = run(bin("sail-bench") + " run step_up --mode processes --duration 20 --firmware-config " +
                     (d / "fw.json") + " --out " + (d / "out"));
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("sail-bench: sail-firmware: exit 1 (ended during the run)\n    sail-firmware: " + (d / "fw.json") + ": "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("sail-bench: run failed: sail-firmware ended during the run (exit 1)\n"), std::string::npos)
      << r.err;
  // The others were stopped cleanly by SIGINT: the plant at once, not after its 20 s.
  const std::string plant_err = slurp(d.path / "out/logs/sail-plant.stderr");
  EXPECT_NE(plant_err.find("sail-plant: ended: stopped by a signal"), std::string::npos) << plant_err;
  EXPECT_NE(slurp(d.path / "out/logs/sail-vsl.stderr").find("sail-vsl: stopped"), std::string::npos);
}

TEST(BenchProcesses, SigintStopsEveryProcessInOrderAndKeepsTheReport) {
  if (!have_programs()) GTEST_SKIP() << "sail-bench, sail-plant, sail-firmware or sail-vsl is not built";
  TempDir d;
  // The children have their own process group: only the bench gets the SIGINT, and it
  // stops them (the plant ends "stopped by a signal", the firmware sends its zero/cancel
  // frames, the server stops), then builds the report from what was recorded.
  const auto r = run("{ " + bin("sail-bench") + " run step_up --mode processes --quiet --out " + (d / "out") +
                     " & pid=$!; sleep 8; kill -INT $pid; wait $pid; }");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("sail-bench: run failed: stopped by a signal\n"), std::string::npos) << r.err;
  EXPECT_NE(slurp(d.path / "out/logs/sail-plant.stderr").find("sail-plant: ended: stopped by a signal; t "),
            std::string::npos);
  EXPECT_NE(slurp(d.path / "out/logs/sail-firmware.stderr").find("sail-firmware: stopped after sending 15 zero/cancel frames"),
            std::string::npos);
  EXPECT_NE(slurp(d.path / "out/logs/sail-vsl.stderr").find("sail-vsl: stopped\n"), std::string::npos);
  const json rep = read_json_file(d.path / "out/report.json");
  EXPECT_EQ(rep["mode"], "processes");
  EXPECT_GT(rep["simulated_s"].get<double>(), 4.0);
  EXPECT_LT(rep["simulated_s"].get<double>(), 20.0);
}

TEST(BenchProcesses, SailPlantPostsToTheFeedButNeverStopsForIt) {
  if (!fs::exists(bin("sail-plant"))) GTEST_SKIP() << "sail-plant is not built";
  TempDir d;
  const std::string scenario = source("vehicle_model/scenarios/step_up.json");
  auto r = run(bin("sail-plant") + " --scenario " + scenario + " --vsl-url http://127.0.0.1:1");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-plant: --vsl-url needs --vsl-token-file (sail-vsl serve's bearer token)\n");
  // A feed that is down: the postings fail and are counted, the car drives on (exit 0).
  std::ofstream(d.path / "token") << "secret\n";
  r = run(bin("sail-plant") + " --scenario " + scenario + " --duration 2 --vsl-url http://127.0.0.1:1 --vsl-token-file " +
          (d / "token"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("sail-plant: POST http://127.0.0.1:1/vsl/postings failed: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sail-plant: VSL postings: 0 POSTs accepted, 1 failed, 0 not sent\n"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sail-plant: ended: scenario done after 2 s"), std::string::npos) << r.err;
}

// The fault matrix's processes-mode case: sail-firmware SIGKILLed at t = 10 s and started
// again at 12 s. Without ACC_CONTROL the car's cruise faults after 1 s (plant.csv says
// why); the new firmware comes up on a faulted cruise and must not command until the
// driver re-engages (main off/on, SET at 19 s), then passes the 1 s engage hold and drives
// again. 35 s of real time.
TEST(BenchProcesses, FirmwareKilledAndRestartedReengagesCleanly) {
  if (!have_programs()) GTEST_SKIP() << "sail-bench, sail-plant, sail-firmware or sail-vsl is not built";
  TempDir d;
  json s = read_json_file(source("bench/faults/matrix.json"))["base"];
  s["name"] = "firmware_restart";
  s["duration_s"] = 35;
  s["events"] = json::parse(R"([{"kind": "main_on", "t_s": 1}, {"kind": "set", "t_s": 2},
      {"kind": "main_off", "t_s": 16}, {"kind": "main_on", "t_s": 17}, {"kind": "set", "t_s": 19}])");
  s["faults"] = json::parse(R"([{"kind": "process_restart", "process": "firmware", "start_s": 10, "end_s": 12}])");
  std::ofstream(d.path / "firmware_restart.json") << s.dump(1);
  const fs::path out = d.path / "out";
  const auto r = run(bin("sail-bench") + " run " + (d / "firmware_restart.json") + " --mode processes --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("sail-bench: killed sail-firmware (SIGKILL) at t = 10"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sail-bench: started sail-firmware again at t = 12"), std::string::npos) << r.err;

  // The car: engaged, faulted by the missing ACC_CONTROL, engaged again after SET.
  const std::string plant = slurp(out / "plant.csv");
  const auto faulted = plant.find(",faulted,");
  ASSERT_NE(faulted, std::string::npos) << plant.substr(0, 2000);
  EXPECT_NE(plant.find("ACC_CONTROL missing for 1.0 s", faulted), std::string::npos);
  EXPECT_NE(plant.find(",engaged,", faulted), std::string::npos);

  // The new firmware: first the faulted cruise (no command), then the engage hold, then active.
  const std::string fw = slurp(out / "logs/sail-firmware.restart1.stderr");
  const auto not_engaged = fw.find("state: cruise_not_engaged controls_not_allowed");
  const auto hold = fw.find("state: engage_hold", not_engaged == std::string::npos ? 0 : not_engaged);
  const auto active = fw.find("state: active vsl", hold == std::string::npos ? 0 : hold);
  EXPECT_NE(not_engaged, std::string::npos) << fw;
  EXPECT_NE(hold, std::string::npos) << fw;
  EXPECT_NE(active, std::string::npos) << fw;
  EXPECT_EQ(fw.find("state: active"), active) << "active before the driver re-engaged:\n" << fw;

  // A process_restart in lockstep is refused with the reason.
  const auto l = run(bin("sail-bench") + " run " + (d / "firmware_restart.json") + " --out " + (d / "lockstep"));
  EXPECT_EQ(l.status, 2) << l.err;
  EXPECT_NE(l.err.find("faults[0]: process_restart kills a program: it needs --mode processes (lockstep is one process)"),
            std::string::npos)
      << l.err;
}
