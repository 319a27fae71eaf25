// GpsReader's gpsd:// source against a real gpsd (gpsd_test_util.hpp: gpsd on a pty whose
// master side is the receiver). What gpsd 3.22 does with an NMEA receiver's output, as
// these tests check it: a sentence with a good checksum reaches a WATCH-with-NMEA client
// byte for byte as the receiver sent it (CR LF included; the reader strips them, as for
// every source), in order, and one with a bad checksum does not reach it at all (gpsd's
// packet lexer drops it, so through gpsd the core never counts a bad checksum). Before
// its sentences the client gets JSON: VERSION on connect, DEVICES and WATCH answering the
// WATCH. Sentences the receiver sent before gpsd had the client's WATCH are not replayed
// (a new gpsd serves about a second after it listens), so the tests compare from the
// first sentence received on.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "fw_test_util.hpp"
#include "gpsd_test_util.hpp"
#include "sail/firmware/firmware.hpp"
#include "sail/firmware/nmea.hpp"
#include "sail/firmware/shell.hpp"
#include "sail/vehicle_model/gps.hpp"
#include "sail/vehicle_model/nmea.hpp"
#include "test_support.hpp"

namespace sail::firmware {
namespace {

using test::kMs;
using test::kS;
using Clock = std::chrono::steady_clock;

// Generous: CI machines are loaded and the sanitizer build runs these too.
constexpr auto kPatience = std::chrono::seconds(20);

// The simulated receiver: an epoch (RMC, GGA: the plant's NMEA writer) every call, moving
// west, and after them a copy of the RMC with its checksum broken.
struct Receiver {
  std::vector<vehicle_model::GpsFix> fixes;
  std::vector<std::string> sentences;  // the good ones, in order, without CR LF
  std::vector<std::size_t> fix_of;     // sentences[i] belongs to fixes[fix_of[i]]

  std::string next_epoch() {
    vehicle_model::GpsFix f;
    const auto k = static_cast<std::int64_t>(fixes.size());
    f.utc_ns = vehicle_model::kDefaultGpsUtcStartNs + k * 200 * kMs;
    f.lat_deg = 36.05 + 1e-4 * static_cast<double>(k);
    f.lon_deg = -86.60 - 2e-4 * static_cast<double>(k);
    f.speed_mps = 25.0 + 0.1 * static_cast<double>(k);
    f.course_deg = 270.0;
    const std::string epoch = vehicle_model::format_epoch(f);
    fixes.push_back(f);
    std::istringstream lines(epoch);
    std::string rmc;
    for (std::string l; std::getline(lines, l);) {
      if (!l.empty() && l.back() == '\r') l.pop_back();
      if (rmc.empty()) rmc = l;
      sentences.push_back(l);
      fix_of.push_back(fixes.size() - 1);
    }
    std::string broken = rmc;
    broken[broken.size() - 1] = broken.back() == '0' ? '1' : '0';  // the checksum's last digit
    return epoch + broken + "\r\n";
  }

