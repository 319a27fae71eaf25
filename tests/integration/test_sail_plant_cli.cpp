// sail-plant as a user runs it: a recorded minute passes sail-can check (every message
// within 2 % of its cycle, no checksum or counter fault) and decodes through opendbc.
#include <gtest/gtest.h>

#include <unistd.h>

#include <map>
#include <sstream>

#include "test_support.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/log.hpp"

namespace fs = std::filesystem;
using namespace sail::can;
using namespace sail::test;

TEST(SailPlantCli, RecordedMinutePassesCheckAtItsCycleTimes) {
  TempDir d;
  RunResult p = run(bin("sail-plant") + " --scenario " + source("vehicle_model/scenarios/step_up.json") +
                    " --duration 60 --record " + (d / "plant.log") + " --log " + (d / "state.csv"));
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_NE(p.err.find("sail-plant: ended: scenario done after 60 s"), std::string::npos) << p.err;
  RunResult c = run(bin("sail-can") + " check --dbc " + source("dbc/toyota_rav4_tss2.dbc") + " " + (d / "plant.log"));
  ASSERT_EQ(c.status, 0) << c.out << c.err;
  std::istringstream lines(c.out);
  std::string line;
  std::getline(lines, line);  // header
  int messages = 0;
  while (std::getline(lines, line)) {
    std::istringstream f(line);
    std::string name, dbc_ms, scheme;
    unsigned long long count, len, cksum, counter;
    double rate, period, jitter;
    f >> name >> count >> rate >> period >> dbc_ms >> jitter >> len >> cksum >> counter >> scheme;
    ASSERT_FALSE(f.fail()) << line;
    EXPECT_NEAR(period, std::stod(dbc_ms), 0.02 * std::stod(dbc_ms)) << line;
    EXPECT_EQ(cksum, 0u) << line;
    EXPECT_EQ(counter, 0u) << line;
    EXPECT_EQ(len, 0u) << line;
    ++messages;
  }
  EXPECT_EQ(messages, 23);
  std::string state = slurp(d / "state.csv");
  EXPECT_EQ(state.substr(0, state.find('\n')),
            "t_s,mile_marker,s_m,v_mps,a_mps2,cmd_mps2,cruise,set_speed_mps,driver,lead_gap_m,lead_speed_mps,pilot_v_mps,"
            "lead_distance_can,fault");
  EXPECT_EQ(std::count(state.begin(), state.end(), '\n'), 1 + 600);  // 10 Hz for 60 s
}

TEST(SailPlantCli, RecordingDecodesTheSameThroughOpendbc) {
  fs::path pt = fs::path(SAIL_SHARED_DIR) / "data/dbc/opendbc/toyota_nodsu_pt.dbc";
  fs::path adas = fs::path(SAIL_SHARED_DIR) / "data/dbc/opendbc/toyota_tss2_adas.dbc";
  if (!fs::exists(pt) || !fs::exists(adas)) GTEST_SKIP() << "../shared/data/dbc/opendbc is absent";
  TempDir d;
  ASSERT_EQ(run(bin("sail-plant") + " --scenario " + source("vehicle_model/scenarios/i24_morning.json") + " --duration 30 --record " +
                (d / "plant.log"))
                .status,
            0);
  Codec ours(parse_dbc_file(source("dbc/toyota_rav4_tss2.dbc"))), ref_pt(parse_dbc_file(pt.string())),
      ref_adas(parse_dbc_file(adas.string()));
  auto reader = open_log_reader(d / "plant.log");
  std::size_t compared = 0, lead_seen = 0;
  while (auto f = reader->next()) {
    const Codec& ref = f->id >= 0x180 && f->id <= 0x18F ? ref_adas : ref_pt;
    std::map<std::string, double> theirs;
    for (const auto& v : ref.decode(*f)) theirs[v.signal->name] = v.value;
    for (const auto& v : ours.decode(*f)) {
      ASSERT_EQ(theirs.at(v.signal->name), v.value) << v.signal->name;
      if (v.signal->name == "LEAD_DISTANCE" && v.raw != 252) ++lead_seen;
      ++compared;
    }
  }
  EXPECT_GT(compared, 90000u);  // 30 s: about 18,000 frames of 1 to 7 signals
  EXPECT_GT(lead_seen, 100u) << "the pilot car is ahead in i24_morning";
}

TEST(SailPlantCli, BadScenarioNamesTheKey) {
  TempDir d;
  std::ofstream(d / "bad.json") << R"({"duration_s": 10, "traffic": {"vehicels": 3}})";
  RunResult r = run(bin("sail-plant") + " --scenario " + (d / "bad.json"));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "sail-plant: " + (d / "bad.json") +
                       ": traffic.vehicels: unknown key (known here: acc_gains_file, cut_in_rate_per_min, cut_ins, driver_variation, "
                       "head, initial_gap_s, lead, model, pilot, vehicles)\n");
}

