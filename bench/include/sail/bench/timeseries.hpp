#pragma once

#include <filesystem>
#include <iosfwd>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace sail::bench {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Gantry id of a sample when the firmware has no gantry g_r (gps2vsl Idle). Real ids are >= 1.
inline constexpr int kNoGantry = 0;

// What the firmware's command came from at a sample.
enum class ControlMode {
  off,      // controls not allowed: the firmware sends no command (or zero)
  nominal,  // u_cmd follows the P controller (u_nom <= u_safe)
  cbf,      // the safety filter cut the command (u_safe < u_nom)
  aeb,      // the firmware's emergency braking commanded the car's full braking
};

std::string_view to_string(ControlMode m) noexcept;
// Throws std::invalid_argument naming the text and the accepted words.
ControlMode parse_control_mode(std::string_view text);

// One row of the bench's 10 Hz time series (timeseries.csv). SI units. Absent values are
// NaN (doubles) or kNoGantry; they are written as empty CSV fields.
struct Sample {
  double t_s = 0;             // simulated time since the start of the run
  double mile_marker = kNaN;  // ego position along the corridor (westbound: falling)
  double v = kNaN;            // ego speed, m/s
  double v_gr = kNaN;         // posted speed the firmware follows (gantry g_r), m/s; NaN while
                              // it follows the driver's set speed or the measured speed
  double ramp = kNaN;         // ramped setpoint after the mux, m/s
  double u_nom = kNaN;        // P controller output, m/s^2
  double u_safe = kNaN;       // CBF output, m/s^2 (+inf when no lead constrains)
  double u_cmd = kNaN;        // command sent on ACC_CONTROL, m/s^2
  ControlMode mode = ControlMode::off;
  int gantry = kNoGantry;        // the firmware's gantry g_r
  double lead_gap_m = kNaN;      // radar lead distance, NaN when no lead
  double lead_speed_mps = kNaN;  // lead speed, NaN when no lead
  double pilot_v = kNaN;         // human-driven pilot car's speed, NaN when there is none
  bool engaged = false;            // controls allowed (libpanda rules)
  bool in_corridor = false;        // gps2vsl: inside the polygon, heading westbound
  bool cbf_active = false;         // the safety filter is binding
  bool driver_intervened = false;  // the driver pressed gas or brake, or has the car
  bool collision = false;          // the ego overlaps its leader
  double time_gap_s = kNaN;        // lead_gap_m / v, NaN when no lead

  friend bool operator==(const Sample&, const Sample&) = default;
};

// The CSV header, columns in this fixed order.
std::string_view timeseries_csv_header() noexcept;

// Writes the header and one line per sample. Doubles are printed in their shortest form
// that reads back to the same bits (std::to_chars), so a read gives identical samples; NaN
// is an empty field, infinities are "inf"/"-inf", booleans 0/1, mode a word.
void write_timeseries_csv(std::ostream& out, const std::vector<Sample>& samples);
// Reads what the writer writes and nothing looser: a number field is empty (NaN), "inf",
// "-inf" or a finite number (not "nan", "INF", 1e999); t_s is finite and rises row by row.
// Throws std::runtime_error "<source>:<line>: <what>" on a bad header, field count or field.
std::vector<Sample> read_timeseries_csv(std::istream& in, const std::string& source_name);

// File versions; they throw std::runtime_error naming the path when it cannot be opened.
void write_timeseries_file(const std::filesystem::path& path, const std::vector<Sample>& samples);
std::vector<Sample> read_timeseries_file(const std::filesystem::path& path);

// Samples compare equal field by field, but NaN != NaN; this treats NaN as equal to NaN
// (what a CSV round trip must preserve).
bool same_sample(const Sample& a, const Sample& b) noexcept;

}  // namespace sail::bench
