// sail-can as a user runs it: exact output, exit codes, errors on stderr.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/log.hpp"

namespace fs = std::filesystem;
using namespace sail::can;
using namespace sail::test;

namespace {
const std::string kDbc = source("dbc/toyota_rav4_tss2.dbc");
const std::string kDrive = shared("data/drives/rav4_speed_libpanda.csv");

std::size_t count_lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

std::vector<Frame> read_all(const std::string& path) {
  std::vector<Frame> out;
  auto r = open_log_reader(path);
  while (auto f = r->next()) out.push_back(*f);
  return out;
}
}  // namespace

TEST(SailCanCli, DecodesTheRealRav4DriveToJsonLines) {
  if (!fs::exists(kDrive)) GTEST_SKIP() << kDrive << " is absent";
  RunResult r = run(bin("sail-can") + " decode --dbc " + kDbc + " " + kDrive);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count_lines(r.out), 947u);
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')),
            R"({"t": 1580765128.000000, "bus": "can0", "id": 180, "name": "SPEED", "signals": {"ENCODER": 221, "SPEED": 14.06, "CHECKSUM": 28}})");
  EXPECT_NE(r.err.find("rav4_speed_libpanda.csv:141: "), std::string::npos) << r.err;
  for (std::size_t pos = 0, n = 0; n < 947; ++n) {
    auto end = r.out.find('\n', pos);
    auto j = nlohmann::json::parse(r.out.substr(pos, end - pos));
    ASSERT_EQ(j["name"], "SPEED");
    pos = end + 1;
  }
}

TEST(SailCanCli, StrictModeRefusesTheDamagedLine) {
  if (!fs::exists(kDrive)) GTEST_SKIP() << kDrive << " is absent";
  RunResult r = run(bin("sail-can") + " decode --strict --dbc " + kDbc + " " + kDrive);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("rav4_speed_libpanda.csv:141: "), std::string::npos) << r.err;
}

TEST(SailCanCli, CheckFindsNoChecksumFailureInTheRealDrive) {
  if (!fs::exists(kDrive)) GTEST_SKIP() << kDrive << " is absent";
  RunResult r = run(bin("sail-can") + " check --dbc " + kDbc + " " + kDrive);
  EXPECT_EQ(r.status, 1) << "the damaged line makes check fail";
  std::istringstream lines(r.out);
  std::string line;
  bool found = false;
  while (std::getline(lines, line)) {
    if (line.rfind("SPEED ", 0) != 0) continue;
    std::istringstream f(line);
    std::string name, period, dbc_ms, jitter, scheme;
    unsigned long long count, len, cksum, counter;
    double rate;
    f >> name >> count >> rate >> period >> dbc_ms >> jitter >> len >> cksum >> counter >> scheme;
    EXPECT_EQ(count, 947u);
    EXPECT_EQ(len, 0u);
    EXPECT_EQ(cksum, 0u);
    EXPECT_EQ(scheme, "toyota");
    found = true;
  }
  EXPECT_TRUE(found) << r.out;
}

TEST(SailCanCli, ConvertToCandumpAndBackIsLossless) {
  if (!fs::exists(kDrive)) GTEST_SKIP() << kDrive << " is absent";
  TempDir d;
  ASSERT_EQ(run(bin("sail-can") + " convert " + kDrive + " " + (d / "drive.log")).status, 0);
  ASSERT_EQ(run(bin("sail-can") + " convert " + (d / "drive.log") + " " + (d / "back.csv")).status, 0);
  auto original = read_all(kDrive), candump = read_all(d / "drive.log"), back = read_all(d / "back.csv");
  ASSERT_EQ(original.size(), 947u);
  ASSERT_EQ(candump.size(), 947u);
  ASSERT_EQ(back.size(), 947u);
  for (std::size_t i = 0; i < original.size(); ++i) {
    EXPECT_EQ(candump[i], original[i]) << i;
    EXPECT_EQ(back[i], original[i]) << i;
  }
  EXPECT_EQ(to_cansend(candump[0]), "0B4#00000000DD057E1C");
}