// A shipped scenario by its name, as sail-bench takes it; a name that is neither a file nor
// a shipped scenario is a usage error that lists the shipped ones.
TEST(SailPlantCli, AShippedScenarioIsTakenByName) {
  TempDir d;
  RunResult p = run(bin("sail-plant") + " --scenario step_up --duration 2 --log " + (d / "state.csv"));
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_NE(p.err.find("sail-plant: ended: scenario done after 2 s"), std::string::npos) << p.err;
  ASSERT_TRUE(fs::exists(d / "state.csv"));
  // The state log is lockstep's plant.csv format, every number to its double's last digit
  // (a report rebuilt from a processes, vm or hil run is not rounded to millimetres).
  std::istringstream state(slurp(d / "state.csv"));
  std::string header, row;
  std::getline(state, header);
  std::getline(state, row);
  EXPECT_EQ(header,
            "t_s,mile_marker,s_m,v_mps,a_mps2,cmd_mps2,cruise,set_speed_mps,driver,lead_gap_m,lead_speed_mps,pilot_v_mps,"
            "lead_distance_can,fault");
  const std::string mile_marker = row.substr(row.find(',') + 1, row.find(',', row.find(',') + 1) - row.find(',') - 1);
  EXPECT_GT(mile_marker.size() - mile_marker.find('.'), 10u) << row;
  // A folder of the scenario's name (sail-bench run step_up --out step_up makes one) is
  // not taken for the scenario file.
  fs::create_directory(d / "step_up");
  RunResult folder = run("cd " + d.path.string() + " && " + bin("sail-plant") + " --scenario step_up --duration 1");
  EXPECT_EQ(folder.status, 0) << folder.err;
  RunResult bad = run(bin("sail-plant") + " --scenario step_upp");
  EXPECT_EQ(bad.status, 2);
  const std::string expected = "--scenario: no scenario step_upp (neither a file nor one of " + source("vehicle_model/scenarios") + ": ";
  EXPECT_EQ(bad.err.rfind(expected, 0), 0u) << bad.err;
  EXPECT_NE(bad.err.find(", i24_morning, "), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find(", step_up)\nRun with --help for more information.\n"), std::string::npos) << bad.err;
}

// Real time on a real transport: sail-plant on udp:// with a sail-can recorder on the
// other end, GPS written as NMEA. Bounds are loose: wall-clock timing on a shared
// machine (the exact rates are checked in simulated time above).
TEST(SailPlantCli, RealTimeOverUdpWithNmea) {
  TempDir d;
  int base = 20000 + static_cast<int>(getpid() % 20000);
  std::string plant_uri = "udp://127.0.0.1:" + std::to_string(base) + "?peer=127.0.0.1:" + std::to_string(base + 1);
  std::string rec_uri = "udp://127.0.0.1:" + std::to_string(base + 1) + "?peer=127.0.0.1:" + std::to_string(base);
  // Built piece by piece: GCC 12 warns (-Wrestrict, a false positive) on one long '+' chain.
  std::string cmd = "(";
  cmd.append(bin("sail-can")).append(" record --bus '").append(rec_uri).append("' --duration 4 -o ").append(d / "rt.log");
  cmd.append(" & sleep 0.5; ").append(bin("sail-plant")).append(" --realtime --bus '").append(plant_uri);
  cmd.append("' --gps file:").append(d / "gps.nmea").append(" --scenario ");
  cmd.append(source("vehicle_model/scenarios/step_up.json")).append(" --duration 2; wait)");
  RunResult r = run(cmd);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("in real time"), std::string::npos) << r.err;
  auto reader = open_log_reader(d / "rt.log");
  std::map<std::uint32_t, int> counts;
  while (auto f = reader->next()) ++counts[f->id];
  EXPECT_GT(counts[0xB4], 70);   // SPEED at 50 Hz for 2 s: 100
  EXPECT_LE(counts[0xB4], 101);
  EXPECT_GT(counts[0xAA], 120);  // WHEEL_SPEEDS at 83 Hz: 167
  std::string nmea = slurp(d / "gps.nmea");
  std::size_t rmc = 0;
  for (std::size_t p = nmea.find("$GPRMC"); p != std::string::npos; p = nmea.find("$GPRMC", p + 1)) ++rmc;
  EXPECT_GE(rmc, 19u);  // 10 Hz for 2 s
  EXPECT_LE(rmc, 21u);
}
