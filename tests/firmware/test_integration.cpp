// The firmware core against a scripted bus (sim:, simulated clock) and a local HTTP
// server through the real VslClient (libcurl): snapshots that change, go down (500,
// slow, truncated, malformed) and come back. The ACC_CONTROL stream on the bus is checked
// frame by frame.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <cmath>
#include <vector>

#include "fw_test_util.hpp"
#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/can/integrity.hpp"
#include "sail/firmware/shell.hpp"
#include "vsl_test_server.hpp"

namespace sail::firmware {
namespace {

using test::kMs;
using test::kS;
using Mode = test::VslTestServer::Mode;

constexpr double kMph = 0.44704;

struct Sample {
  std::int64_t t;
  double v_gr, ramp;
  int why_setpoint, why_vsl;
};

TEST(FwIntegration, SimBusAndHttpServerThroughOutages) {
  test::VslTestServer server;
  server.set_body(test::snapshot(45));
  VslClient client(server.url(), VslClientOptions{1.0, 2.0});

  can::SimClock clock(0);
  can::BusOptions bo;
  bo.clock = &clock;
  auto car_bus = can::open_bus("sim:fw_integration", bo);
  auto fw_bus = can::open_bus("sim:fw_integration", bo);
  FirmwareConfig cfg;
  Firmware fw(cfg);
  test::ScriptedCar car;
  car.set_speed_kph = 100;  // 27.8 m/s: what the mux falls back to
  double mm = 60.60;

  std::vector<can::Frame> acc;
  std::vector<Sample> samples;
  // The script, by fetch number (the firmware fetches when gantry 74 becomes relevant at
  // about 20.6 s, then every 5 s, and when gantry 53 becomes relevant at about 65 s):
  // 45 mph, then a change to 50 mph, three 500s (stale), a slow server (10 s, the client
  // gives up after 2 s), a truncated and a malformed body, then back (74: 55, 53: 60 mph).
  auto script = [&](int fetch) {
    if (fetch <= 2) return;
    if (fetch == 3) server.set_body(test::snapshot(50));
    else if (fetch <= 6) server.set(Mode::error500);
    else if (fetch == 7) server.set(Mode::slow);
    else if (fetch == 8) server.set(Mode::truncated);
    else if (fetch == 9) server.set(Mode::malformed);
    else if (fetch == 10) {
      server.set(Mode::ok);
      server.set_body(test::snapshot(55, 60));
    }
  };
  int fetches = 0;
  std::int64_t t = 0, next_gps = 0;
  FirmwareOutputs out;
  const std::int64_t end = 90 * kS;
  while (t < end) {
    const std::int64_t next = fw.next_deadline_ns() == INT64_MIN ? 0 : std::min(fw.next_deadline_ns(), t + 10 * kMs);
    const double dt = static_cast<double>(next - t) * 1e-9;
    t = next;
    clock.advance_to(t);
    mm -= car.v_mps * dt / kMetresPerMile;
    for (const auto& f : car.frames_until(t)) car_bus->send(f);
    while (auto f = fw_bus->receive(t)) fw.on_frame(*f, f->t_ns);
    if (t >= next_gps) {
      const LatLon p = fw.corridor().point_at(mm);
      fw.on_nmea(test::rmc(p.lat_deg, p.lon_deg), t);
      next_gps += 100 * kMs;
    }
    fw.step(t, out);
    for (const auto& f : out.frames) fw_bus->send(f);
    if (out.fetch) {
      script(++fetches);
      client.submit(*out.fetch);
      auto r = client.wait(5.0);
      ASSERT_TRUE(r) << "no answer from the client";
      fw.on_vsl_response(*r, t);
    }
    while (auto f = car_bus->receive(t)) {
      if (f->id == 0x343) acc.push_back(*f);
      if (f->id == kTelemetryStateId && out.telemetry)
        samples.push_back({t, fw.chain().v_gr_mps, fw.chain().ramp_mps, static_cast<int>(fw.chain().mux_why),
                           static_cast<int>(out.telemetry->why_vsl)});
    }
  }
  ASSERT_GE(fetches, 12);

  // ACC_CONTROL frame by frame: 30 Hz +-2%, checksum, fixed fields, range, no jumps.
  ASSERT_GE(acc.size(), 2690u);
  const double period = 1e9 / 30.0;
  for (std::size_t i = 0; i < acc.size(); ++i) {
    const can::Frame& f = acc[i];
    ASSERT_EQ(f.len, 8) << i;
    EXPECT_EQ(f.data[7], can::toyota_checksum(f)) << "frame " << i;
    const auto v = test::decode(f);
    EXPECT_EQ(v.at("PERMIT_BRAKING"), 1.0);
    EXPECT_EQ(v.at("ACC_TYPE"), 1.0);
    EXPECT_EQ(v.at("CANCEL_REQ"), 0.0);
    EXPECT_GE(v.at("ACCEL_CMD"), -3.5);
    EXPECT_LE(v.at("ACCEL_CMD"), 2.0);
    if (i > 0) {
      const double p = static_cast<double>(f.t_ns - acc[i - 1].t_ns);
      EXPECT_NEAR(p, period, period * 0.02) << "frame " << i;
      // The jerk limit (4 m/s^3) over one period, plus the 0.001 encoding step.
      EXPECT_LE(std::abs(v.at("ACCEL_CMD") - test::decode(acc[i - 1]).at("ACCEL_CMD")), 4.0 * p * 1e-9 + 0.0011)
          << "frame " << i;
    }
  }

  // The setpoint followed the feed and fell back during the outage, never jumping.
  auto at = [&](double t_s) {
    for (const auto& s : samples)
      if (s.t >= static_cast<std::int64_t>(t_s * 1e9)) return s;
    return samples.back();
  };
  EXPECT_NEAR(at(25.0).v_gr, 45 * kMph, 1e-9);
  EXPECT_NEAR(at(34.0).v_gr, 50 * kMph, 1e-9);                         // fetch 3 at ~30.6 s
  EXPECT_EQ(at(52.0).why_setpoint, static_cast<int>(MuxReason::vsl_stale));  // 3 x 500 by ~45.6 s
  EXPECT_EQ(at(52.0).why_vsl, static_cast<int>(VslStatus::fetch_failures));
  EXPECT_NEAR(at(52.0).v_gr, 100 / 3.6, 1e-9);                         // the driver's set speed
  // Back with fetch 10, asked when gantry 53 became relevant (~65 s): it posts 60 mph.
  EXPECT_EQ(at(75.0).why_setpoint, static_cast<int>(MuxReason::vsl));
  EXPECT_NEAR(at(75.0).v_gr, 60 * kMph, 1e-9);
  for (std::size_t i = 1; i < samples.size(); ++i) {
    const double dt = static_cast<double>(samples[i].t - samples[i - 1].t) * 1e-9;
    EXPECT_LE(samples[i].ramp - samples[i - 1].ramp, 1.5 * dt + 1e-9) << "ramp jump up at " << samples[i].t;
    EXPECT_GE(samples[i].ramp - samples[i - 1].ramp, -2.0 * dt - 1e-9) << "ramp jump down at " << samples[i].t;
  }
  const Counters& c = fw.counters();
  EXPECT_EQ(c.vsl_http_errors, 3u);
  EXPECT_EQ(c.vsl_transport_errors, 1u);  // the slow server: the client's 2 s timeout
  EXPECT_EQ(c.vsl_parse_errors, 2u);      // truncated, malformed
  EXPECT_GE(c.vsl_ok, 5u);
  EXPECT_EQ(c.bad_checksum, 0u);
  // The client asks for gzip and uses the ETag: unchanged snapshots come back as 304.
  EXPECT_NE(server.last_accept_encoding().find("gzip"), std::string::npos) << server.last_accept_encoding();
  EXPECT_GE(server.not_modified(), 1);
}

TEST(FwIntegration, ClientReportsTransportFailures) {
  std::string url;
  {
    test::VslTestServer gone;
    url = gone.url();
  }
  VslClient client(url, VslClientOptions{1.0, 2.0});
  client.submit(VslRequest{7});
  auto r = client.wait(5.0);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->id, 7);
  EXPECT_EQ(r->http_status, 0);
  EXPECT_EQ(r->error, "Couldn't connect to server");
  EXPECT_FALSE(client.poll());
}

TEST(FwIntegration, GpsReaderSkipsGarbageAndCountsOverlongLines) {
  char path[] = "/tmp/sail-fw-gps-XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  const std::string text = test::rmc(36.0, -86.6) + "\r\n" + std::string(300, 'x') + "\n" + "junk\n" + test::gga(36.0, -86.6) + "\r\n";
  ASSERT_EQ(write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  close(fd);
  GpsReader reader(std::string("file:") + path);
  std::vector<std::string> lines;
  reader.poll(0, lines);
  unlink(path);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], test::rmc(36.0, -86.6));
  EXPECT_EQ(lines[1], "junk");
  EXPECT_EQ(reader.stats().overlong_lines, 1u);
  Firmware fw;
  for (const auto& l : lines) fw.on_nmea(l, 0);
  EXPECT_EQ(fw.counters().nmea_fixes, 2u);
  EXPECT_EQ(fw.counters().nmea_malformed, 1u);
  EXPECT_THROW(GpsReader("bogus:thing"), std::invalid_argument);
  EXPECT_THROW(GpsReader("serial:/dev/ttyS0?baud=1234"), std::invalid_argument);
}

}  // namespace
}  // namespace sail::firmware

