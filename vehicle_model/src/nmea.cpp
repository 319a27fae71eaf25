#include "sail/vehicle_model/nmea.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ratio>
#include <stdexcept>

namespace sail::vehicle_model {

namespace {

// Number formatting without printf (GPS output runs 10 times a second per receiver, and
// snprintf's %f was most of its cost): zero-padded integers, and fixed decimals through
// std::to_chars, which rounds exactly like printf's %.Nf. Each sentence is written into
// one stack buffer (no string per field) and appended to the output once.
struct Buf {
  // 82 characters with the defaults; the room is for what the checks let through: every
  // field is bounded except RMC's speed, a finite double (up to 309 digits in %.2f).
  char c[512];
  std::size_t n = 0;
  void put(char ch) { c[n++] = ch; }
  void put(std::string_view s) {
    std::memcpy(c + n, s.data(), s.size());
    n += s.size();
  }
  void put_uint(std::uint64_t v, int width) {
    char digits[24];
    int k = 0;
    do {
      digits[k++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v);
    for (int i = k; i < width; ++i) c[n++] = '0';
    while (k) c[n++] = digits[--k];
  }
  void put_fixed(double v, int decimals) {
    const auto r = std::to_chars(c + n, c + sizeof c, v, std::chars_format::fixed, decimals);
    n = static_cast<std::size_t>(r.ptr - c);
  }
};

// hhmmss.ss and ddmmyy of a UTC instant rounded to 0.01 s (a carry reaches the date too).
struct UtcFields {
  std::int64_t cs_of_day;
  std::chrono::year_month_day date;
};

UtcFields utc_fields(std::int64_t utc_ns) {
  using namespace std::chrono;
  using centiseconds = duration<std::int64_t, std::centi>;
  const centiseconds t = floor<centiseconds>(nanoseconds{utc_ns} + milliseconds{5});
  const days day = floor<days>(t);
  return {(t - day).count(), year_month_day{sys_days{day}}};
}

void put_time(Buf& b, const UtcFields& u) {
  b.put_uint(static_cast<std::uint64_t>(u.cs_of_day / 360000), 2);
  b.put_uint(static_cast<std::uint64_t>(u.cs_of_day / 6000 % 60), 2);
  b.put_uint(static_cast<std::uint64_t>(u.cs_of_day / 100 % 60), 2);
  b.put('.');
  b.put_uint(static_cast<std::uint64_t>(u.cs_of_day % 100), 2);
}

// "$<talker><type>hhmmss.ss": the start both sentences share; returns the UTC fields.
UtcFields open_sentence(Buf& b, const NmeaFormat& format, const char* type, std::int64_t utc_ns) {
  const UtcFields utc = utc_fields(utc_ns);
  b.put('$');
  b.put(format.talker);
  b.put(type);
  put_time(b, utc);
  return utc;
}

void put_date(Buf& b, const UtcFields& u) {
  b.put_uint(static_cast<unsigned>(u.date.day()), 2);
  b.put_uint(static_cast<unsigned>(u.date.month()), 2);
  b.put_uint(static_cast<std::uint64_t>(((static_cast<int>(u.date.year()) % 100) + 100) % 100), 2);
}

// '$' is in b.c[0]: appends "*hh\r\n" (XOR of what lies between '$' and '*') and the
// sentence to `out`.
void finish(Buf& b, std::string& out) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  const unsigned sum = nmea_checksum(std::string_view(b.c + 1, b.n - 1));
  b.put('*');
  b.put(kHex[(sum >> 4) & 0xF]);
  b.put(kHex[sum & 0xF]);
  b.put('\r');
  b.put('\n');
  out.append(b.c, b.n);
}

[[noreturn]] void fail(const char* sentence, const char* field, const std::string& what) {
  throw std::invalid_argument(std::string(sentence) + " " + field + ": " + what);
}
// The message is built only when the check fails: formatting runs 10 times a second per
// GPS and used to spend a third of its time printing numbers for errors never thrown.
#define SAIL_NMEA_REQUIRE(ok, sentence, field, what) \
  do {                                               \
    if (!(ok)) fail(sentence, field, what);          \
  } while (0)

void check_format(const NmeaFormat& format, const char* sentence) {
  bool ok = format.talker.size() == 2;
  for (char c : format.talker) ok = ok && ((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'));
  SAIL_NMEA_REQUIRE(ok, sentence, "talker", "expected two upper-case letters or digits, got \"" + format.talker + "\"");
  SAIL_NMEA_REQUIRE(format.minute_decimals >= 1 && format.minute_decimals <= 6, sentence, "minute_decimals",
          "expected 1..6, got " + std::to_string(format.minute_decimals));
}

// "ddmm.mmmm,N" / "dddmm.mmmm,W" with the minutes rounded to `decimals` places (the
// rounding carries into the degrees, never printing 60 minutes).
void put_angle(Buf& b, double value_deg, bool latitude, int decimals) {
  std::int64_t scale = 1;
  for (int i = 0; i < decimals; ++i) scale *= 10;
  const std::int64_t units = std::llround(std::abs(value_deg) * 60.0 * static_cast<double>(scale));
  const std::int64_t per_deg = 60 * scale;
  const std::int64_t deg = units / per_deg;
  const std::int64_t rem = units % per_deg;
  b.put_uint(static_cast<std::uint64_t>(deg), latitude ? 2 : 3);
  b.put_uint(static_cast<std::uint64_t>(rem / scale), 2);
  b.put('.');
  b.put_uint(static_cast<std::uint64_t>(rem % scale), decimals);
  b.put(',');
  b.put(latitude ? (value_deg < 0.0 ? 'S' : 'N') : (value_deg < 0.0 ? 'W' : 'E'));
}

void check_position(const GpsFix& fix, const char* sentence) {
  SAIL_NMEA_REQUIRE(std::isfinite(fix.lat_deg) && std::abs(fix.lat_deg) <= 90.0, sentence, "latitude",
          "expected -90..90 degrees, got " + std::to_string(fix.lat_deg));
  SAIL_NMEA_REQUIRE(std::isfinite(fix.lon_deg) && std::abs(fix.lon_deg) <= 180.0, sentence, "longitude",
          "expected -180..180 degrees, got " + std::to_string(fix.lon_deg));
}

char mode_indicator(int quality) {
  switch (quality) {
    case 0: return 'N';
    case 2: return 'D';
    case 4: return 'R';
    case 5: return 'F';
    case 6: return 'E';
    default: return 'A';
  }
}

}  // namespace

std::string nmea_frame(std::string_view body) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  const unsigned sum = nmea_checksum(body);
  std::string s;
  s.reserve(body.size() + 6);
  s += '$';
  s += body;
  s += '*';
  s += kHex[(sum >> 4) & 0xF];
  s += kHex[sum & 0xF];
  s += "\r\n";
  return s;
}

void append_rmc(std::string& out, const GpsFix& fix, const NmeaFormat& format) {
  // Every check before the first character: a throw leaves `out` as it was.
  check_format(format, "RMC");
  SAIL_NMEA_REQUIRE(fix.fix_quality >= 0 && fix.fix_quality <= 8, "RMC", "fix_quality",
          "expected 0..8, got " + std::to_string(fix.fix_quality));
  const bool valid = fix.fix_quality > 0;
  double course = 0.0;
  if (valid) {
    check_position(fix, "RMC");
    SAIL_NMEA_REQUIRE(std::isfinite(fix.speed_mps) && fix.speed_mps >= 0.0, "RMC", "speed",
            "expected a finite speed >= 0 m/s, got " + std::to_string(fix.speed_mps));
    SAIL_NMEA_REQUIRE(std::isfinite(fix.course_deg), "RMC", "course", "expected a finite course");
    course = std::fmod(fix.course_deg, 360.0);
    if (course < 0.0) course += 360.0;
    if (std::round(course * 100.0) >= 36000.0) course = 0.0;  // 359.996 would print 360.00
  }
  Buf b;
  const UtcFields utc = open_sentence(b, format, "RMC,", fix.utc_ns);
  b.put(valid ? ",A," : ",V,");
  if (valid) {
    put_angle(b, fix.lat_deg, true, format.minute_decimals);
    b.put(',');
    put_angle(b, fix.lon_deg, false, format.minute_decimals);
    b.put(',');
    b.put_fixed(fix.speed_mps / kMpsPerKnot, 2);
    b.put(',');
    b.put_fixed(course, 2);
    b.put(',');
  } else {
    b.put(",,,,,,");
  }
  put_date(b, utc);
  b.put(",,,");
  b.put(mode_indicator(fix.fix_quality));
  finish(b, out);
}

void append_gga(std::string& out, const GpsFix& fix, const NmeaFormat& format) {
  // Every check before the first character: a throw leaves `out` as it was.
  check_format(format, "GGA");
  SAIL_NMEA_REQUIRE(fix.fix_quality >= 0 && fix.fix_quality <= 8, "GGA", "fix_quality",
          "expected 0..8, got " + std::to_string(fix.fix_quality));
  SAIL_NMEA_REQUIRE(fix.satellites >= 0 && fix.satellites <= 99, "GGA", "satellites",
          "expected 0..99, got " + std::to_string(fix.satellites));
  SAIL_NMEA_REQUIRE(std::isfinite(fix.hdop) && fix.hdop >= 0.0 && fix.hdop < 100.0, "GGA", "hdop",
          "expected 0..99.99, got " + std::to_string(fix.hdop));
  const bool valid = fix.fix_quality > 0;
  if (valid) {
    check_position(fix, "GGA");
    SAIL_NMEA_REQUIRE(std::isfinite(fix.altitude_m) && std::abs(fix.altitude_m) < 1e5, "GGA", "altitude",
            "expected a finite altitude, got " + std::to_string(fix.altitude_m));
    SAIL_NMEA_REQUIRE(std::isfinite(fix.geoid_separation_m) && std::abs(fix.geoid_separation_m) < 1e3, "GGA",
            "geoid_separation", "expected a finite separation, got " + std::to_string(fix.geoid_separation_m));
  }
  Buf b;
  open_sentence(b, format, "GGA,", fix.utc_ns);
  b.put(',');
  if (valid) {
    put_angle(b, fix.lat_deg, true, format.minute_decimals);
    b.put(',');
    put_angle(b, fix.lon_deg, false, format.minute_decimals);
    b.put(',');
    b.put_uint(static_cast<std::uint64_t>(fix.fix_quality), 1);
    b.put(',');
    b.put_uint(static_cast<std::uint64_t>(fix.satellites), 2);
    b.put(',');
    b.put_fixed(fix.hdop, 2);
    b.put(',');
    b.put_fixed(fix.altitude_m, 1);
    b.put(",M,");
    b.put_fixed(fix.geoid_separation_m, 1);
    b.put(",M,,");
  } else {
    b.put(",,,,0,");
    b.put_uint(static_cast<std::uint64_t>(fix.satellites), 2);
    b.put(',');
    b.put_fixed(fix.hdop, 2);
    b.put(",,,,,,");
  }
  finish(b, out);
}

void append_epoch(std::string& out, const GpsFix& fix, const NmeaFormat& format) {
  const std::size_t start = out.size();
  append_rmc(out, fix, format);
  try {
    append_gga(out, fix, format);
  } catch (...) {
    out.resize(start);  // all or nothing, as format_epoch
    throw;
  }
}

std::string format_rmc(const GpsFix& fix, const NmeaFormat& format) {
  std::string s;
  append_rmc(s, fix, format);
  return s;
}

std::string format_gga(const GpsFix& fix, const NmeaFormat& format) {
  std::string s;
  append_gga(s, fix, format);
  return s;
}

std::string format_epoch(const GpsFix& fix, const NmeaFormat& format) {
  std::string s;
  append_epoch(s, fix, format);
  return s;
}

}  // namespace sail::vehicle_model
