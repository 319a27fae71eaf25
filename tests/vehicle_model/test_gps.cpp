// The GPS sensor (fixes from the route position) and its outputs (pty, TCP, file, serial).
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "sail/firmware/nmea.hpp"
#include "sail/vehicle_model/gps.hpp"
#include "sail/vehicle_model/gps_output.hpp"
#include "sail/vehicle_model/nmea.hpp"
#include "sail/vehicle_model/route.hpp"

namespace {

using sail::vehicle_model::GpsConfig;
using sail::vehicle_model::GpsFix;
using sail::vehicle_model::GpsInput;
using sail::vehicle_model::GpsOutage;
using sail::vehicle_model::GpsOutageKind;
using sail::vehicle_model::GpsSensor;
using sail::vehicle_model::Route;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMetersPerDegree = sail::vehicle_model::kEarthRadiusM * kDeg;

// The lines of a byte stream of whole sentences, without their CR LF.
std::vector<std::string> lines_of(const std::string& bytes) {
  std::vector<std::string> out;
  for (std::size_t start = 0, lf; (lf = bytes.find('\n', start)) != std::string::npos; start = lf + 1)
    out.push_back(bytes.substr(start, lf > start && bytes[lf - 1] == '\r' ? lf - start - 1 : lf - start));
  return out;
}

// A sentence the firmware reads (with or without a fix).
bool well_formed(const sail::firmware::NmeaResult& r) {
  return r.status == sail::firmware::NmeaStatus::fix || r.status == sail::firmware::NmeaStatus::no_fix;
}

const Route& route() {
  static const Route r = sail::vehicle_model::default_route();
  return r;
}

// Runs the ego at constant speed from s0 for `seconds` with step dt.
std::vector<GpsFix> drive(GpsSensor& gps, double s0, double v, double seconds, double dt) {
  std::vector<GpsFix> all;
  const int steps = static_cast<int>(std::lround(seconds / dt));
  for (int i = 1; i <= steps; ++i) {
    for (const GpsFix& f : gps.step({s0 + v * dt * i, v}, dt)) all.push_back(f);
  }
  return all;
}

// Error of a fix against the noise-free position at time t (east, north metres).
std::pair<double, double> error_m(const GpsFix& f, double s) {
  const auto p = route().position(s);
  return {(f.lon_deg - p.lon_deg) * kMetersPerDegree * std::cos(p.lat_deg * kDeg),
          (f.lat_deg - p.lat_deg) * kMetersPerDegree};
}

std::string config_error(GpsConfig c) {
  try {
    GpsSensor gps(route(), c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

// Reads from fd until `want` bytes arrived or 5 s pass without data (a guard against a
// hang, not a timing assertion).
std::string read_bytes(int fd, std::size_t want) {
  std::string got;
  char buf[4096];
  while (got.size() < want) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 5000) <= 0) break;
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    got.append(buf, static_cast<std::size_t>(n));
  }
  return got;
}

std::string temp_dir() {
  std::string t = (std::filesystem::temp_directory_path() / "sail_gps_XXXXXX").string();
  if (!::mkdtemp(t.data())) return "/tmp";
  return t;
}

int connect_to(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

std::uint16_t port_of(const sail::vehicle_model::GpsOutput& out) {
  const std::string uri = out.uri();
  return static_cast<std::uint16_t>(std::stoi(uri.substr(uri.rfind(':') + 1)));
}

GpsFix sample_fix(int k) {
  GpsFix f;
  f.utc_ns = sail::vehicle_model::kDefaultGpsUtcStartNs + k * 100000000LL;
  const auto p = route().position(25.0 * k);
  f.lat_deg = p.lat_deg;
  f.lon_deg = p.lon_deg;
  f.speed_mps = 25.0;
  f.course_deg = route().heading_deg(25.0 * k);
  return f;
}

}  // namespace

TEST(VmGps, TenHzEpochsWithExactTimestamps) {
  GpsSensor gps(route(), {});
  const auto fixes = drive(gps, 0.0, 20.0, 10.0, 0.01);
  ASSERT_EQ(fixes.size(), 100u);
  for (std::size_t k = 0; k < fixes.size(); ++k)
    EXPECT_EQ(fixes[k].utc_ns, sail::vehicle_model::kDefaultGpsUtcStartNs + static_cast<std::int64_t>(k + 1) * 100000000LL);
  EXPECT_EQ(gps.epochs(), 100u);
  EXPECT_NEAR(gps.time_s(), 10.0, 1e-9);
  // Steps that straddle epochs: 1/30 s steps give the same epochs.
  GpsSensor g30(route(), {});
  EXPECT_EQ(drive(g30, 0.0, 20.0, 10.0, 1.0 / 30.0).size(), 100u);
}

TEST(VmGps, NoiseFreeFixesAreOnTheCentreLine) {
  GpsSensor gps(route(), {});
  const double v = 29.0;
  const auto fixes = drive(gps, 1000.0, v, 60.0, 0.05);
  ASSERT_EQ(fixes.size(), 600u);
  for (std::size_t k = 0; k < fixes.size(); ++k) {
    const double s = 1000.0 + v * 0.1 * static_cast<double>(k + 1);
    const auto pr = route().project(fixes[k].lat_deg, fixes[k].lon_deg);
    ASSERT_NEAR(pr.s, s, 1e-3);
    ASSERT_LT(pr.distance_m, 1e-3);
    EXPECT_DOUBLE_EQ(fixes[k].speed_mps, v);
    EXPECT_DOUBLE_EQ(fixes[k].course_deg, route().heading_deg(s));
    EXPECT_EQ(fixes[k].fix_quality, 1);
    // Through NMEA and back: still on the centre line within 1 m, at the right s.
    for (const std::string& sentence : {sail::vehicle_model::format_rmc(fixes[k]), sail::vehicle_model::format_gga(fixes[k])}) {
      const auto parsed = sail::firmware::parse_nmea(sentence);
      ASSERT_EQ(parsed.status, sail::firmware::NmeaStatus::fix) << parsed.error;
      const auto back = route().project(parsed.fix.lat_deg, parsed.fix.lon_deg);
      ASSERT_LT(back.distance_m, 1.0) << sentence;
      ASSERT_NEAR(back.s, s, 1.0) << sentence;
    }
  }
}

TEST(VmGps, LongStepsPlaceEachEpochAlongTheStep) {
  GpsSensor gps(route(), {});
  const auto fixes = gps.step({500.0, 20.0}, 0.5);  // epochs at 0.1 .. 0.5 s
  ASSERT_EQ(fixes.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    const double s = 500.0 - 20.0 * (0.5 - 0.1 * (k + 1));
    EXPECT_NEAR(route().project(fixes[k].lat_deg, fixes[k].lon_deg).s, s, 1e-3);
  }
  EXPECT_TRUE(gps.step({500.0, 20.0}, 0.05).empty());
  EXPECT_EQ(gps.step({501.0, 20.0}, 0.05).size(), 1u);
}

TEST(VmGps, PositionNoiseIsGaussianWithTheConfiguredSigma) {
  for (std::uint64_t seed : {1u, 7u, 42u, 1234u, 99991u}) {
    GpsConfig c;
    c.position_noise_m = 3.0;
    c.seed = seed;
    GpsSensor gps(route(), c);
    const double v = 25.0;
    const auto fixes = drive(gps, 100.0, v, 1000.0, 0.1);  // 10000 epochs
    ASSERT_EQ(fixes.size(), 10000u);
    double se = 0, sn = 0, see = 0, snn = 0, sen = 0;
    int beyond_2_sigma = 0, beyond_4_sigma = 0;
    for (std::size_t k = 0; k < fixes.size(); ++k) {
      const auto [e, n] = error_m(fixes[k], 100.0 + v * 0.1 * static_cast<double>(k + 1));
      se += e, sn += n, see += e * e, snn += n * n, sen += e * n;
      beyond_2_sigma += std::hypot(e, n) > 2.0 * 3.0;
      beyond_4_sigma += std::hypot(e, n) > 4.0 * 3.0;
    }
    const double N = static_cast<double>(fixes.size());
    EXPECT_NEAR(se / N, 0.0, 0.15) << "seed " << seed;
    EXPECT_NEAR(sn / N, 0.0, 0.15) << "seed " << seed;
    EXPECT_NEAR(std::sqrt(see / N), 3.0, 0.15) << "seed " << seed;
    EXPECT_NEAR(std::sqrt(snn / N), 3.0, 0.15) << "seed " << seed;
    EXPECT_NEAR(sen / N / 9.0, 0.0, 0.05) << "seed " << seed;  // axes independent
    // The radial error is Rayleigh: P(r > k sigma) = exp(-k^2 / 2).
    EXPECT_NEAR(beyond_2_sigma, 10000 * std::exp(-2.0), 150) << "seed " << seed;
    EXPECT_LT(beyond_4_sigma, 20) << "seed " << seed;  // expected 3.4
  }
}

TEST(VmGps, SameSeedSameFixesOtherSeedOthers) {
  GpsConfig c;
  c.position_noise_m = 2.0;
  c.speed_noise_mps = 0.1;
  c.course_noise_deg = 1.0;
  c.seed = 5;
  GpsSensor a(route(), c), b(route(), c);
  c.seed = 6;
  GpsSensor other(route(), c);
  const auto fa = drive(a, 0, 20, 20, 0.02), fb = drive(b, 0, 20, 20, 0.02), fo = drive(other, 0, 20, 20, 0.02);
  ASSERT_EQ(fa.size(), fb.size());
  int differ = 0;
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fa[i].lat_deg, fb[i].lat_deg);
    EXPECT_EQ(fa[i].lon_deg, fb[i].lon_deg);
    EXPECT_EQ(fa[i].speed_mps, fb[i].speed_mps);
    EXPECT_EQ(fa[i].course_deg, fb[i].course_deg);
    differ += fa[i].lat_deg != fo[i].lat_deg;
    EXPECT_GE(fa[i].speed_mps, 0.0);
    EXPECT_GE(fa[i].course_deg, 0.0);
    EXPECT_LT(fa[i].course_deg, 360.0);
  }
  EXPECT_EQ(differ, static_cast<int>(fa.size()));
  // A copy continues the same sequence.
  GpsSensor copy = a;
  EXPECT_EQ(copy.step({500, 20}, 0.1).front().lat_deg, a.step({500, 20}, 0.1).front().lat_deg);
}

