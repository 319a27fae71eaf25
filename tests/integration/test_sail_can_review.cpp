// sail-can on what it cannot judge or must refuse (issue 17): gen's period range, check
// failing with a line per reason instead of "ok", convert's and record's drop counts.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <future>
#include <string>
#include <thread>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace sail::test;

namespace {

// One 2-byte message M (0x100) at 10 ms, no checksum or counter: frames check clean.
std::string small_dbc(const std::string& cycle = "10", const std::string& extra = "") {
  return "VERSION \"\"\nNS_ :\nBS_:\nBU_: A\n"
         "BO_ 256 M: 2 A\n SG_ S : 0|16@1+ (1,0) [0|0] \"\" A\n" +
         extra +
         "BA_DEF_ BO_ \"GenMsgCycleTime\" FLOAT 0 1e20;\n"
         "BA_ \"GenMsgCycleTime\" BO_ 256 " +
         cycle + ";\n";
}

std::string write(const fs::path& p, const std::string& content) {
  std::ofstream(p, std::ios::binary) << content;
  return p.string();
}

RunResult sail_can(const std::string& args) { return run(bin("sail-can") + " " + args); }

const char* kRange = "is out of range: expected 0.001 (1 us) to 86400000 (1 day) ms\n";

}  // namespace

TEST(SailCanReview, GenRefusesADefaultCycleThatWouldNotAdvance) {
  TempDir d;
  // No GenMsgCycleTime: the default cycle is used, and checked before anything runs.
  std::string dbc = write(d / "m.dbc", "VERSION \"\"\nNS_ :\nBS_:\nBU_: A\nBO_ 256 M: 2 A\n SG_ S : 0|16@1+ (1,0) [0|0] \"\" A\n");
  for (const char* v : {"0", "-5", "nan", "1e-7", "1e18"}) {
    RunResult r = sail_can("gen --dbc " + dbc + " --count 3 --default-cycle-ms " + v + " -o " + (d / "g.log"));
    EXPECT_EQ(r.status, 2) << v;
    std::string shown = std::string(v) == "1e-7" ? "1e-07" : std::string(v) == "1e18" ? "1e+18" : v;
    EXPECT_EQ(r.err, "sail-can: --default-cycle-ms: " + shown + " " + kRange) << v;
  }
  RunResult ok = sail_can("gen --dbc " + dbc + " --count 3 --default-cycle-ms 0.001 -o " + (d / "g.log"));
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_EQ(ok.err, "sail-can: generated 3 frames to " + (d / "g.log") + "\n");
}

TEST(SailCanReview, GenNamesTheDbcMessageWhoseCycleIsOutOfRange) {
  TempDir d;
  for (const char* v : {"0.0000001", "1e18"}) {
    std::string dbc = write(d / "m.dbc", small_dbc(v));
    RunResult r = sail_can("gen --dbc " + dbc + " --count 3 -o " + (d / "g.log"));
    EXPECT_EQ(r.status, 1) << v;
    std::string shown = std::string(v) == "1e18" ? "1e+18" : "1e-07";
    EXPECT_EQ(r.err, "sail-can: " + dbc + ": message M: GenMsgCycleTime " + shown + " ms " + kRange) << v;
  }
  RunResult dur = sail_can("gen --dbc " + write(d / "ok.dbc", small_dbc()) + " --duration 1e300 -o " + (d / "g.log"));
  EXPECT_EQ(dur.status, 2);
  EXPECT_EQ(dur.err, "sail-can: --duration: 1e+300 is out of range: expected 0 to 3155760000 s\n");
}

namespace {
// The three count lines check prints on stderr.
std::string counts(const std::string& log, const std::string& dbc, const std::string& frames, const std::string& lines,
                   const std::string& dbc_counts = "0 warning(s), 0 unsupported statement(s) skipped") {
  return "sail-can: " + log + ": frames: " + frames + "\nsail-can: " + log + ": lines: " + lines + "\nsail-can: " + dbc +
         ": " + dbc_counts + "\n";
}
}  // namespace

TEST(SailCanReview, CheckPassesACleanLogStampedFromZeroAndPrintsTheCounts) {
  TempDir d;
  std::string dbc = write(d / "m.dbc", small_dbc());
  // Relative stamps start at 0.0: that first frame is a frame, not "unset".
  std::string log = write(d / "z.log",
                          "(0.000000) can0 100#0100\n(0.010000) can0 100#0200\n(0.020000) can0 100#0300\n");
  RunResult r = sail_can("check --dbc " + dbc + " " + log);
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_EQ(r.err, counts(log, dbc, "3 read, 3 of DBC messages, 0 of ids not in the DBC, 0 faulty",
                          "3 read, 0 bad, 0 repaired, 0 non-frame events skipped, 0 other skipped"));
  // stdout stays the table alone.
  EXPECT_EQ(r.out.substr(r.out.find('\n') + 1),
            "M                                   3    150.00    10.000        10     0.000      0      0      0      - -\n");  // cycle: 2 periods are too few to judge
}

