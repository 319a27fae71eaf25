// NMEA 0183 RMC/GGA as the plant's GPS writes them, read back by the firmware's parser.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "sail/firmware/nmea.hpp"
#include "sail/vehicle_model/nmea.hpp"

namespace {

using sail::vehicle_model::format_gga;
using sail::vehicle_model::format_rmc;
using sail::firmware::NmeaStatus;
using sail::firmware::parse_nmea;
using sail::vehicle_model::GpsFix;

// 2022-11-16 12:34:56.70 UTC
constexpr std::int64_t kUtc = 1668602096700000000LL;

GpsFix known_fix() {
  GpsFix f;
  f.utc_ns = kUtc;
  f.lat_deg = 36.0512345;   // 36 deg 3.07407'
  f.lon_deg = -86.6712345;  // 86 deg 40.27407' W
  f.speed_mps = 29.0576;    // 56.4835 kn
  f.course_deg = 301.234;
  f.fix_quality = 1;
  f.satellites = 10;
  f.hdop = 0.9;
  f.altitude_m = 180.0;
  f.geoid_separation_m = -30.0;
  return f;
}

// The fields between the address and the '*' (the firmware's parser reads only the
// position, speed and course; the writer's other fields are checked as text).
std::vector<std::string> fields(const std::string& sentence) {
  std::vector<std::string> out;
  const std::string body = sentence.substr(1, sentence.find('*') - 1);
  for (std::size_t start = body.find(',') + 1;;) {
    const std::size_t comma = body.find(',', start);
    out.push_back(body.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

// hhmmss.ss and ddmmyy (yy 80-99 -> 19yy, 00-79 -> 20yy) as ns since 1970.
std::int64_t utc_ns_of(const std::string& hhmmss, const std::string& ddmmyy) {
  using namespace std::chrono;
  const int yy = std::stoi(ddmmyy.substr(4, 2));
  const year_month_day date{year{yy >= 80 ? 1900 + yy : 2000 + yy}, month{static_cast<unsigned>(std::stoi(ddmmyy.substr(2, 2)))},
                            day{static_cast<unsigned>(std::stoi(ddmmyy.substr(0, 2)))}};
  const auto t = hours{std::stoi(hhmmss.substr(0, 2))} + minutes{std::stoi(hhmmss.substr(2, 2))} +
                 milliseconds{std::llround(std::stod(hhmmss.substr(4)) * 1000.0)};
  return duration_cast<nanoseconds>(sys_days{date}.time_since_epoch() + t).count();
}

}  // namespace

TEST(VmNmea, ChecksumOfTheSpecExamples) {
  // The classic examples of the NMEA 0183 reference (GGA *47, RMC *6A).
  EXPECT_EQ(sail::vehicle_model::nmea_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"), 0x47);
  EXPECT_EQ(sail::vehicle_model::nmea_checksum("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"), 0x6A);
  EXPECT_EQ(sail::vehicle_model::nmea_frame("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
            "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n");
}

TEST(VmNmea, FormatsAKnownFixExactly) {
  // By hand: 36.0512345 deg = 36 deg 3.07407' -> "3603.0741,N"; 86.6712345 deg W =
  // 86 deg 40.27407' -> "08640.2741,W"; 29.0576 m/s / (1852/3600) = 56.4835 kn -> "56.48";
  // 2022-11-16 -> "161122"; XOR of the body -> 79 (RMC), 6F (GGA).
  EXPECT_EQ(format_rmc(known_fix()),
            "$GPRMC,123456.70,A,3603.0741,N,08640.2741,W,56.48,301.23,161122,,,A*79\r\n");
  EXPECT_EQ(format_gga(known_fix()),
            "$GPGGA,123456.70,3603.0741,N,08640.2741,W,1,10,0.90,180.0,M,-30.0,M,,*6F\r\n");
  EXPECT_EQ(sail::vehicle_model::format_epoch(known_fix()), format_rmc(known_fix()) + format_gga(known_fix()));
}

TEST(VmNmea, AppendsTheSameSentencesAllOrNothing) {
  std::string out = "kept|";
  sail::vehicle_model::append_rmc(out, known_fix());
  sail::vehicle_model::append_gga(out, known_fix(), {"GN", 6});
  std::string expected = "kept|";
  expected.append(format_rmc(known_fix())).append(format_gga(known_fix(), {"GN", 6}));
  EXPECT_EQ(out, expected);
  out = "kept|";
  sail::vehicle_model::append_epoch(out, known_fix());
  expected = "kept|";
  expected.append(sail::vehicle_model::format_epoch(known_fix()));
  EXPECT_EQ(out, expected);
  // A value GGA cannot write: RMC was fine, but the epoch leaves nothing behind.
  GpsFix bad = known_fix();
  bad.hdop = 100.0;
  out = "kept|";
  EXPECT_THROW(sail::vehicle_model::append_epoch(out, bad), std::invalid_argument);
  EXPECT_EQ(out, "kept|");
  bad = known_fix();
  bad.speed_mps = -1.0;
  EXPECT_THROW(sail::vehicle_model::append_rmc(out, bad), std::invalid_argument);
  EXPECT_EQ(out, "kept|");
  // The longest speed a double holds still makes one (long) sentence.
  bad.speed_mps = 1e300;
  const std::string huge = format_rmc(bad);
  EXPECT_EQ(huge, sail::vehicle_model::nmea_frame(huge.substr(1, huge.size() - 6)));  // its own checksum
  EXPECT_NE(huge.find(",A,3603.0741,N,08640.2741,W,1943844492440604"), std::string::npos) << huge;
  EXPECT_GT(huge.size(), 300u);
}

TEST(VmNmea, FormatsWithoutAFix) {
  GpsFix f = known_fix();
  f.fix_quality = 0;
  f.satellites = 0;
  f.hdop = 99.99;
  EXPECT_EQ(format_rmc(f), "$GPRMC,123456.70,V,,,,,,,161122,,,N*7A\r\n");
  EXPECT_EQ(format_gga(f), "$GPGGA,123456.70,,,,,0,00,99.99,,,,,,*66\r\n");
  EXPECT_EQ(parse_nmea(format_rmc(f)).status, NmeaStatus::no_fix);
  EXPECT_EQ(parse_nmea(format_gga(f)).status, NmeaStatus::no_fix);
}

TEST(VmNmea, HemispheresRoundingAndTalker) {
  GpsFix f = known_fix();
  f.lat_deg = -33.8688;  // 33 deg 52.128' S
  f.lon_deg = 151.2093;  // 151 deg 12.558' E
  const std::string s = format_gga(f, {"GN", 4});
  EXPECT_EQ(s.substr(0, 42), "$GNGGA,123456.70,3352.1280,S,15112.5580,E,");
  // Minutes that round up to 60 carry into the degrees.
  f.lat_deg = 35.999999999;
  f.lon_deg = -86.999999999;
  EXPECT_NE(format_rmc(f).find(",3600.0000,N,08700.0000,W,"), std::string::npos) << format_rmc(f);
  // Five decimals when asked.
  f = known_fix();
  EXPECT_NE(format_rmc(f, {"GP", 5}).find(",3603.07407,N,08640.27407,W,"), std::string::npos);
  // The time rounds to 0.01 s and carries into the date: 2022-12-31 23:59:59.996.
  f.utc_ns = 1672531199996000000LL;
  EXPECT_EQ(format_rmc(f).substr(0, 17), "$GPRMC,000000.00,");
  EXPECT_NE(format_rmc(f).find(",010123,"), std::string::npos) << format_rmc(f);
  // Course 359.996 prints as 0.00, not 360.00; negative courses wrap.
  f.course_deg = 359.996;
  EXPECT_NE(format_rmc(f).find(",0.00,010123,"), std::string::npos) << format_rmc(f);
  f.course_deg = -90.0;
  EXPECT_NE(format_rmc(f).find(",270.00,"), std::string::npos);
}

TEST(VmNmea, FormatRejectsValuesItCannotWrite) {
  auto msg = [](GpsFix f, sail::vehicle_model::NmeaFormat fmt = {}) {
    try {
      format_rmc(f, fmt);
      format_gga(f, fmt);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  GpsFix f = known_fix();
  f.lat_deg = 91.0;
  EXPECT_NE(msg(f).find("RMC latitude"), std::string::npos);
  f = known_fix();
  f.speed_mps = -1.0;
  EXPECT_NE(msg(f).find("RMC speed"), std::string::npos);
  f = known_fix();
  f.lon_deg = std::nan("");
  EXPECT_NE(msg(f).find("longitude"), std::string::npos);
  f = known_fix();
  f.satellites = 100;
  EXPECT_NE(msg(f).find("GGA satellites"), std::string::npos);
  EXPECT_NE(msg(known_fix(), {"gps", 4}).find("talker"), std::string::npos);
  EXPECT_NE(msg(known_fix(), {"GP", 9}).find("minute_decimals"), std::string::npos);
}

TEST(VmNmea, RoundTripWithinQuantisation) {
  std::mt19937_64 rng(20221116);
  std::uniform_real_distribution<double> lat(-89.9, 89.9), lon(-179.9, 179.9), speed(0.0, 80.0),
      course(0.0, 360.0), hdop(0.5, 20.0), alt(-100.0, 3000.0);
  // ddmmyy covers 1980-2079.
  std::uniform_int_distribution<std::int64_t> utc(315532800LL * 1000000000LL, 3471292800LL * 1000000000LL - 1);
  std::uniform_int_distribution<int> sats(4, 30);
  for (int i = 0; i < 5000; ++i) {
    GpsFix f;
    f.utc_ns = utc(rng);
    f.lat_deg = lat(rng);
    f.lon_deg = lon(rng);
    f.speed_mps = speed(rng);
    f.course_deg = course(rng);
    f.fix_quality = 1 + i % 2;
    f.satellites = sats(rng);
    f.hdop = hdop(rng);
    f.altitude_m = alt(rng);
    f.geoid_separation_m = -30.0;
    const std::string rmc_text = format_rmc(f), gga_text = format_gga(f);
    ASSERT_LE(rmc_text.size(), sail::vehicle_model::kNmeaMaxSentenceLength);
    ASSERT_LE(gga_text.size(), sail::vehicle_model::kNmeaMaxSentenceLength);
    const auto rmc = parse_nmea(rmc_text);
    ASSERT_EQ(rmc.status, NmeaStatus::fix) << rmc_text << ": " << rmc.error;
    const auto gga = parse_nmea(gga_text);
    ASSERT_EQ(gga.status, NmeaStatus::fix) << gga_text << ": " << gga.error;
    const double q = 0.5e-4 / 60.0 + 1e-12;  // half of 0.0001 minute, in degrees
    ASSERT_NEAR(rmc.fix.lat_deg, f.lat_deg, q) << rmc_text;
    ASSERT_NEAR(rmc.fix.lon_deg, f.lon_deg, q) << rmc_text;
    ASSERT_NEAR(gga.fix.lat_deg, f.lat_deg, q);
    ASSERT_NEAR(gga.fix.lon_deg, f.lon_deg, q);
    ASSERT_NEAR(*rmc.fix.speed_mps, f.speed_mps, 0.005 * sail::vehicle_model::kMpsPerKnot + 1e-12);
    const double dc = std::remainder(*rmc.fix.course_deg - f.course_deg, 360.0);
    ASSERT_LE(std::abs(dc), 0.005 + 1e-9);
    const auto r = fields(rmc_text), g = fields(gga_text);
    ASSERT_LE(std::llabs(utc_ns_of(r[0], r[8]) - f.utc_ns), 5000000) << rmc_text;
    ASSERT_EQ(r[0], g[0]);
    ASSERT_EQ(std::stoi(g[5]), f.fix_quality);
    ASSERT_EQ(std::stoi(g[6]), f.satellites);
    ASSERT_NEAR(std::stod(g[7]), f.hdop, 0.005 + 1e-12);
    ASSERT_NEAR(std::stod(g[8]), f.altitude_m, 0.05 + 1e-9);
    ASSERT_EQ(r[11], f.fix_quality == 2 ? "D" : "A");
  }
}

