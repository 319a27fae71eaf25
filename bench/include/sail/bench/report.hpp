#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sail/bench/analysis.hpp"
#include "sail/corridor/corridor.hpp"
#include "sail/bench/timeseries.hpp"

namespace sail::bench {

// What report.json says about the run itself.
struct RunInfo {
  std::string scenario;
  std::uint64_t seed = 0;
  std::string mode = "lockstep";  // lockstep | processes | vm | replay ...
  double simulated_s = 0;
  double wall_s = 0;  // the only figure that varies between runs of one seed
};

// The corridor's gantries are drawn in the figures and, through gantry_mile_markers, give
// the analysis each gantry's mile marker; only id and mile_marker are read.
using corridor::Gantry;
std::map<int, double> gantry_mile_markers(const std::vector<Gantry>& gantries);

// report.json, keys exactly: scenario, seed, mode, simulated_s, wall_s, events, rise,
// fall, rise_from_gantry, fall_from_gantry, rise_from_feed, fall_from_feed, variability,
// safety, compliance, settle_tolerance_mps. Figures are rounded (times, speeds, gaps to
// 1e-4; percentages to 1e-2; fractions to 1e-6) so the file reads well; NaN becomes null.
// Each event: kind, t_s (the ingestion), from_mps, to_mps, duration_s (null unless
// complete), constrained, plus complete, end, gantry (null when none),
// reached_before_gantry (null when not applicable), t_gantry_s, t_feed_s, trigger
// ("gantry", "feed" or null) and duration_from_gantry_s / duration_from_feed_s (the
// duration from the start that triggered it). The *_from_* objects: count, min_s, max_s,
// mean_s of those durations and lag_min_s, lag_max_s, lag_mean_s of start -> ingestion.
nlohmann::json make_report_json(const RunInfo& run, const Analysis& analysis);
// The text written to report.json: keys sorted, two-space indent, a final newline; the
// same JSON gives the same bytes.
std::string report_json_text(const nlohmann::json& report);

struct HtmlOptions {
  std::vector<Gantry> gantries;       // drawn in the speed-over-mile-marker figure
  // Draw only the gantries the firmware selected during the run (ids in the samples'
  // gantry column), so a corridor table with both directions shows the travelled ones;
  // all of them when no sample names a gantry.
  bool only_selected_gantries = true;
  double gantry_threshold_mi = 0.15;  // gps2vsl picks a gantry this far before it
  int max_points = 1200;              // per line: longer series are min/max decimated
  // The feed's postings (AnalysisConfig::postings), listed in mph and m/s; none: no table.
  std::vector<FeedPosting> postings;
};

// The figures `old_report` has and `rebuilt` does not: each path ("safety.min_gap_m",
// "variability[0].pilot_mean_mps", "events") where the old report holds a number (or a
// non-empty array) and the rebuilt one null, nothing, or an empty array. What
// `sail-bench report DIR` refuses to lose without --force.
std::vector<std::string> figures_lost(const nlohmann::json& old_report, const nlohmann::json& rebuilt);

// report.html: one self-contained page (no scripts, no network): (a) speed, ramp and
// posted speed over time, (b) speed over mile marker with the gantries and their
// thresholds, (c) control mode over time, (d) pilot-versus-ego variability (left out, and
// said so, when no segment has the pilot's speed), each an inline SVG at the page's width
// (the speed axes in m/s on the left, mph on the right), then the rise/fall, events (with
// what "before gantry" and the starts mean) and safety tables.
std::string make_report_html(const RunInfo& run, const Analysis& analysis, const std::vector<Sample>& samples,
                             const HtmlOptions& options = {});

}  // namespace sail::bench
