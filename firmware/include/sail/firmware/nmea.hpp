#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace sail::firmware {

// The firmware's own NMEA 0183 reader for what gps2vsl needs from a GPS: RMC and GGA
// positions. Every sentence must carry its '*hh' checksum (XOR of the characters between
// '$' and '*') and it is checked; other sentence types are recognised and ignored.
// Pure: no I/O, no clock (times are the caller's).
enum class NmeaStatus {
  fix,           // RMC with status A or GGA with quality > 0: `fix` holds the position
  no_fix,        // a well-formed RMC (status V) or GGA (quality 0) without a position
  other,         // a well-formed sentence of another type (GSV, VTG, ...): ignored
  bad_checksum,  // the '*hh' does not match the sentence
  malformed,     // not a sentence, or a field that cannot be read
};

std::string_view to_string(NmeaStatus s) noexcept;

struct NmeaFix {
  double lat_deg = 0.0;  // WGS84, north positive
  double lon_deg = 0.0;  // WGS84, east positive
  std::optional<double> speed_mps;   // RMC speed over ground
  std::optional<double> course_deg;  // RMC course over ground, true
  bool from_rmc = false;
};

struct NmeaResult {
  NmeaStatus status = NmeaStatus::malformed;
  NmeaFix fix;          // valid when status == fix
  std::string type;     // "RMC", "GGA", "GSV", ... (empty when unreadable)
  std::string error;    // why, for bad_checksum and malformed
};

// Parses one line, with or without its CR LF.
NmeaResult parse_nmea(std::string_view line);

}  // namespace sail::firmware
