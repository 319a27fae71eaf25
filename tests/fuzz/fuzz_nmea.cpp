// The firmware's NMEA reader on one arbitrary line. Invariants: a sentence it accepts
// (fix, no_fix, other) carries its correct '*hh'; bad_checksum and malformed say why; a fix
// is a finite position in range whose degrees are exactly what the plain reading of its
// fields gives (std::from_chars, the reference for the reader's fast path).
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sail/firmware/nmea.hpp"

using namespace sail::firmware;

namespace {
double plain(std::string_view s) {
  double v = NAN;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return NAN;
  return v;
}

// ddmm.mmmm (latitude) or dddmm.mmmm with its hemisphere, read the plain way.
double reference_angle(std::string_view value, std::string_view hemi, bool latitude) {
  const std::size_t dd = latitude ? 2 : 3;
  if (value.size() <= dd) return NAN;
  const double deg = plain(value.substr(0, dd)) + plain(value.substr(dd)) / 60.0;
  return (hemi == "S" || hemi == "W") ? -deg : deg;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view line(reinterpret_cast<const char*>(data), size);
  NmeaResult r = parse_nmea(line);
  if ((r.status == NmeaStatus::bad_checksum || r.status == NmeaStatus::malformed) != !r.error.empty()) __builtin_trap();
  if (r.status == NmeaStatus::bad_checksum || r.status == NmeaStatus::malformed) return 0;
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  const std::size_t star = line.find('*');
  if (line.empty() || line[0] != '$' || star == std::string_view::npos || star + 3 != line.size()) __builtin_trap();
  unsigned sum = 0;
  for (char c : line.substr(1, star - 1)) sum ^= static_cast<unsigned char>(c);
  if (std::stoul(std::string(line.substr(star + 1)), nullptr, 16) != sum) __builtin_trap();
  if (r.status != NmeaStatus::fix) return 0;
  const NmeaFix& f = r.fix;
  if (!std::isfinite(f.lat_deg) || !std::isfinite(f.lon_deg) || std::abs(f.lat_deg) > 90 || std::abs(f.lon_deg) > 180)
    __builtin_trap();
  if (f.speed_mps && !std::isfinite(*f.speed_mps)) __builtin_trap();
  if (f.course_deg && !std::isfinite(*f.course_deg)) __builtin_trap();
  std::vector<std::string_view> fields;
  for (std::string_view body = line.substr(1, star - 1);;) {
    const std::size_t comma = body.find(',');
    fields.push_back(body.substr(0, comma));
    if (comma == std::string_view::npos) break;
    body.remove_prefix(comma + 1);
  }
  const std::size_t at = f.from_rmc ? 3 : 2;  // RMC: time, status, lat...; GGA: time, lat...
  if (fields.size() < at + 4) __builtin_trap();
  if (reference_angle(fields[at], fields[at + 1], true) != f.lat_deg) __builtin_trap();
  if (reference_angle(fields[at + 2], fields[at + 3], false) != f.lon_deg) __builtin_trap();
  return 0;
}