  // The index of `line` in `sentences`, or npos when it was never sent.
  std::size_t find(const std::string& line) const {
    for (std::size_t i = 0; i < sentences.size(); ++i)
      if (sentences[i] == line) return i;
    return std::string::npos;
  }
};

std::string describe(const GpsReader& r) {
  const GpsReaderStats& s = r.stats();
  return "lines=" + std::to_string(s.lines) + " json=" + std::to_string(s.json_lines) +
         " other=" + std::to_string(s.other_lines) + " overlong=" + std::to_string(s.overlong_lines) +
         " reconnects=" + std::to_string(s.reconnects) + " fd=" + std::to_string(r.fd());
}

// Checks that `got` is a run of the receiver's sentences from `from` on, byte for byte and
// in order; returns the index of its first one.
std::size_t expect_contiguous(const Receiver& rx, const std::vector<std::string>& got, std::size_t from = 0) {
  if (got.empty()) {
    ADD_FAILURE() << "nothing received";
    return std::string::npos;
  }
  const std::size_t first = rx.find(got.front());
  if (first == std::string::npos || first < from) {
    ADD_FAILURE() << "first line received is not a sentence sent (after #" << from << "): " << got.front();
    return first;
  }
  for (std::size_t j = 0; j < got.size(); ++j) {
    if (first + j >= rx.sentences.size()) {
      ADD_FAILURE() << "more lines than sentences: " << got[j];
      break;
    }
    EXPECT_EQ(got[j], rx.sentences[first + j]) << "line " << j << " (sentence #" << first + j << ")";
  }
  return first;
}

// Writes an epoch every 200 ms (5 Hz) and polls the reader every 10 ms until `got` holds
// `want` lines or kPatience passes. `now` is the reader's clock, advanced by `step_ns` per
// poll (real time runs 10 ms per poll; a larger step makes every poll a connect attempt).
void pump(test::GpsdFeed& gpsd, GpsReader& reader, Receiver& rx, std::vector<std::string>& got, std::size_t want,
          std::int64_t& now, std::int64_t step_ns = 10 * kMs) {
  const auto deadline = Clock::now() + kPatience;
  auto next_epoch = Clock::now();
  while (got.size() < want && Clock::now() < deadline) {
    if (Clock::now() >= next_epoch) {
      gpsd.write(rx.next_epoch());
      next_epoch += std::chrono::milliseconds(200);
    }
    reader.poll(now, got);
    now += step_ns;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

class FwIntegrationGpsd : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::have_gpsd()) GTEST_SKIP() << test::kGpsdPath << " is not installed (Debian package gpsd)";
    gpsd_ = std::make_unique<test::GpsdFeed>();
  }
  void TearDown() override { gpsd_.reset(); }  // stops gpsd
  std::unique_ptr<test::GpsdFeed> gpsd_;
};

TEST_F(FwIntegrationGpsd, RelaysTheReceiversSentencesUnchanged) {
  gpsd_->start();
  GpsReader reader(gpsd_->uri());
  Receiver rx;
  std::vector<std::string> got;
  std::int64_t now = 0;
  pump(*gpsd_, reader, rx, got, 20, now, kS / 10);
  ASSERT_GE(got.size(), 20u) << describe(reader) << "\ngpsd: " << gpsd_->log();

  // Byte for byte, in order, none lost in between, none of the broken RMCs.
  const std::size_t first = expect_contiguous(rx, got);
  ASSERT_NE(first, std::string::npos);
  for (const auto& l : got) EXPECT_TRUE(l[0] == '$') << l;
  const GpsReaderStats& s = reader.stats();
  EXPECT_GE(s.json_lines, 3u) << "VERSION, DEVICES, WATCH";
  EXPECT_EQ(s.other_lines, 0u);
  EXPECT_EQ(s.overlong_lines, 0u);
  EXPECT_EQ(s.lines, got.size());

  // The firmware's one NMEA parser reads the positions and speeds that were written.
  std::size_t rmcs = 0;
  for (std::size_t j = 0; j < got.size(); ++j) {
    const NmeaResult r = parse_nmea(got[j]);
    ASSERT_EQ(r.status, NmeaStatus::fix) << got[j] << ": " << r.error;
    const vehicle_model::GpsFix& f = rx.fixes[rx.fix_of[first + j]];
    EXPECT_NEAR(r.fix.lat_deg, f.lat_deg, 1e-6) << got[j];  // 0.0001' of arc is 1.7e-6 deg
    EXPECT_NEAR(r.fix.lon_deg, f.lon_deg, 1e-6) << got[j];
    if (r.type == "RMC") {
      ++rmcs;
      ASSERT_TRUE(r.fix.speed_mps.has_value()) << got[j];
      EXPECT_NEAR(*r.fix.speed_mps, f.speed_mps, 0.003) << got[j];  // 0.01 kn, rounded
      ASSERT_TRUE(r.fix.course_deg.has_value()) << got[j];
      EXPECT_NEAR(*r.fix.course_deg, f.course_deg, 0.006) << got[j];
    }
  }
  EXPECT_GE(rmcs, 9u);
  Firmware fw;
  for (const auto& l : got) fw.on_nmea(l, 0);
  EXPECT_EQ(fw.counters().nmea_fixes, got.size());
  EXPECT_EQ(fw.counters().nmea_bad_checksum, 0u);
}

TEST_F(FwIntegrationGpsd, ConnectsOnceGpsdStarts) {
  GpsReader reader(gpsd_->uri());  // no gpsd yet
  EXPECT_EQ(reader.fd(), -1);
  std::vector<std::string> got;
  // Polls within one second of the reader's clock: one connect attempt (refused), no more.
  for (int i = 0; i < 200; ++i) reader.poll(kS + i * 4 * kMs, got);
  EXPECT_TRUE(got.empty());
  EXPECT_EQ(reader.fd(), -1);
  EXPECT_EQ(reader.stats().reconnects, 1u) << describe(reader);
  reader.poll(kS + 999 * kMs, got);
  EXPECT_EQ(reader.stats().reconnects, 1u) << "a second after the last attempt, not sooner";
  reader.poll(2 * kS, got);
  EXPECT_EQ(reader.stats().reconnects, 2u) << describe(reader);
  EXPECT_TRUE(got.empty());

  // gpsd comes up: a later poll, more than a second on, connects.
  gpsd_->start();
  std::int64_t now = 2 * kS;
  const auto deadline = Clock::now() + kPatience;
  while (reader.fd() < 0 && Clock::now() < deadline) {
    now += 1100 * kMs;
    reader.poll(now, got);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GE(reader.fd(), 0) << describe(reader) << "\ngpsd: " << gpsd_->log();
  const std::uint64_t attempts = reader.stats().reconnects;
  Receiver rx;
  pump(*gpsd_, reader, rx, got, 6, now);
  ASSERT_GE(got.size(), 6u) << describe(reader) << "\ngpsd: " << gpsd_->log();
  expect_contiguous(rx, got);
  EXPECT_EQ(reader.stats().reconnects, attempts) << "connected: no more attempts";
  EXPECT_GE(reader.stats().json_lines, 3u);
}

TEST_F(FwIntegrationGpsd, ReconnectsWhenANewGpsdReplacesAKilledOne) {
  gpsd_->start();
  GpsReader reader(gpsd_->uri());
  Receiver rx;
  std::vector<std::string> before;
  std::int64_t now = 0;
  pump(*gpsd_, reader, rx, before, 6, now, kS / 10);
  ASSERT_GE(before.size(), 6u) << describe(reader) << "\ngpsd: " << gpsd_->log();
  const std::uint64_t r0 = reader.stats().reconnects;

  // gpsd dies mid-stream (SIGKILL: no goodbye); the reader sees the connection end.
  gpsd_->kill();
  const auto deadline = Clock::now() + kPatience;
  while (reader.fd() >= 0 && Clock::now() < deadline) {
    gpsd_->write(rx.next_epoch());
    reader.poll(now, before);
    now += 10 * kMs;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(reader.fd(), -1) << describe(reader);
  EXPECT_EQ(reader.stats().reconnects, r0 + 1) << "the lost connection, counted once";
  const std::size_t first = expect_contiguous(rx, before);
  ASSERT_NE(first, std::string::npos);
  const std::size_t last_before = first + before.size() - 1;

  // Nothing listens now: attempts once a second of the reader's clock, all refused.
  std::vector<std::string> after;
  for (int i = 0; i < 3; ++i) {
    now += 1100 * kMs;
    reader.poll(now, after);
  }
  EXPECT_EQ(reader.fd(), -1);
  EXPECT_EQ(reader.stats().reconnects, r0 + 4) << describe(reader);

  // A new gpsd on the same port and receiver: the reader connects and the sentences flow.
  gpsd_->start();
  pump(*gpsd_, reader, rx, after, 6, now, 1100 * kMs);
  ASSERT_GE(after.size(), 6u) << describe(reader) << "\ngpsd: " << gpsd_->log();
  EXPECT_GE(reader.fd(), 0);
  expect_contiguous(rx, after, last_before + 1);
  EXPECT_GE(reader.stats().reconnects, r0 + 4);
}

// The URI alone: no gpsd needed, nothing connects in the constructor.
TEST(FwGpsdUri, RefusesBadUrisWithTheirReason) {
  using sail::test::error_of;
  EXPECT_EQ(error_of([] { GpsReader r("gpsd://host:0"); }), "gps: gpsd://host:0: port out of range (1-65535)");
  EXPECT_EQ(error_of([] { GpsReader r("gpsd://host:abc"); }),
            "gps: gpsd://host:abc: the port must be a number (1-65535)");
  EXPECT_EQ(error_of([] { GpsReader r("gpsd://host:70000"); }), "gps: gpsd://host:70000: port out of range (1-65535)");
  EXPECT_EQ(error_of([] { GpsReader r("gpsd://host:99999999999"); }),
            "gps: gpsd://host:99999999999: port out of range (1-65535)");
  EXPECT_EQ(error_of([] { GpsReader r("gpsd://host:"); }), "gps: gpsd://host:: the port must be a number (1-65535)");
  EXPECT_EQ(error_of([] { GpsReader r("gpsd://host:-1"); }),
            "gps: gpsd://host:-1: the port must be a number (1-65535)");
  EXPECT_EQ(error_of([] { GpsReader r("gpsd://host:2947:/dev/ttyUSB0"); }),
            "gps: gpsd://host:2947:/dev/ttyUSB0: the port must be a number (1-65535)");
  EXPECT_EQ(error_of([] { GpsReader r("gpsd://my host"); }),
            "gps: gpsd://my host: HOST must be a host name or an IPv4 address");
  EXPECT_EQ(error_of([] { GpsReader r("gpsd://::1:2947"); }),
            "gps: gpsd://::1:2947: HOST must be a host name or an IPv4 address");
  EXPECT_NE(error_of([] { GpsReader r("gps://host"); }).find("gpsd://HOST[:PORT]"), std::string::npos)
      << "the list of accepted URIs names gpsd://";
  for (const char* ok : {"gpsd://", "gpsd://localhost", "gpsd://127.0.0.1:2947", "gpsd://raspberrypi.local:2948",
                         "gpsd://192.168.7.2"}) {
    EXPECT_EQ(error_of([&] { GpsReader r(ok); }), "(no error)") << ok;
    const GpsReader r(ok);
    EXPECT_EQ(r.fd(), -1) << ok << ": connects in poll(), not before";
  }
}

}  // namespace
}  // namespace sail::firmware
