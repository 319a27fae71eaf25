// sail-can for pandas, PlotJuggler and can-utils users: decoded CSV with units and numbers,
// --signals and --resample, candump's filters on decode and record, canplayer's bus
// mapping on replay, check against the DBC's cycle times, and what convert repaired.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace sail::test;

namespace {
const std::string kRav4 = source("dbc/toyota_rav4_tss2.dbc");
const std::string kFw = source("dbc/sail_firmware.dbc");

RunResult sail_can(const std::string& args) { return run(bin("sail-can") + " " + args); }

// SPEED 100 km/h on can0, the firmware's state (MODE 2 = vsl), SPEED 80 km/h on can1 and an
// id neither DBC knows.
void write_two_bus_log(const std::string& path) {
  std::ofstream log(path);
  log << "(1.000000) can0 0B4#0000000000271000\n"
      << "(1.010000) can0 6F0#0200000000000000\n"
      << "(1.020000) can1 0B4#00000000001F4000\n"
      << "(1.030000) can0 123#00\n";
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

// A free UDP port on the loopback: bound, noted, released.
int free_udp_port() {
  int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}
}  // namespace

TEST(SailCanDecodeCsv, OnlyTheLogsMessagesWithUnitsAndNumbers) {
  TempDir d;
  write_two_bus_log(d / "bus.log");
  RunResult r = sail_can("decode --format csv --dbc " + kRav4 + " --dbc " + kFw + " " + (d / "bus.log"));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string header = first_line(r.out);
  // SPEED and SAIL_FW_STATE occur; no other message of the two DBCs gets a column.
  EXPECT_EQ(header.rfind("t,SPEED.ENCODER,SPEED.SPEED [km/h],SPEED.CHECKSUM,SAIL_FW_STATE.MODE,", 0), 0u) << header;
  EXPECT_NE(header.find(",SAIL_FW_STATE.POSTED_MPH [mph],SAIL_FW_STATE.MILE_MARKER [mi],SAIL_FW_STATE.CHECKSUM"),
            std::string::npos)
      << header;
  EXPECT_EQ(header.find("ACC_CONTROL"), std::string::npos) << header;
  EXPECT_EQ(header.find("SAIL_FW_SPEED"), std::string::npos) << header;
  // MODE is a number (2), not its label, unless --labels.
  std::string rows = r.out.substr(header.size() + 1);
  EXPECT_EQ(rows.substr(0, rows.find('\n')).rfind("1.000000,0,100,0,,", 0), 0u) << rows;
  std::string second = rows.substr(rows.find('\n') + 1);
  EXPECT_EQ(first_line(second), "1.010000,,,,2,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0");
  EXPECT_EQ(r.err, "sail-can: decoded 3 frames; skipped 1 not in the DBC, 0 shorter than their message\n");
  RunResult labels = sail_can("decode --format csv --labels --dbc " + kRav4 + " --dbc " + kFw + " " + (d / "bus.log"));
  ASSERT_EQ(labels.status, 0) << labels.err;
  EXPECT_NE(labels.out.find("\n1.010000,,,,vsl,"), std::string::npos) << labels.out;
  // A log with no frame of the DBCs' messages: the time column alone, not every column.
  {
    std::ofstream log(d / "none.log");
    log << "(1.000000) can0 123#00\n";
  }
  RunResult none = sail_can("decode --format csv --dbc " + kRav4 + " " + (d / "none.log"));
  ASSERT_EQ(none.status, 0) << none.err;
  EXPECT_EQ(none.out, "t\n");
  // --all-messages: the DBC's every signal, as before, in one streaming pass.
  RunResult all = sail_can("decode --format csv --all-messages --dbc " + kRav4 + " " + (d / "bus.log"));
  ASSERT_EQ(all.status, 0) << all.err;
  EXPECT_NE(first_line(all.out).find(",ACC_CONTROL.ACCEL_CMD [m/s^2],"), std::string::npos);
}

TEST(SailCanDecodeCsv, SignalsPickColumnsAndResampleHoldsTheLatestValue) {
  TempDir d;
  write_two_bus_log(d / "bus.log");
  RunResult r = sail_can("decode --format csv --signals 'SPEED.SPEED,*MODE' --resample 0.01 --dbc " + kRav4 +
                         " --dbc " + kFw + " " + (d / "bus.log"));
  ASSERT_EQ(r.status, 0) << r.err;
  // A row every 10 ms from the first frame, each holding what came at or before its time.
  EXPECT_EQ(r.out,
            "t,SPEED.SPEED [km/h],SAIL_FW_STATE.MODE\n"
            "1.000000,100,\n"
            "1.010000,100,2\n"
            "1.020000,80,2\n");
  // The same selection in JSON lines.
  RunResult j = sail_can("decode --signals 'SPEED.SPEED,*MODE' --dbc " + kRav4 + " --dbc " + kFw + " " + (d / "bus.log"));
  ASSERT_EQ(j.status, 0) << j.err;
  EXPECT_EQ(first_line(j.out), R"({"t": 1.000000, "bus": "can0", "id": 180, "name": "SPEED", "signals": {"SPEED": 100}})");
  RunResult none = sail_can("decode --format csv --signals 'SPEED.SPEED,NO_SUCH*' --dbc " + kRav4 + " " + (d / "bus.log"));
  EXPECT_EQ(none.status, 2);
  EXPECT_EQ(none.err, "sail-can: --signals: no signal matches 'NO_SUCH*' in " + kRav4 + "\n");
  RunResult bad = sail_can("decode --format jsonl --resample 0.1 --dbc " + kRav4 + " " + (d / "bus.log"));
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.err, "sail-can: --resample, --fill, --labels and --all-messages are for --format csv\n");
}