TEST(SailCanCli, JsonLinesRoundTripEveryBit) {
  // Generated traffic -> jsonl -> re-encode from the printed numbers: identical frames,
  // so every printed value reads back exactly.
  TempDir d;
  ASSERT_EQ(run(bin("sail-can") + " gen --dbc " + kDbc + " --count 3000 --seed 9 -o " + (d / "g.log")).status, 0);
  RunResult r = run(bin("sail-can") + " decode --no-choices --dbc " + kDbc + " " + (d / "g.log"));
  ASSERT_EQ(r.status, 0) << r.err;
  Codec codec(parse_dbc_file(kDbc));
  auto frames = read_all(d / "g.log");
  ASSERT_EQ(frames.size(), 3000u);
  std::istringstream lines(r.out);
  std::string line;
  std::size_t i = 0;
  for (; std::getline(lines, line); ++i) {
    auto j = nlohmann::json::parse(line);
    std::map<std::string, SignalInput> values;
    for (auto& [k, v] : j["signals"].items()) values[k] = v.get<double>();
    Frame f = codec.encode(std::string(j["name"]), values).frame;
    ASSERT_EQ(to_cansend(f), to_cansend(frames[i])) << line;
  }
  EXPECT_EQ(i, 3000u);
}

TEST(SailCanCli, GeneratedTrafficPassesCheckAndDecodesToWideCsv) {
  TempDir d;
  RunResult g = run(bin("sail-can") + " gen --dbc " + kDbc + " --duration 2 -o " + (d / "g.log"));
  ASSERT_EQ(g.status, 0) << g.err;
  RunResult c = run(bin("sail-can") + " check --dbc " + kDbc + " " + (d / "g.log"));
  EXPECT_EQ(c.status, 0) << c.out << c.err;
  EXPECT_NE(c.out.find("ACC_CONTROL                        61"), std::string::npos) << c.out;
  RunResult csv = run(bin("sail-can") + " decode --format csv --messages SPEED,ACC_CONTROL --dbc " + kDbc + " " + (d / "g.log"));
  ASSERT_EQ(csv.status, 0) << csv.err;
  EXPECT_EQ(csv.out.substr(0, csv.out.find('\n')),
            "t,SPEED.ENCODER,SPEED.SPEED [km/h],SPEED.CHECKSUM,ACC_CONTROL.ACCEL_CMD [m/s^2],ACC_CONTROL.ACC_MALFUNCTION,"
            "ACC_CONTROL.MINI_CAR,ACC_CONTROL.ACC_TYPE,ACC_CONTROL.CANCEL_REQ,ACC_CONTROL.PERMIT_BRAKING,"
            "ACC_CONTROL.RELEASE_STANDSTILL,ACC_CONTROL.ACCEL_CMD_ALT [m/s^2],ACC_CONTROL.CHECKSUM");
  EXPECT_EQ(count_lines(csv.out), 1u + 100u + 61u);  // header, SPEED at 50 Hz, ACC_CONTROL at 33 ms
}

TEST(SailCanCli, UsageErrorsExitTwoWithAMessage) {
  RunResult none = run(bin("sail-can"));
  EXPECT_EQ(none.status, 2);
  RunResult nodbc = run(bin("sail-can") + " decode x.log");
  EXPECT_EQ(nodbc.status, 2);
  EXPECT_NE(nodbc.err.find("--dbc is required"), std::string::npos) << nodbc.err;
  RunResult fmt = run(bin("sail-can") + " decode --dbc " + kDbc + " --format xml -");
  EXPECT_EQ(fmt.status, 2);
  EXPECT_EQ(fmt.err, "sail-can: --format must be jsonl, csv or text, got 'xml'\n");
  RunResult send = run(bin("sail-can") + " send --bus sim:x 343#0G");
  EXPECT_EQ(send.status, 2);
  EXPECT_EQ(send.err, "sail-can: bad data '0G': expected pairs of hex digits, at most 8 bytes\n");
  RunResult missing = run(bin("sail-can") + " convert /nonexistent.log out.log");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("/nonexistent.log"), std::string::npos);
  RunResult help = run(bin("sail-can") + " --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("record"), std::string::npos);
  RunResult version = run(bin("sail-can") + " --version");
  EXPECT_EQ(version.status, 0);
  EXPECT_EQ(version.out.rfind("sail-can ", 0), 0u);
}

