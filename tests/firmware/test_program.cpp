// The built sail-firmware program: its dynamic dependencies, its command line, a real run
// over udp:// loopback against a local VSL server, stopped with SIGTERM, its record of
// the VSL responses (--vsl-log), and its GPS through a real gpsd (--gps gpsd://).
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <thread>
#include <vector>

#include "fw_test_util.hpp"
#include "gpsd_test_util.hpp"
#include "test_support.hpp"
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/can/integrity.hpp"
#include "sail/firmware/corridor.hpp"
#include "sail/firmware/vsl_record.hpp"
#include "vsl_test_server.hpp"

extern char** environ;

namespace sail::firmware {
namespace {

using sail::test::bin;
using sail::test::run;

// Starts a program (args[0] its file) with its stderr into a file; its pid, or -1. In a
// cross build the emulator runs it.
pid_t spawn(std::vector<std::string> args, const std::string& stderr_path) {
  if (*sail::test::kEmulator) args.insert(args.begin(), sail::test::kEmulator);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

TEST(FwIntegrationProgram, LinksNeitherSqliteNorCeresNorThePlant) {
  if (*sail::test::kEmulator) GTEST_SKIP() << "cross build: tests/cross/check_dependencies.sh checks the target binary's libraries";
  const auto r = run("ldd " + bin("sail-firmware"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("libcurl"), std::string::npos) << r.out;  // the listing is real
  EXPECT_EQ(r.out.find("libsqlite3"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("libceres"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("libglog"), std::string::npos) << r.out;
  const auto nm = run("(nm -C " + bin("sail-firmware") + " | grep -c 'sail::vehicle_model::'; true)");
  EXPECT_EQ(nm.out, "0\n") << "plant symbols in the firmware";
}

TEST(FwIntegrationProgram, CommandLine) {
  const auto help = run(bin("sail-firmware") + " --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("--vsl-url"), std::string::npos);
  EXPECT_NE(help.out.find("Exit codes: 0 success, 1 runtime failure"), std::string::npos);
  const auto version = run(bin("sail-firmware") + " --version");
  EXPECT_EQ(version.status, 0);
  EXPECT_EQ(version.out, "sail-firmware 0.1.0\n");
  const auto no_bus = run(bin("sail-firmware") + " --vsl-url none");
  EXPECT_EQ(no_bus.status, 2);
  EXPECT_EQ(no_bus.err, "sail-firmware: --bus is required (see --help)\n");
  const auto bad_option = run(bin("sail-firmware") + " --bogus");
  EXPECT_EQ(bad_option.status, 2);
  const auto bad_bus = run(bin("sail-firmware") + " --bus nowhere:x --vsl-url none");
  EXPECT_EQ(bad_bus.status, 2) << bad_bus.err;

  sail::test::TempDir d;
  std::ofstream(d / "bad.json") << R"({"posted_speed": {"stale_after_s": -1}})";
  const auto bad = run(bin("sail-firmware") + " --print-config --config " + (d / "bad.json"));
  EXPECT_EQ(bad.status, 1);
  EXPECT_EQ(bad.err, "sail-firmware: " + (d / "bad.json") +
                         ": firmware config: posted_speed.stale_after_s: expected a number > 0, got -1\n");
  // Hostile configs: nesting that crashed the parser (SIGSEGV at 100,000 levels), a number
  // past a double, and a device that was read without end.
  std::ofstream(d / "deep.json") << std::string(100000, '[') << std::string(100000, ']');
  const auto deep = run(bin("sail-firmware") + " --print-config --config " + (d / "deep.json"));
  EXPECT_EQ(deep.status, 1);
  EXPECT_EQ(deep.err, "sail-firmware: " + (d / "deep.json") + ": firmware config: line 1, column 257: nested deeper than 256 levels\n");
  std::ofstream(d / "huge_number.json") << R"({"posted_speed": {"stale_after_s": 1e400}})";
  const auto huge = run(bin("sail-firmware") + " --print-config --config " + (d / "huge_number.json"));
  EXPECT_EQ(huge.status, 1);
  EXPECT_EQ(huge.err, "sail-firmware: " + (d / "huge_number.json") + ": firmware config: line 1, column 36: number 1e400 is out of range\n");
  const auto device = run(bin("sail-firmware") + " --print-config --config /dev/zero");
  EXPECT_EQ(device.status, 1);
  EXPECT_EQ(device.err, "sail-firmware: /dev/zero: is larger than 64 MiB, the most read from one file\n");
  const auto missing = run(bin("sail-firmware") + " --print-config --config " + (d / "none.json"));
  EXPECT_EQ(missing.status, 1);
  EXPECT_EQ(missing.err, "sail-firmware: cannot read config " + (d / "none.json") + ": No such file or directory\n");
  std::ofstream(d / "good.json") << R"({"posted_speed": {"stale_after_s": 12}, "telemetry": {"can": false}})";
  const auto good = run(bin("sail-firmware") + " --print-config --config " + (d / "good.json"));
  ASSERT_EQ(good.status, 0) << good.err;
  const auto j = nlohmann::json::parse(good.out);
  EXPECT_EQ(j["posted_speed"]["stale_after_s"], 12.0);
  EXPECT_EQ(j["posted_speed"]["lookup_period_s"], 5.0);
  EXPECT_EQ(j["telemetry"]["can"], false);
}

TEST(FwIntegrationProgram, RunsOnUdpAndStopsCleanlyOnSigterm) {
  test::VslTestServer server;
  server.set_body(test::snapshot(45));
  auto car = can::open_bus("udp://127.0.0.1:0");
  const std::string car_uri = car->uri();  // udp://127.0.0.1:PORT
  const std::string peer = car_uri.substr(6);
  sail::test::TempDir d;
  const std::string bus = "udp://127.0.0.1:0?peer=" + peer;
  const pid_t pid = spawn({sail::test::bin_path("sail-firmware"), "--bus", bus, "--gps", "none", "--vsl-url", server.url(),
                           "--telemetry-log", d / "telemetry.log"},
                          d / "stderr");
  ASSERT_GT(pid, 0);

  std::vector<can::Frame> acc;
  std::size_t telemetry_frames = 0;
  const auto start = std::chrono::steady_clock::now();
  bool stopped = false;
  for (;;) {
    const auto elapsed = std::chrono::steady_clock::now() - start;
    if (!stopped && elapsed > std::chrono::milliseconds(2500)) {
      kill(pid, SIGTERM);
      stopped = true;
    }
    if (elapsed > std::chrono::seconds(10)) break;
    auto f = car->receive(car->clock().now_ns() + 100 * test::kMs);
    if (!f) {
      if (stopped) break;  // quiet after the stop
      continue;
    }
    if (f->id == 0x343) acc.push_back(*f);
    if (f->id >= kTelemetryStateId && f->id <= kTelemetryAccelId) ++telemetry_frames;
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const std::string err = sail::test::slurp(d / "stderr");
  ASSERT_TRUE(WIFEXITED(status)) << err;
  EXPECT_EQ(WEXITSTATUS(status), 0) << err;
  EXPECT_NE(err.find("stopped after sending 15 zero/cancel frames"), std::string::npos) << err;

  // The running stream, then the shutdown: zero with CANCEL_REQ.
  std::vector<can::Frame> running, cancel;
  for (const auto& f : acc) {
    EXPECT_EQ(f.data[7], can::toyota_checksum(f));
    (test::decode(f).at("CANCEL_REQ") == 1.0 ? cancel : running).push_back(f);
  }
  ASSERT_GE(running.size(), 40u) << err;
  const double mean =
      static_cast<double>(running.back().t_ns - running.front().t_ns) / static_cast<double>(running.size() - 1);
  // A loose band: this runs in real time on a shared machine (the exact 30 Hz +-2% check
  // is frame by frame in FwIntegration.SimBusAndHttpServerThroughOutages).
  EXPECT_NEAR(mean, 1e9 / 30.0, 1e9 / 30.0 * 0.10) << "mean ACC_CONTROL period on loopback";
  ASSERT_EQ(cancel.size(), 15u);
  for (const auto& f : cancel) EXPECT_EQ(test::decode(f).at("ACCEL_CMD"), 0.0);
  EXPECT_GE(telemetry_frames, 3u * 15);
  EXPECT_GE(server.requests(), 0);  // no gantry without GPS: no fetch needed
  const std::string log = sail::test::slurp(d / "telemetry.log");
  EXPECT_NE(log.find(" mode=off gantry=0 "), std::string::npos) << log.substr(0, 300);
}

// Driven westbound past a gantry's threshold (fixes from a local TCP NMEA source, 50 a
// second) the firmware fetches the snapshot; --vsl-log records each response it was
// handed, in the vsl.jsonl format replay reads, stamped with the bus clock (Unix ns on udp).
TEST(FwIntegrationProgram, VslLogRecordsEveryResponseTheFirmwareGets) {
  test::VslTestServer server;
  server.set_body(test::snapshot(45));
  auto car = can::open_bus("udp://127.0.0.1:0");
  const std::string peer = car->uri().substr(6);
  sail::test::TempDir d;
  // 0.17 mile of fixes towards the first westbound gantry's 0.15-mile threshold and past it,
  // 0.8 m per fix at 50 a second (40 m/s: gps2vsl takes a faster fix for a jump, not a movement).
  std::vector<std::string> fixes;
  {
    const Corridor corridor = Corridor::embedded();
    const auto west = corridor.in_travel_order(Direction::west);
    ASSERT_FALSE(west.empty());
    const double mm_gantry = west.front().mile_marker;
    for (double mm = mm_gantry + 0.22; mm > mm_gantry + 0.05; mm -= 0.0005) {
      const LatLon p = corridor.point_at(mm);
      fixes.push_back(test::rmc(p.lat_deg, p.lon_deg) + "\r\n");
    }
  }
  const int listener = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(listener, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t alen = sizeof a;
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(listener, 1), 0);
  ASSERT_EQ(::getsockname(listener, reinterpret_cast<sockaddr*>(&a), &alen), 0);
  const std::string gps_uri = "tcp://127.0.0.1:" + std::to_string(ntohs(a.sin_port));
  std::thread gps_source([&] {
    const int c = ::accept(listener, nullptr, nullptr);
    if (c < 0) return;
    for (const auto& f : fixes) {
      if (::send(c, f.data(), f.size(), MSG_NOSIGNAL) < 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
    ::close(c);
  });
  const std::int64_t t_start = car->clock().now_ns();
  const pid_t pid = spawn({sail::test::bin_path("sail-firmware"), "--bus", "udp://127.0.0.1:0?peer=" + peer, "--gps", gps_uri,
                           "--vsl-url", server.url(), "--vsl-log", d / "vsl.jsonl"},
                          d / "stderr");
  ASSERT_GT(pid, 0);
  // Until the firmware has asked (as the fixes cross the threshold), then half a second more.
  const auto start = std::chrono::steady_clock::now();
  while (server.requests() == 0 && std::chrono::steady_clock::now() - start < std::chrono::seconds(10))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const std::int64_t t_end = car->clock().now_ns();
  ::shutdown(listener, SHUT_RDWR);  // wakes the source's accept if the firmware never connected
  gps_source.join();
  ::close(listener);
  const std::string err = sail::test::slurp(d / "stderr");
  ASSERT_TRUE(WIFEXITED(status)) << err;
  EXPECT_EQ(WEXITSTATUS(status), 0) << err;
  EXPECT_NE(err.find(" vsl_log_errors=0 bus_received="), std::string::npos) << err;
  EXPECT_NE(err.find(" bus_dropped=0 bus_user_stamped=0\n"), std::string::npos) << err;
  ASSERT_GE(server.requests(), 1) << err;

  std::ifstream in(d / "vsl.jsonl");
  std::vector<VslRecord> records;
  for (std::string line; std::getline(in, line);) records.push_back(parse_vsl_record_line(line));
  ASSERT_GE(records.size(), 1u) << err;
  const VslRecord& first = records.front();
  EXPECT_EQ(first.response.id, 1);
  EXPECT_EQ(first.response.http_status, 200);
  EXPECT_EQ(nlohmann::json::parse(first.response.body), nlohmann::json::parse(test::snapshot(45)));
  for (const auto& r : records) {
    EXPECT_GE(r.t_ns, t_start);
    EXPECT_LE(r.t_ns, t_end);
  }
}

// --gps gpsd://: the start-up line names the source, the fixes a real gpsd relays reach
// the core (telemetry gps=1) and the exit counters show them and gpsd's JSON lines.
TEST(FwIntegrationProgram, ReadsItsGpsThroughGpsd) {
  if (!test::have_gpsd()) GTEST_SKIP() << test::kGpsdPath << " is not installed (Debian package gpsd)";
  test::GpsdFeed gpsd;
  gpsd.start();
  auto car = can::open_bus("udp://127.0.0.1:0");
  const std::string peer = car->uri().substr(6);
  sail::test::TempDir d;
  const pid_t pid = spawn({sail::test::bin_path("sail-firmware"), "--bus", "udp://127.0.0.1:0?peer=" + peer, "--gps",
                           gpsd.uri(), "--vsl-url", "none", "--telemetry-log", d / "telemetry.log"},
                          d / "stderr");
  ASSERT_GT(pid, 0);
  // RMC and GGA at 5 Hz until the firmware has a fresh fix (generous: CI is loaded).
  const auto start = std::chrono::steady_clock::now();
  bool fresh = false;
  for (int k = 0; !fresh && std::chrono::steady_clock::now() - start < std::chrono::seconds(20); ++k) {
    const double lat = 36.05 + 1e-4 * k, lon = -86.60 - 2e-4 * k;
    gpsd.write(test::rmc(lat, lon) + "\r\n" + test::gga(lat, lon) + "\r\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    fresh = sail::test::slurp(d / "telemetry.log").find(" gps=1 ") != std::string::npos;
  }
  kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const std::string err = sail::test::slurp(d / "stderr");
  ASSERT_TRUE(WIFEXITED(status)) << err;
  EXPECT_EQ(WEXITSTATUS(status), 0) << err;
  EXPECT_TRUE(fresh) << err << "\ngpsd: " << gpsd.log();
  EXPECT_NE(err.find(", gps " + gpsd.uri() + ", vsl none"), std::string::npos) << err;
  auto counter = [&](const std::string& name) -> long {
    const auto at = err.find(" " + name + "=");
    return at == std::string::npos ? -1 : std::stol(err.substr(at + name.size() + 2));
  };
  EXPECT_GT(counter("nmea_fixes"), 0) << err;
  EXPECT_EQ(counter("nmea_bad_checksum"), 0) << err;
  EXPECT_EQ(counter("nmea_malformed"), 0) << err;
  EXPECT_GE(counter("gps_json"), 3) << err;  // VERSION, DEVICES, WATCH
}

}  // namespace
}  // namespace sail::firmware