TEST(SailCanReview, CheckFailsOnALogWithNothingToJudge) {
  TempDir d;
  std::string dbc = write(d / "m.dbc", small_dbc());
  std::string e = write(d / "e.log", "");
  RunResult empty = sail_can("check --dbc " + dbc + " " + e);
  EXPECT_EQ(empty.status, 1);
  EXPECT_EQ(empty.err, counts(e, dbc, "0 read, 0 of DBC messages, 0 of ids not in the DBC, 0 faulty",
                              "0 read, 0 bad, 0 repaired, 0 non-frame events skipped, 0 other skipped") +
                           "sail-can: check failed: no frames in the log: nothing was checked\n");
  std::string o = write(d / "o.log", "(1.000000) can0 200#01\n");
  RunResult other = sail_can("check --dbc " + dbc + " " + o);
  EXPECT_EQ(other.status, 1);
  EXPECT_EQ(other.err, counts(o, dbc, "1 read, 0 of DBC messages, 1 of ids not in the DBC, 0 faulty",
                              "1 read, 0 bad, 0 repaired, 0 non-frame events skipped, 0 other skipped") +
                           "sail-can: check failed: no frame of a message in the DBC: nothing was checked\n");
  EXPECT_NE(other.out.find("0x200                               1   (not in the DBC)"), std::string::npos) << other.out;
}

TEST(SailCanReview, CheckFailsOnDbcWarningsAndBadRepairedOrSkippedLines) {
  TempDir d;
  // A duplicate signal is a lenient-mode warning: the DBC is not what it says.
  std::string warned = write(d / "w.dbc", small_dbc("10", "BO_ 257 N: 1 A\n SG_ X : 0|8@1+ (1,0) [0|0] \"\" A\n"
                                                          " SG_ X : 0|8@1+ (1,0) [0|0] \"\" A\n"));
  std::string log = write(d / "g.log", "(1.000000) can0 100#0100\n(1.010000) can0 100#0200\n");
  const std::string clean_frames = "2 read, 2 of DBC messages, 0 of ids not in the DBC, 0 faulty";
  RunResult w = sail_can("check --dbc " + warned + " " + log);
  EXPECT_EQ(w.status, 1);
  EXPECT_EQ(w.err, "sail-can: warning: " + warned + ":9:2: duplicate signal X in message N; the later definition is ignored\n" +
                       counts(log, warned, clean_frames, "2 read, 0 bad, 0 repaired, 0 non-frame events skipped, 0 other skipped",
                              "1 warning(s), 0 unsupported statement(s) skipped") +
                       "sail-can: check failed: 1 DBC warning(s)\n");

  std::string dbc = write(d / "m.dbc", small_dbc());
  std::string bad = write(d / "b.log", "(1.000000) can0 100#0100\n(1.010000) can0 100#0200 junk\n");
  RunResult b = sail_can("check --dbc " + dbc + " " + bad);
  EXPECT_EQ(b.status, 1);
  EXPECT_EQ(b.err, "sail-can: " + bad + ":2: expected '(seconds.micros) iface ID#DATA', unexpected 'junk' after the "
                   "data: only a ' R' or ' T' direction may follow (line skipped)\n" +
                       counts(bad, dbc, "1 read, 1 of DBC messages, 0 of ids not in the DBC, 0 faulty",
                              "2 read, 1 bad, 0 repaired, 0 non-frame events skipped, 0 other skipped") +
                       "sail-can: check failed: 1 bad line(s) skipped\n");

  // A payload a spreadsheet took for a number: read, but named and failing.
  std::string panda = write(d / "p.csv", "Time,Bus,MessageID,Message,MessageLength\n1.0,0,256,0100,2\n1.01,0,256,200,2\n");
  RunResult p = sail_can("check --dbc " + dbc + " " + panda);
  EXPECT_EQ(p.status, 1);
  EXPECT_EQ(p.err, "sail-can: warning: " + panda + ":3: Message '200' repaired: 3 hex digits for MessageLength 2, "
                   "read as 0200 (a spreadsheet dropped its leading zeros)\n" +
                       counts(panda, dbc, clean_frames, "3 read, 0 bad, 1 repaired, 0 non-frame events skipped, 1 other skipped") +
                       "sail-can: check failed: 1 repaired line(s): 1 libpanda payload(s) given leading zeros a "
                       "spreadsheet dropped\n");

  std::string asc = write(d / "a.asc", "date Fri Jul 10 06:17:32 2015\nbase hex  timestamps absolute\n"
                                       "   0.000000 1  100             Rx   d 2 01 00\n"
                                       "   0.005000 1  ErrorFrame\n"
                                       "   0.010000 1  100             Rx   d 2 02 00\n");
  RunResult a = sail_can("check --dbc " + dbc + " " + asc);
  EXPECT_EQ(a.status, 1);
  EXPECT_EQ(a.err, counts(asc, dbc, clean_frames, "5 read, 0 bad, 0 repaired, 1 non-frame events skipped, 2 other skipped") +
                       "sail-can: check failed: 1 non-frame event(s) skipped (error frames, statistics, status)\n");
}