TEST(SailCanCli, InfoListsMessagesAndCycleTimes) {
  RunResult r = run(bin("sail-can") + " info --dbc " + kDbc);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("std 0x343 (835) ACC_CONTROL: 8 bytes, cycle 33 ms, sender PI"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ACCEL_CMD"), std::string::npos);
}

TEST(SailCanCli, BadDbcIsReportedWithItsPlace) {
  fs::path bad = fs::path(SAIL_SHARED_DIR) / "data/dbc/cantools/bad_message_length.dbc";
  if (!fs::exists(bad)) GTEST_SKIP() << bad << " is absent";
  RunResult r = run(bin("sail-can") + " info --dbc " + bad.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "sail-can: " + bad.string() + ":40:16: signal Signal1 (start bit 8, 1 bits, Intel) does not fit in message Message1 of 1 byte(s)\n");
}

TEST(SailCanCli, MessagesOptionDoesNotSwallowTheLog) {
  TempDir d;
  ASSERT_EQ(run(bin("sail-can") + " gen --dbc " + kDbc + " --count 200 --messages ACC_CONTROL -o " + (d / "g.log")).status, 0);
  RunResult r = run(bin("sail-can") + " decode --dbc " + kDbc + " --format text --messages ACC_CONTROL " + (d / "g.log"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count_lines(r.out), 200u);
  EXPECT_EQ(r.out.rfind("1436509052.000000 vcan0 ACC_CONTROL(0x343): ACCEL_CMD=", 0), 0u) << r.out.substr(0, 200);
  EXPECT_EQ(r.err, "");
}

// A --messages name of the DBC that the log never carries: said on stderr, not an empty
// output without a word; the names that do occur decode as before.
TEST(SailCanCli, MessagesThatMatchNoFrameAreNamed) {
  TempDir d;
  ASSERT_EQ(run(bin("sail-can") + " gen --dbc " + kDbc + " --count 20 --messages ACC_CONTROL -o " + (d / "g.log")).status, 0);
  RunResult r = run(bin("sail-can") + " decode --dbc " + kDbc + " --format text --messages ACC_CONTROL,SPEED " + (d / "g.log"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count_lines(r.out), 20u);
  EXPECT_EQ(r.err, "sail-can: --messages SPEED: no frame of it (id 0xB4) in " + (d / "g.log") + "\n");
  RunResult none = run(bin("sail-can") + " decode --dbc " + kDbc + " --format csv --messages SPEED " + (d / "g.log"));
  ASSERT_EQ(none.status, 0) << none.err;
  EXPECT_EQ(none.err, "sail-can: --messages SPEED: no frame of it (id 0xB4) in " + (d / "g.log") + "\n");
}

// A bench bus.log needs the car's DBC and the firmware's together: --dbc twice decodes
// both; the same file twice is refused, naming both definitions of the first id.
TEST(SailCanCli, SeveralDbcsDecodeTogether) {
  TempDir d;
  const std::string fw = source("dbc/sail_firmware.dbc");
  {
    std::ofstream log(d / "bus.log");
    log << "(1.000000) can0 0B4#0000000000271000\n"   // SPEED 100 km/h (checksum not checked by decode)
        << "(1.010000) can0 6F0#0200000000000000\n";  // SAIL_FW_STATE MODE 2
  }
  RunResult r = run(bin("sail-can") + " decode --dbc " + kDbc + " --dbc " + fw + " --format text --messages SPEED,SAIL_FW_STATE " +
                    (d / "bus.log"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out,
            "1.000000 can0 SPEED(0x0B4): ENCODER=0 SPEED=100 km/h CHECKSUM=0\n"
            "1.010000 can0 SAIL_FW_STATE(0x6F0): MODE=vsl CONTROLS_ALLOWED=0 IN_CORRIDOR=0 CBF_ACTIVE=0 VSL_FRESH=0 "
            "CANCEL_REQ=0 LEAD_PRESENT=0 DIRECTION=unknown GPS_OK=0 GANTRY_ACTIVE=0 WHY_VSL=fresh GANTRY_ID=0 "
            "WHY_ENGAGE=active WHY_SETPOINT=controls_not_allowed POSTED_MPH=0 mph MILE_MARKER=0 mi CHECKSUM=0\n");
  RunResult info = run(bin("sail-can") + " info --dbc " + kDbc + " --dbc " + fw);
  ASSERT_EQ(info.status, 0) << info.err;
  EXPECT_EQ(info.out.substr(0, info.out.find('\n')), kDbc + " + " + fw + ": 27 messages, 7 nodes");
  RunResult twice = run(bin("sail-can") + " info --dbc " + fw + " --dbc " + fw);
  EXPECT_EQ(twice.status, 1);
  EXPECT_EQ(twice.err, "sail-can: " + fw + ":14:1: id 0x6F0 is defined twice: SAIL_FW_STATE (id 0x6F0) here and SAIL_FW_STATE (id 0x6F0) at " + fw + ":14:1\n");
}

// dump: what cantools dump shows. The car's ACC_CONTROL (Motorola signals: bit 7 of byte 0
// down into byte 1), and a multiplexed message whose alternatives share bits.
TEST(SailCanCli, DumpShowsLayoutSignalsAndMultiplexing) {
  RunResult r = run(bin("sail-can") + " dump --dbc " + kDbc + " ACC_CONTROL");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out,
            "ACC_CONTROL\n"
            "  id         0x343 (835), standard\n"
            "  length     8 bytes\n"
            "  cycle      33 ms\n"
            "  senders    PI\n"
            "  checksum   toyota (signal CHECKSUM, attribute SailChecksum)\n"
            "  comment    Acceleration command, 30 Hz as libpanda sends it.\n"
            "  layout     bit 7 to 0 of each byte; a letter per signal below, '.' unused, '*' shared by multiplexed signals\n"
            "              7 6 5 4 3 2 1 0\n"
            "    byte 0    A A A A A A A A\n"
            "    byte 1    A A A A A A A A\n"
            "    byte 2    D D C . . B . .\n"
            "    byte 3    G F . . . . . E\n"
            "    byte 4    . . . . . . . .\n"
            "    byte 5    H H H H H H H H\n"
            "    byte 6    . . . . . . . .\n"
            "    byte 7    I I I I I I I I\n"
            "  signals\n"
            "    A ACCEL_CMD                    7|16@0- (0.001,0) [-3.5|2] \"m/s^2\" signed\n"
            "        comment  Accepted by the car in -3.5..2.0 m/s^2 (panda safety).\n"
            "    B ACC_MALFUNCTION              18|1@0+ (1,0) [0|1] \"\" unsigned\n"
            "        choices  0 ok, 1 faulted\n"
            "    C MINI_CAR                     21|1@0+ (1,0) [0|1] \"\" unsigned\n"
            "    D ACC_TYPE                     23|2@0+ (1,0) [0|3] \"\" unsigned\n"
            "        choices  1 ok, 2 permanent low speed lockout\n"
            "    E CANCEL_REQ                   24|1@0+ (1,0) [0|1] \"\" unsigned\n"
            "    F PERMIT_BRAKING               30|1@0+ (1,0) [0|1] \"\" unsigned\n"
            "    G RELEASE_STANDSTILL           31|1@0+ (1,0) [0|1] \"\" unsigned\n"
            "    H ACCEL_CMD_ALT                47|8@0- (0.05,0) [-6.4|6.35] \"m/s^2\" signed\n"
            "    I CHECKSUM                     63|8@0+ (1,0) [0|255] \"\" unsigned\n");

  TempDir d;
  std::ofstream(d / "mux.dbc") << "VERSION \"\"\nBU_: X\nBO_ 256 MUXED: 2 X\n"
                                  " SG_ MUX M : 0|2@1+ (1,0) [0|3] \"\" X\n"
                                  " SG_ A m1 : 8|8@1+ (1,0) [0|255] \"\" X\n"
                                  " SG_ B m2 : 8|4@1+ (1,0) [0|15] \"\" X\n"
                                  " SG_ C : 2|6@1+ (1,0) [0|63] \"\" X\n";
  RunResult mux = run(bin("sail-can") + " dump --dbc " + (d / "mux.dbc"));
  ASSERT_EQ(mux.status, 0) << mux.err;
  EXPECT_EQ(mux.out,
            "MUXED\n"
            "  id         0x100 (256), standard\n"
            "  length     2 bytes\n"
            "  cycle      - (no GenMsgCycleTime)\n"
            "  senders    X\n"
            "  checksum   none\n"
            "  layout     bit 7 to 0 of each byte; a letter per signal below, '.' unused, '*' shared by multiplexed signals\n"
            "              7 6 5 4 3 2 1 0\n"
            "    byte 0    D D D D D D A A\n"
            "    byte 1    B B B B * * * *\n"
            "  signals\n"
            "    A MUX                          0|2@1+ (1,0) [0|3] \"\" unsigned multiplexer\n"
            "    B A                            8|8@1+ (1,0) [0|255] \"\" unsigned when MUX = 1\n"
            "    C B                            8|4@1+ (1,0) [0|15] \"\" unsigned when MUX = 2\n"
            "    D C                            2|6@1+ (1,0) [0|63] \"\" unsigned\n"
            "  multiplexing\n"
            "    MUX\n"
            "      = 1          A\n"
            "      = 2          B\n"
            "    always     C\n");

  RunResult bad = run(bin("sail-can") + " dump --dbc " + (d / "mux.dbc") + " NOPE");
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.err.rfind("sail-can: no message named NOPE in " + (d / "mux.dbc"), 0), 0u) << bad.err;
}

TEST(SailCanCli, ConvertsToBlfThatDecodesLikeTheOriginal) {
  TempDir d;
  const std::string sail_can = bin("sail-can");
  ASSERT_EQ(run(sail_can + " gen --dbc " + kDbc + " --count 500 --seed 3 --log-bus can0 -o " + (d / "g.log")).status, 0);
  RunResult c = run(sail_can + " convert " + (d / "g.log") + " " + (d / "g.blf"));
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_EQ(c.err, "sail-can: converted 500 frames\n");
  EXPECT_EQ(slurp(d / "g.blf").substr(0, 4), "LOGG");
  RunResult a = run(sail_can + " decode --format text --dbc " + kDbc + " " + (d / "g.log"));
  RunResult b = run(sail_can + " decode --format text --dbc " + kDbc + " " + (d / "g.blf"));
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_EQ(count_lines(b.out), 500u);
  EXPECT_EQ(b.out, a.out);
  // stdout works when it is a file, and is refused when it is a pipe.
  RunResult file = run(sail_can + " convert " + (d / "g.log") + " - --to blf");
  ASSERT_EQ(file.status, 0) << file.err;
  EXPECT_EQ(file.out, slurp(d / "g.blf"));
  RunResult pipe = run("{ { " + sail_can + " convert " + (d / "g.log") + " - --to blf 2>&1; echo \"exit $?\"; } | cat; }");
  EXPECT_EQ(pipe.out,
            "sail-can: cannot write BLF to '-': standard output is not seekable (a pipe or terminal), and BLF's file "
            "header is patched with the object count and times when the log is closed; write to a file instead (name "
            "one, or redirect stdout with '>')\nexit 1\n");
  // A cut BLF: the skipped container is named by its byte offset, not as a line.
  const std::string whole = slurp(d / "g.blf");
  std::ofstream(d / "cut.blf", std::ios::binary) << whole.substr(0, whole.size() - 10);
  RunResult cut = run(sail_can + " decode --format text --dbc " + kDbc + " " + (d / "cut.blf"));
  EXPECT_EQ(cut.status, 0) << cut.err;
  EXPECT_NE(cut.err.find("sail-can: " + (d / "cut.blf") + ": at byte 144: truncated container: its "), std::string::npos)
      << cut.err;
  EXPECT_NE(cut.err.find(" (skipped)\n"), std::string::npos) << cut.err;
  EXPECT_EQ(cut.err.find("line skipped"), std::string::npos) << cut.err;
}
