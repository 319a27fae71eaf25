#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sail::bench {

// One figure of a report outside its band.
struct BandFailure {
  std::string figure;   // e.g. "i24_morning rise.count"
  std::string message;  // e.g. "i24_morning rise.count = 3, band >= 5"

  friend bool operator==(const BandFailure&, const BandFailure&) = default;
};

// Checks report.json (make_report_json's layout) against the scenario's bands. The bands
// file format is documented in bench/bands.json's "about" and in bands.cpp; in short:
//   {"settle_tolerance_mps": X (default 0.5),
//    "loosened": {"modes": [...], "duration_factor": F},
//    "scenarios": {NAME: {"rise"|"fall": {"count_min", "duration_s": [lo, hi],
//                                           "mean_s": {"target", "tolerance_pct"},
//                                           "steps": [{"step_mps", "count_min", "duration_s"}]},
//                         "variability": {"ego_below_pilot_every_segment": true},
//                         "safety": {"collisions_max", "min_time_gap_s_above", "min_gap_m_above"},
//                         "target_before_gantry": true}}}
// When the report's mode is one of loosened.modes, every duration range [lo, hi] becomes
// [lo / F, hi * F] and every mean tolerance is multiplied by F (real-time noise).
// Returns no failure when every figure is in its band. A scenario without bands, or a
// bands file or report missing a field the band needs, is a failure too (never a silent
// pass), and so is a band handed a figure it cannot judge ("SCENARIO: cannot judge ..."):
// a null minimum gap, a safety band on a report that cannot show safety (context), a
// duration range over no counted event without a count_min, a scenario entry with no band.
// The report's settle_tolerance_mps (absent: 0.5) must equal the bands file's.
struct BandsContext {
  // Why the report cannot show collisions and the lead gap (its 0 and nulls are not
  // figures), e.g. a report rebuilt from a bus log without the plant's log; "" when it can.
  std::string safety_not_observed;
};
std::vector<BandFailure> check_bands(const nlohmann::json& bands, const std::string& scenario,
                                     const nlohmann::json& report, const BandsContext& context = {});

// The rise/fall tolerance a bands file's durations are written for: its top-level
// "settle_tolerance_mps", else kDefaultSettleTolerance. Throws std::invalid_argument
// ("WHERE: settle_tolerance_mps: must be a speed above 0 m/s, got ...") on a bad value.
inline constexpr double kDefaultSettleTolerance = 0.5;
double bands_settle_tolerance(const nlohmann::json& bands, const std::string& where);

}  // namespace sail::bench