namespace sail::firmware {
namespace {

std::vector<std::string> poll_for(GpsReader& r, std::size_t want) {
  std::vector<std::string> lines;
  for (int i = 0; i < 200 && lines.size() < want; ++i) {
    r.poll(static_cast<std::int64_t>(i) * 20 * test::kMs + 2 * test::kS, lines);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return lines;
}

TEST(FwIntegration, GpsReaderOnAPty) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  const std::string slave = ptsname(master);
  GpsReader reader("pty:" + slave);
  const std::string text = test::rmc(36.0, -86.6) + "\r\n" + test::gga(36.0, -86.6) + "\r\n";
  ASSERT_EQ(write(master, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  const auto lines = poll_for(reader, 2);
  close(master);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[1], test::gga(36.0, -86.6));
}

TEST(FwIntegration, GpsReaderOnTcpReconnects) {
  const int listener = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(listener, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(listener, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(listen(listener, 4), 0);
  socklen_t len = sizeof a;
  getsockname(listener, reinterpret_cast<sockaddr*>(&a), &len);
  GpsReader reader("tcp://127.0.0.1:" + std::to_string(ntohs(a.sin_port)));
  std::vector<std::string> lines;
  reader.poll(0, lines);  // connects (the listener's backlog accepts it)
  for (int round = 0; round < 2; ++round) {
    const int c = accept(listener, nullptr, nullptr);
    ASSERT_GE(c, 0);
    const std::string text = test::rmc(36.0 + round, -86.6) + "\r\n";
    ASSERT_EQ(write(c, text.data(), text.size()), static_cast<ssize_t>(text.size()));
    const auto got = poll_for(reader, 1);
    ASSERT_EQ(got.size(), 1u) << "round " << round;
    EXPECT_EQ(got[0], test::rmc(36.0 + round, -86.6));
    close(c);  // the server goes away; the reader reconnects a second later
    std::vector<std::string> none;
    reader.poll(3 * test::kS, none);
    reader.poll(5 * test::kS, none);
  }
  close(listener);
  EXPECT_GE(reader.stats().reconnects, 1u);
}

TEST(FwIntegration, OriginalRowFormatDrivesTheFirmware) {
  Firmware fw;
  test::ScriptedCar car;
  double mm = 60.30;
  std::int64_t t = 0;
  FirmwareOutputs out;
  for (; t < 5 * test::kS; t += 10 * test::kMs) {
    mm -= car.v_mps * 0.01 / kMetresPerMile;
    for (const auto& f : car.frames_until(t)) fw.on_frame(f, f.t_ns);
    if (t % (100 * test::kMs) == 0) {
      const LatLon p = fw.corridor().point_at(mm);
      fw.on_nmea(test::rmc(p.lat_deg, p.lon_deg), t);
    }
    fw.step(t, out);
    if (out.fetch)
      fw.on_vsl_response(VslResponse{out.fetch->id, 200, R"([[1, "x", 74, "w", 60.13, 0, 0, 0, 70, 40]])", {}, false}, t);
  }
  EXPECT_EQ(fw.gps().gantry_id, 74);
  EXPECT_EQ(fw.chain().mux_why, MuxReason::vsl);
  EXPECT_NEAR(fw.chain().v_gr_mps, 40 * kMph, 1e-9);
}

}  // namespace
}  // namespace sail::firmware