TEST(VmGps, CorrelatedNoiseHasTheConfiguredTimeConstant) {
  for (std::uint64_t seed : {3u, 11u, 2024u}) {
    GpsConfig c;
    c.position_noise_m = 2.0;
    c.noise_correlation_s = 5.0;
    c.seed = seed;
    GpsSensor gps(route(), c);
    const auto fixes = drive(gps, 0.0, 0.0, 3000.0, 0.1);  // standing still: 30000 epochs
    std::vector<double> e;
    for (const GpsFix& f : fixes) e.push_back(error_m(f, 0.0).first);
    double c0 = 0, c1 = 0, c10 = 0;
    for (std::size_t i = 10; i < e.size(); ++i) c0 += e[i] * e[i], c1 += e[i] * e[i - 1], c10 += e[i] * e[i - 10];
    EXPECT_NEAR(c1 / c0, std::exp(-0.1 / 5.0), 0.01) << "seed " << seed;
    EXPECT_NEAR(c10 / c0, std::exp(-1.0 / 5.0), 0.05) << "seed " << seed;
    EXPECT_NEAR(std::sqrt(c0 / static_cast<double>(e.size() - 10)), 2.0, 0.3) << "seed " << seed;
  }
}

TEST(VmGps, OutagesSilenceOrInvalidateTheFix) {
  GpsConfig c;
  c.position_noise_m = 1.5;
  c.seed = 77;
  GpsSensor clean(route(), c);
  c.outages = {{2.0, 3.0, GpsOutageKind::no_fix}, {5.0, 5.55, GpsOutageKind::silent}};
  GpsSensor gps(route(), c);
  const auto ref = drive(clean, 0, 20, 8, 0.1), got = drive(gps, 0, 20, 8, 0.1);
  ASSERT_EQ(ref.size(), 80u);
  ASSERT_EQ(got.size(), 80u - 6u);  // 5.0, 5.1, ..., 5.5 are silent
  std::size_t j = 0;
  for (const GpsFix& r : ref) {
    const double t = static_cast<double>(r.utc_ns - sail::vehicle_model::kDefaultGpsUtcStartNs) * 1e-9;
    if (t >= 5.0 - 1e-9 && t < 5.55) continue;
    const GpsFix& g = got[j++];
    ASSERT_EQ(g.utc_ns, r.utc_ns);
    // The noise does not depend on the outages.
    EXPECT_EQ(g.lat_deg, r.lat_deg);
    if (t >= 2.0 - 1e-9 && t < 3.0 - 1e-9) {
      EXPECT_EQ(g.fix_quality, 0) << "t " << t;
      EXPECT_EQ(g.satellites, 0);
      EXPECT_NE(sail::vehicle_model::format_rmc(g).find(",V,,,,,,,"), std::string::npos);
    } else {
      EXPECT_EQ(g.fix_quality, 1) << "t " << t;
    }
  }
  EXPECT_EQ(j, got.size());
}

