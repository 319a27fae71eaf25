#include "sail/firmware/nmea.hpp"

#include <charconv>
#include <cstdint>
#include <cstdio>
#include <system_error>

namespace sail::firmware {

std::string_view to_string(NmeaStatus s) noexcept {
  switch (s) {
    case NmeaStatus::fix: return "fix";
    case NmeaStatus::no_fix: return "no_fix";
    case NmeaStatus::other: return "other";
    case NmeaStatus::bad_checksum: return "bad_checksum";
    case NmeaStatus::malformed: return "malformed";
  }
  return "unknown";
}

namespace {

constexpr std::size_t kMaxSentence = 82;  // '$' to LF inclusive (NMEA 0183)

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Exact powers of ten (every one up to 1e22 is a double).
constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};

bool plain_number(std::string_view s, double& v) {
  if (s.empty()) return false;
  bool digit = false, dot = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c >= '0' && c <= '9') digit = true;
    else if (c == '.' && !dot) dot = true;
    else if (c == '-' && i == 0) continue;
    else return false;
  }
  if (!digit) return false;
  // The usual field ("3603.0741", "1.25", "270.00"): digits, then optionally a dot and more
  // digits, 15 digits at most. Its integer over a power of ten is one correctly rounded
  // division of two exact doubles: the double nearest the decimal, which is what
  // from_chars gives too (same bits), at a fraction of its cost (it ran 10 times per fix).
  {
    const bool negative = s[0] == '-';
    std::size_t i = negative ? 1 : 0, int_digits = 0, frac_digits = 0;
    std::uint64_t mantissa = 0;
    for (; i < s.size() && s[i] != '.'; ++i, ++int_digits) mantissa = mantissa * 10 + static_cast<unsigned>(s[i] - '0');
    const bool has_dot = i < s.size();
    if (has_dot)
      for (++i; i < s.size(); ++i, ++frac_digits) mantissa = mantissa * 10 + static_cast<unsigned>(s[i] - '0');
    if (int_digits > 0 && (!has_dot || frac_digits > 0) && int_digits + frac_digits <= 15) {
      const double x = static_cast<double>(mantissa) / kPow10[frac_digits];
      v = negative ? -x : x;
      return true;
    }
  }
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

// ddmm.mmmm / dddmm.mmmm with its hemisphere; false with `why` on a bad field.
bool angle(std::string_view value, std::string_view hemi, bool latitude, double& out, std::string& why) {
  const std::size_t deg_digits = latitude ? 2 : 3;
  const std::size_t dot = value.find('.');
  const std::size_t whole = dot == std::string_view::npos ? value.size() : dot;
  double deg = 0.0, min = 0.0;
  // The usual field, "ddmm.mmmm" with 1 to 12 decimals, in one pass: the degrees are an
  // integer, the minutes the integer of their digits over a power of ten, which is what
  // plain_number gives for each part (below).
  bool read = false;
  const std::size_t int_len = deg_digits + 2, n = value.size();
  if (dot == int_len && n >= int_len + 2 && n <= int_len + 13) {
    std::uint64_t d = 0, m = 0;
    read = true;
    for (std::size_t i = 0; i < n && read; ++i) {
      if (i == int_len) continue;
      const char c = value[i];
      if (c < '0' || c > '9') read = false;
      else if (i < deg_digits) d = d * 10 + static_cast<unsigned>(c - '0');
      else m = m * 10 + static_cast<unsigned>(c - '0');
    }
    if (read) {
      deg = static_cast<double>(d);
      min = static_cast<double>(m) / kPow10[n - int_len - 1];
    }
  }
  if (!read) {
    double v = 0.0;
    if (whole != deg_digits + 2 || !plain_number(value, v) || value[0] == '-') {
      why = std::string(latitude ? "latitude" : "longitude") + ": expected " + (latitude ? "ddmm.mmmm" : "dddmm.mmmm") +
            ", got \"" + std::string(value) + "\"";
      return false;
    }
    plain_number(value.substr(0, deg_digits), deg);
    plain_number(value.substr(deg_digits), min);
  }
  if (min >= 60.0 || deg + min / 60.0 > (latitude ? 90.0 : 180.0)) {
    why = std::string(latitude ? "latitude" : "longitude") + ": out of range, got \"" + std::string(value) + "\"";
    return false;
  }
  out = deg + min / 60.0;
  if (latitude ? hemi == "S" : hemi == "W") {
    out = -out;
  } else if (!(latitude ? hemi == "N" : hemi == "E")) {
    why = std::string(latitude ? "N/S" : "E/W") + ": expected " + (latitude ? "N or S" : "E or W") + ", got \"" +
          std::string(hemi) + "\"";
    return false;
  }
  return true;
}

}  // namespace

