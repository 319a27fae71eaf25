#include <gtest/gtest.h>

#include <charconv>
#include <cstring>

#include "fw_test_util.hpp"
#include "sail/firmware/lead.hpp"
#include "sail/firmware/nmea.hpp"
#include "sail/vehicle_model/nmea.hpp"

namespace sail::firmware {
namespace {

std::array<RadarTrack, kRadarTracks> tracks() {
  std::array<RadarTrack, kRadarTracks> t{};
  for (auto& x : t) x = RadarTrack{0, 0, 0, false, 0.0};
  return t;
}

TEST(FwLead, NoLeadAt252) {
  auto t = tracks();
  const LeadSelector s;
  EXPECT_FALSE(s.step({252.0, &t, 20.0}).lead);
  EXPECT_FALSE(s.step({std::nullopt, &t, 20.0}).lead);
  EXPECT_TRUE(s.step({251.0, &t, 20.0}).lead);
}

TEST(FwLead, RelativeSpeedFromTheMatchingTrack) {
  auto t = tracks();
  t[3] = RadarTrack{40.6, 0.3, -2.5, true, 0.01};   // within 1 m and 0.5 m lateral
  t[5] = RadarTrack{40.2, 3.5, 5.0, true, 0.01};    // next lane: not it
  t[7] = RadarTrack{42.0, 0.0, 1.0, true, 0.01};    // 2 m off: not it
  const LeadSelector s;
  const LeadOutputs o = s.step({40.0, &t, 20.0});
  ASSERT_TRUE(o.lead);
  EXPECT_EQ(o.track, 3);
  EXPECT_DOUBLE_EQ(o.lead->spacing_m, 40.0);
  EXPECT_DOUBLE_EQ(o.lead->lead_speed_mps, 17.5);
  // The closest of two matches wins; invalid and stale tracks never match.
  t[8] = RadarTrack{40.1, -0.2, -1.0, true, 0.01};
  EXPECT_EQ(s.step({40.0, &t, 20.0}).track, 8);
  t[8].valid = false;
  EXPECT_EQ(s.step({40.0, &t, 20.0}).track, 3);
  t[3].age_s = 0.6;
  const LeadOutputs none = s.step({40.0, &t, 20.0});
  EXPECT_EQ(none.track, -1);
  ASSERT_TRUE(none.lead);  // distance known, relative speed taken as 0
  EXPECT_DOUBLE_EQ(none.lead->lead_speed_mps, 20.0);
}

TEST(FwLead, EdgesOfTheMatch) {
  auto t = tracks();
  t[0] = RadarTrack{41.0, 0.5, 1.0, true, 0.0};
  const LeadSelector s;
  EXPECT_EQ(s.step({40.0, &t, 10.0}).track, 0);  // exactly 1 m and 0.5 m: matches
  t[0].lat_dist_m = 0.52;
  EXPECT_EQ(s.step({40.0, &t, 10.0}).track, -1);
}

// DSU_CRUISE (5 Hz) is older than the tracks (20 Hz): closing at 10 m/s, a track 0.2 s
// fresher is 2 m nearer. Carried back to the DSU frame's time it matches; as they stand it
// does not, and the relative speed would fall to 0 just when the lead brakes hardest.
TEST(FwLead, TracksAreMatchedAtTheDsuFramesTime) {
  auto t = tracks();
  t[2] = RadarTrack{28.0, 0.0, -10.0, true, 0.0};  // now; at the DSU frame it was 30 m
  const LeadSelector s;
  LeadInputs in{30.0, &t, 25.0};
  EXPECT_EQ(s.step(in).track, -1);  // compared as they stand: 2 m apart
  in.lead_age_s = 0.2;
  const LeadOutputs o = s.step(in);
  EXPECT_EQ(o.track, 2);
  ASSERT_TRUE(o.lead);
  EXPECT_DOUBLE_EQ(o.lead->lead_speed_mps, 15.0);
  // A track older than the DSU frame is carried forward; an opening gap the other way.
  t[2] = RadarTrack{31.5, 0.0, 5.0, true, 0.3};  // 0.1 s before the DSU frame: 32.0 then
  in.lead_age_s = 0.2;
  EXPECT_EQ(s.step(in).track, -1);  // 32.0 is 2 m from 30
  t[2].long_dist_m = 30.5;            // 31.0 at the DSU frame: within 1 m
  EXPECT_EQ(s.step(in).track, 2);
}

TEST(FwNmea, RmcAndGga) {
  const NmeaResult r = parse_nmea(test::rmc(36.0491722, -86.6656115, 25.0, 270.0) + "\r\n");
  ASSERT_EQ(r.status, NmeaStatus::fix) << r.error;
  EXPECT_EQ(r.type, "RMC");
  EXPECT_NEAR(r.fix.lat_deg, 36.0491722, 1e-6);
  EXPECT_NEAR(r.fix.lon_deg, -86.6656115, 1e-6);
  EXPECT_NEAR(*r.fix.speed_mps, 25.0, 0.01);
  EXPECT_DOUBLE_EQ(*r.fix.course_deg, 270.0);
  const NmeaResult g = parse_nmea(test::gga(36.1, -86.7));
  ASSERT_EQ(g.status, NmeaStatus::fix) << g.error;
  EXPECT_NEAR(g.fix.lat_deg, 36.1, 1e-6);
  EXPECT_EQ(parse_nmea(test::gga(36.1, -86.7, 0)).status, NmeaStatus::no_fix);
  EXPECT_EQ(parse_nmea(test::nmea_frame("GPRMC,120000.00,V,,,,,,,121226,,,N")).status, NmeaStatus::no_fix);
  EXPECT_EQ(parse_nmea(test::nmea_frame("GPGSV,3,1,11,03,03,111,00")).status, NmeaStatus::other);
}

TEST(FwNmea, BadChecksumsAndGarbage) {
  std::string s = test::rmc(36.0, -86.0);
  s[10] = s[10] == '1' ? '2' : '1';
  const NmeaResult r = parse_nmea(s);
  EXPECT_EQ(r.status, NmeaStatus::bad_checksum);
  EXPECT_EQ(r.error.rfind("checksum mismatch: sentence says *", 0), 0u) << r.error;
  EXPECT_EQ(parse_nmea("garbage").status, NmeaStatus::malformed);
  EXPECT_EQ(parse_nmea("garbage").error, "does not start with '$'");
  EXPECT_EQ(parse_nmea("$GPRMC,1,A").error, "missing checksum ('*hh')");
  EXPECT_EQ(parse_nmea("").error, "empty line");
  EXPECT_EQ(parse_nmea(std::string("$GP\x01RMC*00")).status, NmeaStatus::malformed);
  EXPECT_EQ(parse_nmea(test::nmea_frame("GPRMC,120000.00,A,36x,N,08600.0000,W,1,1,121226,,,A")).error,
            "RMC latitude: expected ddmm.mmmm, got \"36x\"");
  EXPECT_EQ(parse_nmea(test::nmea_frame("GPGGA,120000.00,3600.0000,N,08600.0000,Q,1,10,0.9,1,M,1,M,,")).error,
            "GGA E/W: expected E or W, got \"Q\"");
}

TEST(FwNmea, ReadsWhatThePlantWrites) {
  sail::vehicle_model::GpsFix fix;
  fix.utc_ns = 1797000000LL * 1000000000LL;
  fix.lat_deg = 36.0491722;
  fix.lon_deg = -86.6656115;
  fix.speed_mps = 29.1;
  fix.course_deg = 231.5;
  const std::string epoch = sail::vehicle_model::format_epoch(fix);
  const std::size_t lf = epoch.find('\n');
  const NmeaResult rmc = parse_nmea(epoch.substr(0, lf + 1));
  const NmeaResult gga = parse_nmea(epoch.substr(lf + 1));
  ASSERT_EQ(rmc.status, NmeaStatus::fix) << rmc.error;
  ASSERT_EQ(gga.status, NmeaStatus::fix) << gga.error;
  EXPECT_NEAR(rmc.fix.lat_deg, fix.lat_deg, 2e-6);
  EXPECT_NEAR(gga.fix.lon_deg, fix.lon_deg, 2e-6);
  EXPECT_NEAR(*rmc.fix.speed_mps, 29.1, 0.01);
}

TEST(FwNmea, NumbersAreTheCorrectlyRoundedDecimals) {
  // The fields are read as the double nearest their decimal text, bit for bit what
  // std::from_chars gives, whether short (read by integer arithmetic) or long (16+ digits,
  // read by from_chars itself).
  auto number = [](const char* text) {
    double v = 0.0;
    std::from_chars(text, text + std::strlen(text), v);
    return v;
  };
  const NmeaResult r =
      parse_nmea(test::nmea_frame("GPRMC,120000.00,A,3602.9503,N,08639.9367,W,56.48,301.23,121226,,,A"));
  ASSERT_EQ(r.status, NmeaStatus::fix) << r.error;
  EXPECT_EQ(r.fix.lat_deg, 36.0 + number("02.9503") / 60.0);
  EXPECT_EQ(r.fix.lon_deg, -(86.0 + number("39.9367") / 60.0));
  EXPECT_EQ(*r.fix.speed_mps, number("56.48") * 1852.0 / 3600.0);
  EXPECT_EQ(*r.fix.course_deg, number("301.23"));
  const NmeaResult lng =
      parse_nmea(test::nmea_frame("GPRMC,1,A,3602.95031234567891,N,08639.9,W,0.10000000000000001,7.,1,,,A"));
  ASSERT_EQ(lng.status, NmeaStatus::fix) << lng.error;
  EXPECT_EQ(lng.fix.lat_deg, 36.0 + number("02.95031234567891") / 60.0);
  EXPECT_EQ(lng.fix.lon_deg, -(86.0 + number("39.9") / 60.0));
  EXPECT_EQ(*lng.fix.speed_mps, number("0.10000000000000001") * 1852.0 / 3600.0);
  EXPECT_EQ(*lng.fix.course_deg, 7.0);  // "7." is a number too
  EXPECT_EQ(parse_nmea(test::nmea_frame("GPRMC,120000.00,A,3602.9503,N,08639.9367,W,-1.5,0,121226,,,A")).error,
            "RMC speed: expected a number >= 0");
  EXPECT_EQ(parse_nmea(test::nmea_frame("GPRMC,120000.00,A,3602.9503,N,08639.9367,W,1.5.1,0,121226,,,A")).error,
            "RMC speed: expected a number >= 0");
}

}  // namespace
}  // namespace sail::firmware