TEST(VmGps, ConfigAndStepErrorsNameTheField) {
  GpsConfig c;
  c.rate_hz = 0;
  EXPECT_EQ(config_error(c), "gps.rate_hz: expected 0 < rate_hz <= 100, got 0.000000");
  c = {};
  c.position_noise_m = -1;
  EXPECT_NE(config_error(c).find("gps.position_noise_m"), std::string::npos);
  c = {};
  c.outages = {{1.0, 2.0, GpsOutageKind::silent}, {3.0, 3.0, GpsOutageKind::no_fix}};
  EXPECT_NE(config_error(c).find("gps.outages[1].t_end_s: expected a time after t_start_s"), std::string::npos);
  c = {};
  c.fix_quality = 0;
  EXPECT_NE(config_error(c).find("gps.fix_quality"), std::string::npos);
  GpsSensor gps(route(), {});
  EXPECT_THROW(gps.step({0, 1}, 0.0), std::invalid_argument);
  EXPECT_THROW(gps.step({0, -1}, 0.1), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------

TEST(VmGpsOutput, PtyDeliversTheSentences) {
  auto out = sail::vehicle_model::open_gps_output("pty:");
  const std::string path = out->reader_path();
  EXPECT_EQ(out->uri(), "pty:" + path);
  ASSERT_EQ(path.rfind("/dev/pts/", 0), 0u) << path;
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOCTTY);
  ASSERT_GE(fd, 0) << path;
  std::string sent;
  for (int k = 0; k < 20; ++k) {
    const std::string epoch = sail::vehicle_model::format_epoch(sample_fix(k));
    out->write(epoch);
    sent += epoch;
  }
  const std::string got = read_bytes(fd, sent.size());
  ::close(fd);
  EXPECT_EQ(got, sent);  // raw: CR LF intact, nothing echoed or translated
  int n = 0;
  for (const std::string& line : lines_of(got)) {
    const auto parsed = sail::firmware::parse_nmea(line);
    EXPECT_TRUE(well_formed(parsed)) << parsed.error;
    ++n;
  }
  EXPECT_EQ(n, 40);
  EXPECT_EQ(out->stats().bytes_written, sent.size());
  EXPECT_EQ(out->stats().dropped_writes, 0u);
}

TEST(VmGpsOutput, PtySymlink) {
  const std::string dir = temp_dir();
  const std::string link = dir + "/gps0";
  {
    auto out = sail::vehicle_model::open_gps_output("pty:" + link);
    EXPECT_EQ(out->reader_path(), link);
    ASSERT_TRUE(std::filesystem::is_symlink(link));
    EXPECT_EQ("pty:" + std::filesystem::read_symlink(link).string(), out->uri());
    const int fd = ::open(link.c_str(), O_RDONLY | O_NOCTTY);
    ASSERT_GE(fd, 0);
    const std::string s = sail::vehicle_model::format_rmc(sample_fix(1));
    out->write(s);
    EXPECT_EQ(read_bytes(fd, s.size()), s);
    ::close(fd);
    // A second plant replaces a stale symlink (here: the live one).
    auto again = sail::vehicle_model::open_gps_output("pty:" + link);
    EXPECT_EQ("pty:" + std::filesystem::read_symlink(link).string(), again->uri());
  }
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link)));
  std::ofstream(dir + "/file") << "x";
  try {
    sail::vehicle_model::open_gps_output("pty:" + dir + "/file");
    ADD_FAILURE() << "replaced a regular file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exists and is not a symlink"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST(VmGpsOutput, PtyDropsWhileNobodyHasItOpen) {
  auto out = sail::vehicle_model::open_gps_output("pty:");
  const std::string s = sail::vehicle_model::format_epoch(sample_fix(3));
  for (int i = 0; i < 100; ++i) out->write(s);
  EXPECT_EQ(out->stats().bytes_written, 0u);
  EXPECT_EQ(out->stats().dropped_writes, 100u);
  EXPECT_EQ(out->stats().clients, 0u);
  // A late reader gets fresh sentences only, nothing from before it opened.
  const int fd = ::open(out->reader_path().c_str(), O_RDONLY | O_NOCTTY);
  ASSERT_GE(fd, 0);
  const std::string fresh = sail::vehicle_model::format_epoch(sample_fix(4));
  out->write(fresh);
  EXPECT_EQ(out->stats().clients, 1u);
  EXPECT_EQ(read_bytes(fd, fresh.size()), fresh);
  ::close(fd);
  out->write(fresh);
  EXPECT_EQ(out->stats().clients, 0u);
  EXPECT_EQ(out->stats().dropped_writes, 101u);
}

TEST(VmGpsOutput, PtyNeverBlocksOnAReaderThatDoesNotRead) {
  auto out = sail::vehicle_model::open_gps_output("pty:");
  const int fd = ::open(out->reader_path().c_str(), O_RDONLY | O_NOCTTY);
  ASSERT_GE(fd, 0);
  const std::string s = sail::vehicle_model::format_epoch(sample_fix(3));
  const int writes = 50000;  // 7 MB, far more than a pty buffers
  for (int i = 0; i < writes; ++i) out->write(s);
  const auto st = out->stats();
  EXPECT_EQ(st.writes, static_cast<std::uint64_t>(writes));
  EXPECT_GT(st.dropped_writes, 0u);
  EXPECT_EQ(st.bytes_written + st.dropped_bytes + st.pending_bytes, static_cast<std::uint64_t>(writes) * s.size());
  // What reaches the reader is whole sentences: drain, then one more write completes a
  // partly written sentence before its own.
  std::string got = read_bytes(fd, st.bytes_written);
  ASSERT_EQ(got.size(), st.bytes_written);
  out->write(s);
  got += read_bytes(fd, st.pending_bytes + s.size());
  ::close(fd);
  EXPECT_EQ(got.size() % s.size(), 0u);
  std::size_t n = 0;
  for (const std::string& line : lines_of(got)) {
    ASSERT_TRUE(well_formed(sail::firmware::parse_nmea(line))) << line;
    ++n;
  }
  EXPECT_EQ(n, 2 * got.size() / s.size());
}

TEST(VmGpsOutput, TcpServesEveryClient) {
  auto out = sail::vehicle_model::open_gps_output("tcp://127.0.0.1:0");
  const std::uint16_t port = port_of(*out);
  ASSERT_NE(port, 0);
  EXPECT_EQ(out->uri(), "tcp://127.0.0.1:" + std::to_string(port));
  out->write(sail::vehicle_model::format_rmc(sample_fix(0)));  // nobody connected: goes nowhere
  const int a = connect_to(port), b = connect_to(port);
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  std::string sent;
  for (int k = 1; k <= 10; ++k) {
    const std::string epoch = sail::vehicle_model::format_epoch(sample_fix(k));
    out->write(epoch);
    sent += epoch;
  }
  EXPECT_EQ(out->stats().clients, 2u);
  EXPECT_EQ(read_bytes(a, sent.size()), sent);
  EXPECT_EQ(read_bytes(b, sent.size()), sent);
  // A client that leaves is dropped; the other keeps receiving.
  ::close(a);
  for (int i = 0; i < 200 && out->stats().clients == 2; ++i) out->write(sail::vehicle_model::format_gga(sample_fix(i)));
  EXPECT_EQ(out->stats().clients, 1u);
  EXPECT_GT(read_bytes(b, 1).size(), 0u);
  ::close(b);
}

TEST(VmGpsOutput, TcpClientThatDoesNotReadDoesNotBlock) {
  auto out = sail::vehicle_model::open_gps_output("tcp://localhost:0");
  const int c = connect_to(port_of(*out));
  ASSERT_GE(c, 0);
  const std::string s = sail::vehicle_model::format_epoch(sample_fix(2));
  for (int i = 0; i < 100000; ++i) out->write(s);  // 14 MB: more than the socket buffers
  const auto st = out->stats();
  EXPECT_GT(st.dropped_writes, 0u);
  EXPECT_EQ(st.clients, 1u);
  ::close(c);
}

TEST(VmGpsOutput, FileAppendsRawSentences) {
  const std::string dir = temp_dir();
  const std::string path = dir + "/gps.nmea";
  const std::string a = sail::vehicle_model::format_epoch(sample_fix(1)), b = sail::vehicle_model::format_epoch(sample_fix(2));
  {
    auto out = sail::vehicle_model::open_gps_output("file:" + path);
    EXPECT_EQ(out->uri(), "file:" + path);
    out->write(a);
  }
  sail::vehicle_model::open_gps_output("file:" + path)->write(b);
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), a + b);
  std::filesystem::remove_all(dir);
  EXPECT_THROW(sail::vehicle_model::open_gps_output("file:/nonexistent-dir/x.nmea"), std::runtime_error);
}