TEST(SailCanReview, CheckNotesUnsupportedDbcStatementsWithoutFailing) {
  TempDir d;
  std::string dbc = write(d / "m.dbc", small_dbc("10", "SIG_GROUP_ 256 G 1 : S;\nSIG_GROUP_ 256 H 1 : S;\n"));
  std::string log = write(d / "g.log", "(1.000000) can0 100#0100\n(1.010000) can0 100#0200\n");
  const std::string expected =
      "sail-can: note: " + dbc + ": 2 SIG_GROUP_ statement(s) skipped (not supported), the first at " + dbc + ":7:1\n" +
      counts(log, dbc, "2 read, 2 of DBC messages, 0 of ids not in the DBC, 0 faulty",
             "2 read, 0 bad, 0 repaired, 0 non-frame events skipped, 0 other skipped",
             "0 warning(s), 2 unsupported statement(s) skipped");
  RunResult r = sail_can("check --dbc " + dbc + " " + log);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, expected);
  RunResult strict = sail_can("check --strict --dbc " + dbc + " " + log);
  EXPECT_EQ(strict.status, 0) << "SIG_GROUP_ is standard: --strict reads past it too\n" << strict.err;
  EXPECT_EQ(strict.err, expected);
}

TEST(SailCanReview, ConvertToDecodedCsvCountsWhatItLeavesOut) {
  TempDir d;
  std::string dbc = write(d / "m.dbc", small_dbc());
  std::string log = write(d / "g.log", "(1.000000) can0 100#0100\n(1.010000) can0 200#01\n(1.020000) can0 100#02\n");
  RunResult r = sail_can("convert --dbc " + dbc + " --to csv " + log + " " + (d / "out.csv"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "sail-can: 2 frame(s) could not be written in csv format: 1 not in the DBC, 1 shorter than its message\n"
                   "sail-can: converted 1 of 3 frames (2 left out)\n");
  EXPECT_EQ(slurp(d / "out.csv"), "t,M.S\n1.000000,1\n");
}

TEST(SailCanReview, RecordReportsMalformedDatagramsAndTransportLosses) {
  TempDir d;
  // Our end listens on a fixed port; a raw socket plays a broken cannelloni peer.
  int sock = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(sock, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(sock, reinterpret_cast<sockaddr*>(&local), sizeof local), 0);
  socklen_t len = sizeof local;
  ::getsockname(sock, reinterpret_cast<sockaddr*>(&local), &len);
  const int peer_port = ntohs(local.sin_port);
  // A free port for the recorder: bind one, note it, release it.
  int probe = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in rec{};
  rec.sin_family = AF_INET;
  rec.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(probe, reinterpret_cast<sockaddr*>(&rec), sizeof rec);
  len = sizeof rec;
  ::getsockname(probe, reinterpret_cast<sockaddr*>(&rec), &len);
  ::close(probe);
  const std::string uri = "'udp://127.0.0.1:" + std::to_string(ntohs(rec.sin_port)) +
                          "?peer=127.0.0.1:" + std::to_string(peer_port) + "'";
  auto recorder = std::async(std::launch::async, [&] {
    return sail_can("record --bus " + uri + " --duration 1.5 -o " + (d / "r.log"));
  });
  // Junk until the recorder ends: datagrams before it binds are lost, so how many it
  // saw is read from its report, which must hold at least one.
  const unsigned char junk[] = {0xFF, 0x00, 0x01};
  while (recorder.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready)
    ::sendto(sock, junk, sizeof junk, 0, reinterpret_cast<sockaddr*>(&rec), sizeof rec);
  RunResult r = recorder.get();
  ::close(sock);
  EXPECT_EQ(r.status, 0) << r.err;
  const std::string lost = "sail-can: 0 frame(s) lost in transport (sequence gaps), ";
  auto at = r.err.find(lost);
  ASSERT_NE(at, std::string::npos) << r.err;
  const unsigned long malformed = std::stoul(r.err.substr(at + lost.size()));
  EXPECT_GE(malformed, 1u) << r.err;
  EXPECT_EQ(r.err, "sail-can: recorded 0 frames from udp://127.0.0.1:" + std::to_string(ntohs(rec.sin_port)) +
                       "?peer=127.0.0.1:" + std::to_string(peer_port) + "\n" + lost + std::to_string(malformed) +
                       " malformed datagram(s), 0 frame(s) left out that candump cannot hold\n");
}