// Acceptance: a bench bus.log with both DBCs loads with Python's csv module into numeric
// columns whose headers carry the units.
TEST(SailCanDecodeCsv, ABenchBusLogLoadsInPythonAsNumbers) {
  if (std::system("/usr/bin/python3 -c 'import csv' 2>/dev/null") != 0) GTEST_SKIP() << "/usr/bin/python3 is absent";
  TempDir d;
  RunResult bench = run(bin("sail-bench") + " run step_up --duration 10 --out " + (d / "run"));
  ASSERT_EQ(bench.status, 0) << bench.err;
  RunResult r = sail_can("decode --format csv --dbc " + kRav4 + " --dbc " + kFw + " " + (d / "run/bus.log") + " -o " +
                         (d / "bus.csv"));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string script = d / "load.py";
  {
    std::ofstream py(script);
    py << "import csv, sys\n"
          "rows = list(csv.DictReader(open(sys.argv[1], newline='')))\n"
          "cells = 0\n"
          "for row in rows:\n"
          "    for k, v in row.items():\n"
          "        if v != '':\n"
          "            float(v)\n"
          "            cells += 1\n"
          "cols = list(rows[0].keys())\n"
          "print(len(rows), len(cols), cells > len(rows))\n"
          "for c in ('SPEED.SPEED [km/h]', 'ACC_CONTROL.ACCEL_CMD [m/s^2]', 'SAIL_FW_STATE.POSTED_MPH [mph]',\n"
          "          'SAIL_FW_STATE.MODE'):\n"
          "    print(c, c in cols)\n";
  }
  RunResult py = run("/usr/bin/python3 " + script + " " + (d / "bus.csv"));
  ASSERT_EQ(py.status, 0) << py.err;
  // 10 s of the bench's bus: every frame of the two DBCs is a row.
  RunResult lines = run("wc -l " + (d / "run/bus.log"));
  const std::string frames = std::to_string(std::stoul(lines.out));
  EXPECT_EQ(py.out, frames + " 177 True\n"
                    "SPEED.SPEED [km/h] True\n"
                    "ACC_CONTROL.ACCEL_CMD [m/s^2] True\n"
                    "SAIL_FW_STATE.POSTED_MPH [mph] True\n"
                    "SAIL_FW_STATE.MODE True\n");
}