TEST(VmGpsOutput, SerialUriAndErrors) {
  auto u = sail::vehicle_model::parse_gps_output_uri("serial:/dev/ttyUSB0?baud=9600");
  EXPECT_EQ(u.kind, sail::vehicle_model::GpsOutputKind::serial);
  EXPECT_EQ(u.path, "/dev/ttyUSB0");
  EXPECT_EQ(u.baud, 9600);
  EXPECT_EQ(sail::vehicle_model::parse_gps_output_uri("serial:/dev/ttyACM0").baud, 115200);
  EXPECT_EQ(sail::vehicle_model::parse_gps_output_uri("serial:/dev/ttyACM0?baud=115200").baud, 115200);
  auto err = [](const std::string& uri) {
    try {
      sail::vehicle_model::open_gps_output(uri);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(err("serial:/dev/ttyUSB0?baud=1234"),
            "GPS output \"serial:/dev/ttyUSB0?baud=1234\": baud: expected 4800, 9600, 19200, 38400, 57600 or "
            "115200, got \"1234\"");
  EXPECT_NE(err("serial:/dev/ttyUSB0?speed=9600").find("unknown option \"speed\" (expected baud)"), std::string::npos);
  EXPECT_NE(err("serial:?baud=9600").find("expected serial:/dev/DEVICE"), std::string::npos);
  EXPECT_EQ(err("serial:/nonexistent/ttyUSB9"),
            "GPS output serial:/nonexistent/ttyUSB9: cannot open: No such file or directory");
  EXPECT_NE(err("serial:/dev/null").find("serial:/dev/null: not a serial device"), std::string::npos);
}

TEST(VmGpsOutput, UriErrors) {
  auto err = [](const std::string& uri) {
    try {
      sail::vehicle_model::parse_gps_output_uri(uri);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(err("udp://127.0.0.1:1").find("expected pty:[LINK], serial:DEVICE[?baud=N], tcp://HOST:PORT, file:PATH or -"),
            std::string::npos);
  EXPECT_NE(err("tcp://127.0.0.1").find("expected tcp://HOST:PORT"), std::string::npos);
  EXPECT_NE(err("tcp://127.0.0.1:70000").find("port: expected 0..65535, got \"70000\""), std::string::npos);
  EXPECT_NE(err("tcp://example.com:5000").find("host: expected a dotted IPv4 address or localhost"), std::string::npos);
  EXPECT_NE(err("file:").find("expected file:PATH"), std::string::npos);
  EXPECT_EQ(sail::vehicle_model::parse_gps_output_uri("-").kind, sail::vehicle_model::GpsOutputKind::standard_output);
  EXPECT_EQ(sail::vehicle_model::parse_gps_output_uri("pty:").path, "");
  EXPECT_EQ(sail::vehicle_model::open_gps_output("-")->uri(), "-");
}
