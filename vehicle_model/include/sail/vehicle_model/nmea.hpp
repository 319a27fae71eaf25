// NMEA 0183 (v2.3 field layout) RMC and GGA, as the plant's GPS writes them (nmea.cpp).
// Reading them is the firmware's job (sail/firmware/nmea.hpp, the product's parser).
//
// Formats written (talker "GP" by default):
//   $GPRMC,hhmmss.ss,A,ddmm.mmmm,N,dddmm.mmmm,W,k.kk,c.cc,ddmmyy,,,A*hh<CR><LF>
//   $GPGGA,hhmmss.ss,ddmm.mmmm,N,dddmm.mmmm,W,q,nn,h.hh,a.a,M,g.g,M,,*hh<CR><LF>
// time UTC rounded to 0.01 s; minutes of arc with 4 decimals (0.0001' = 0.19 m of
// latitude); speed over ground in knots, course over ground in degrees true, 2 decimals;
// hh = XOR of every character between '$' and '*', two upper-case hex digits. Without a
// fix (quality 0) RMC says V / mode N and GGA quality 0, with the position, speed, course
// and altitude fields empty, as receivers do.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace sail::vehicle_model {

inline constexpr double kMpsPerKnot = 1852.0 / 3600.0;  // international nautical mile per hour
inline constexpr std::size_t kNmeaMaxSentenceLength = 82;  // '$' to <LF> inclusive (NMEA 0183)

struct GpsFix {
  std::int64_t utc_ns = 0;  // UTC, ns since 1970-01-01 (leap seconds not counted, as POSIX)
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double speed_mps = 0.0;
  double course_deg = 0.0;  // true
  int fix_quality = 1;      // GGA: 0 invalid, 1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float, 6 estimated
  int satellites = 10;
  double hdop = 0.9;
  double altitude_m = 0.0;          // above mean sea level
  double geoid_separation_m = 0.0;  // geoid above the WGS84 ellipsoid
};

struct NmeaFormat {
  std::string talker = "GP";  // two upper-case letters or digits
  int minute_decimals = 4;    // 1..6
};

// One sentence each, "$...*hh\r\n". Throw std::invalid_argument naming the field for a
// value that cannot be written (non-finite, latitude beyond +-90, negative speed, ...).
std::string format_rmc(const GpsFix& fix, const NmeaFormat& format = {});
std::string format_gga(const GpsFix& fix, const NmeaFormat& format = {});
// RMC then GGA: what the GPS sends every epoch.
std::string format_epoch(const GpsFix& fix, const NmeaFormat& format = {});
// The same sentences appended to `out` (no string of their own: the plant's GPS writes
// 10 epochs a second). All or nothing: a throw leaves `out` as it was.
void append_rmc(std::string& out, const GpsFix& fix, const NmeaFormat& format = {});
void append_gga(std::string& out, const GpsFix& fix, const NmeaFormat& format = {});
void append_epoch(std::string& out, const GpsFix& fix, const NmeaFormat& format = {});
// "$" + body + "*hh\r\n".
std::string nmea_frame(std::string_view body);

// XOR of the characters of `body` (what lies between '$' and '*').
constexpr std::uint8_t nmea_checksum(std::string_view body) {
  std::uint8_t c = 0;
  for (char ch : body) c ^= static_cast<std::uint8_t>(ch);
  return c;
}

}  // namespace sail::vehicle_model