TEST(SailCanFilters, DecodeTakesCandumpFilters) {
  TempDir d;
  write_two_bus_log(d / "bus.log");
  const std::string dbcs = " --dbc " + kRav4 + " --dbc " + kFw + " --format text ";
  // "can1,0B4:7FF": can1's SPEED only.
  RunResult one = sail_can("decode" + dbcs + "--filter can1,0B4:7FF " + (d / "bus.log"));
  ASSERT_EQ(one.status, 0) << one.err;
  EXPECT_EQ(one.out, "1.020000 can1 SPEED(0x0B4): ENCODER=0 SPEED=80 km/h CHECKSUM=0\n");
  EXPECT_EQ(one.err, "sail-can: --filter left out 3 frames\n");
  // "0B4~7FF": everything but SPEED, on every bus; two --filter pass the union.
  RunResult inv = sail_can("decode" + dbcs + "--filter 0B4~7FF " + (d / "bus.log"));
  ASSERT_EQ(inv.status, 0) << inv.err;
  EXPECT_EQ(inv.out.rfind("1.010000 can0 SAIL_FW_STATE(0x6F0): MODE=vsl ", 0), 0u) << inv.out;
  EXPECT_EQ(std::count(inv.out.begin(), inv.out.end(), '\n'), 1);
  RunResult both = sail_can("decode" + dbcs + "--filter can0,0B4:7FF --filter 6F0:7FF " + (d / "bus.log"));
  EXPECT_EQ(std::count(both.out.begin(), both.out.end(), '\n'), 2) << both.out;
  RunResult bad = sail_can("decode" + dbcs + "--filter can0,XYZ:7FF " + (d / "bus.log"));
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.err,
            "sail-can: --filter 'can0,XYZ:7FF': bad filter 'XYZ:7FF': ID 'XYZ' is not 1-8 hex digits; expected "
            "ID:MASK or ID~MASK in hex as candump -f takes them (e.g. 343:7FF, 18DAF110:1FFFFFFF, 123:C00007FF)\n");
  RunResult bare = sail_can("decode" + dbcs + "--filter can0 " + (d / "bus.log"));
  EXPECT_EQ(bare.status, 2);
  EXPECT_EQ(bare.err, "sail-can: --filter 'can0': no ID:MASK or ID~MASK filter after the bus name\n");
}