NmeaResult parse_nmea(std::string_view line) {
  NmeaResult r;
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  auto fail = [&](NmeaStatus st, std::string why) {
    r.status = st;
    r.error = std::move(why);
    return r;
  };
  if (line.empty()) return fail(NmeaStatus::malformed, "empty line");
  if (line[0] != '$') return fail(NmeaStatus::malformed, "does not start with '$'");
  if (line.size() + 2 > kMaxSentence) return fail(NmeaStatus::malformed, "longer than 82 characters");
  const std::size_t star = line.find('*');
  if (star == std::string_view::npos) return fail(NmeaStatus::malformed, "missing checksum ('*hh')");
  if (line.size() != star + 3) return fail(NmeaStatus::malformed, "expected two hex digits after '*'");
  const int hi = hex_value(line[star + 1]), lo = hex_value(line[star + 2]);
  if (hi < 0 || lo < 0) return fail(NmeaStatus::malformed, "expected two hex digits after '*'");
  const std::string_view body = line.substr(1, star - 1);
  // The fields, in place, found in the same pass as the checksum: a sentence of at most
  // 79 characters between '$' and '*' has at most 80 of them. Offsets and lengths only,
  // left uninitialised past the count.
  struct Fields {
    const char* body;
    std::uint8_t start[kMaxSentence], length[kMaxSentence];
    std::size_t n = 0;
    std::size_t size() const { return n; }
    std::string_view operator[](std::size_t i) const { return std::string_view(body + start[i], length[i]); }
  } f;
  f.body = body.data();
  unsigned sum = 0;
  std::size_t field_start = 0;
  for (std::size_t i = 0; i < body.size(); ++i) {
    const char c = body[i];
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u > 0x7e || c == '$') return fail(NmeaStatus::malformed, "invalid character in sentence");
    sum ^= u;
    if (c == ',') {
      f.start[f.n] = static_cast<std::uint8_t>(field_start);
      f.length[f.n] = static_cast<std::uint8_t>(i - field_start);
      ++f.n;
      field_start = i + 1;
    }
  }
  f.start[f.n] = static_cast<std::uint8_t>(field_start);
  f.length[f.n] = static_cast<std::uint8_t>(body.size() - field_start);
  ++f.n;
  const unsigned given = static_cast<unsigned>(hi * 16 + lo);
  if (given != sum) {
    char buf[80];
    std::snprintf(buf, sizeof buf, "checksum mismatch: sentence says *%02X, computed *%02X", given, sum);
    return fail(NmeaStatus::bad_checksum, buf);
  }
  const std::string_view address = f[0];
  if (address.size() < 3) return fail(NmeaStatus::malformed, "address field too short");
  r.type = std::string(address.substr(address.size() - 3));
  std::string why;
  if (r.type == "RMC") {
    // RMC: time, status, lat, N/S, lon, E/W, speed kn, course, date, ...
    if (f.size() < 10) return fail(NmeaStatus::malformed, "RMC: expected at least 10 fields");
    if (f[2] != "A" && f[2] != "V") return fail(NmeaStatus::malformed, "RMC status: expected A or V");
    if (f[2] == "V" || f[3].empty() || f[5].empty()) {
      r.status = NmeaStatus::no_fix;
      return r;
    }
    if (!angle(f[3], f[4], true, r.fix.lat_deg, why) || !angle(f[5], f[6], false, r.fix.lon_deg, why))
      return fail(NmeaStatus::malformed, "RMC " + why);
    double v = 0.0;
    if (!f[7].empty()) {
      if (!plain_number(f[7], v) || v < 0) return fail(NmeaStatus::malformed, "RMC speed: expected a number >= 0");
      r.fix.speed_mps = v * 1852.0 / 3600.0;
    }
    if (!f[8].empty()) {
      if (!plain_number(f[8], v) || v < 0 || v >= 360) return fail(NmeaStatus::malformed, "RMC course: expected 0..360");
      r.fix.course_deg = v;
    }
    r.fix.from_rmc = true;
    r.status = NmeaStatus::fix;
    return r;
  }
  if (r.type == "GGA") {
    // GGA: time, lat, N/S, lon, E/W, quality, ...
    if (f.size() < 7) return fail(NmeaStatus::malformed, "GGA: expected at least 7 fields");
    double q = 0.0;
    if (!plain_number(f[6], q) || q < 0 || q > 8) return fail(NmeaStatus::malformed, "GGA fix quality: expected 0-8");
    if (q == 0 || f[2].empty() || f[4].empty()) {
      r.status = NmeaStatus::no_fix;
      return r;
    }
    if (!angle(f[2], f[3], true, r.fix.lat_deg, why) || !angle(f[4], f[5], false, r.fix.lon_deg, why))
      return fail(NmeaStatus::malformed, "GGA " + why);
    r.status = NmeaStatus::fix;
    return r;
  }
  r.status = NmeaStatus::other;
  return r;
}

}  // namespace sail::firmware