// canplayer's DEST=SRC on replay, candump's filters on record: can0's frames of the log go
// to a UDP bus, can1's are skipped, and the recorder keeps SPEED and the firmware's state.
TEST(SailCanFilters, ReplayMapsBusesAndRecordFilters) {
  TempDir d;
  {
    std::ofstream log(d / "two.log");
    for (int i = 0; i < 20; ++i) {
      char t[32];
      std::snprintf(t, sizeof t, "(%d.%06d)", 1 + i / 100, (i % 100) * 10000);
      log << t << " can0 0B4#0000000000271000\n"
          << t << " can1 0B4#00000000001F4000\n"
          << t << " can0 343#0000000000000000\n"
          << t << " can0 6F0#0200000000000000\n";
    }
  }
  const int a = free_udp_port(), b = free_udp_port();
  const std::string rec_uri = "'udp://127.0.0.1:" + std::to_string(a) + "?peer=127.0.0.1:" + std::to_string(b) + "'";
  const std::string play_uri = "udp://127.0.0.1:" + std::to_string(b) + "?peer=127.0.0.1:" + std::to_string(a);
  std::string cmd = "(";
  cmd.append(bin("sail-can")).append(" record --bus ").append(rec_uri).append(" --filter 0B4:7FF,6F0:7FF --duration 2.5 -o ");
  cmd.append(d / "rec.log").append(" & sleep 0.7; ").append(bin("sail-can")).append(" replay --map '");
  cmd.append(play_uri).append("=can0' ").append(d / "two.log").append("; wait)");
  RunResult r = run(cmd);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("sail-can: replayed 60 frames to " + play_uri + "\n"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sail-can: skipped 20 frames of log bus can1: no --map for it and no --bus\n"), std::string::npos)
      << r.err;
  std::ifstream rec(d / "rec.log");
  std::string line;
  int speed = 0, state = 0, other = 0;
  while (std::getline(rec, line)) {
    if (line.find(" 0B4#0000000000271000") != std::string::npos) ++speed;
    else if (line.find(" 6F0#") != std::string::npos) ++state;
    else ++other;
  }
  EXPECT_EQ(speed, 20);
  EXPECT_EQ(state, 20);
  EXPECT_EQ(other, 0);
  RunResult nomap = sail_can("replay --map vcan0 " + (d / "two.log"));
  EXPECT_EQ(nomap.status, 2);
  EXPECT_EQ(nomap.err, "sail-can: --map 'vcan0': expected DEST=SRC, e.g. vcan0=can0 (frames logged on can0 go to vcan0)\n");
}

TEST(SailCanCheck, FlagsRatesOffTheDbcCycleAndListsMissingMessages) {
  TempDir d;
  {
    std::ofstream dbc(d / "c.dbc");
    dbc << "VERSION \"\"\n"
           "BO_ 256 FAST: 1 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n"
           "BO_ 257 GONE: 1 X\n SG_ B : 0|8@1+ (1,0) [0|0] \"\" X\n"
           "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 10000;\n"
           "BA_ \"GenMsgCycleTime\" BO_ 256 10;\n"
           "BA_ \"GenMsgCycleTime\" BO_ 257 100;\n";
    std::ofstream log(d / "c.log");
    for (int i = 0; i < 5; ++i) {  // every 20 ms
      char line[40];
      std::snprintf(line, sizeof line, "(1.%03d000) can0 100#01\n", 20 * i);
      log << line;
    }
  }
  RunResult r = sail_can("check --missing --dbc " + (d / "c.dbc") + " " + (d / "c.log"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("FAST                                5"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" - slow x2.00\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("GONE                                0   (missing from the log: id 0x101, DBC cycle 100 ms)\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("sail-can: check failed: off its DBC cycle time by more than 50%: FAST: mean period 20.000 ms, "
                       "DBC cycle 10 ms\n"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("sail-can: check failed: 1 DBC message(s) missing from the log: GONE\n"), std::string::npos) << r.err;
  // A wider tolerance, and no --missing: the log passes.
  RunResult ok = sail_can("check --cycle-tolerance 1.5 --dbc " + (d / "c.dbc") + " " + (d / "c.log"));
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_NE(ok.out.find(" - ok\n"), std::string::npos) << ok.out;
}

TEST(SailCanConvert, SaysWhatItRepaired) {
  TempDir d;
  {
    std::ofstream csv(d / "p.csv");
    csv << "Time,Bus,MessageID,Message,MessageLength\n1,0,180,0102,2\n1,0,180,5,2\n";
  }
  RunResult r = sail_can("convert " + (d / "p.csv") + " " + (d / "p.log"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "sail-can: warning: " + (d / "p.csv") +
                       ":3: Message '5' repaired: 1 hex digits for MessageLength 2, read as 0005 (a spreadsheet "
                       "dropped its leading zeros)\n"
                       "sail-can: " + (d / "p.csv") +
                       ": 2 frames read, 0 bad line(s) skipped, 1 repaired (1 libpanda payload(s) given leading zeros "
                       "a spreadsheet dropped, each line named above), 0 non-frame event(s) skipped\n"
                       "sail-can: converted 2 frames\n");
}
