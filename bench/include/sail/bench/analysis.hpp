#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sail/bench/timeseries.hpp"

namespace sail::bench {

// A stretch of the corridor for the variability table. `from_mm` is where the ego enters
// it, `to_mm` where it leaves (westbound: from_mm > to_mm). A sample belongs to it when its
// mile marker lies between the two, both ends included (a sample on a shared boundary
// counts in the first segment that holds it).
struct Segment {
  std::string name;
  double from_mm = 0;
  double to_mm = 0;
};

// A posting the VSL feed accepted: from t_s (run time) on, the gantry's limit is mph.
struct FeedPosting {
  int gantry = 0;
  double mph = 0;
  double t_s = 0;
};

// A scripted hazard of a scenario (traffic.lead's brake, traffic.cut_ins), for the
// question the safety sweep asks of every collision: could the car have avoided it?
struct Hazard {
  enum class Kind { lead_brake, cut_in };
  Kind kind = Kind::lead_brake;
  double t_s = 0;                // brake onset, or the cut-in
  double lead_decel_mps2 = 0;    // lead_brake: < 0 (a cut-in holds its speed: 0)
  double lead_to_speed_mps = 0;  // lead_brake: it brakes down to this, then holds it
};

struct AnalysisConfig {
  // An event ends when the speed first comes within this of the new v_gr (the paper's
  // rise/fall time). Default: 0.5 m/s. A user's own bands may be defined at
  // another one (`--settle-tolerance`, a bands file's "settle_tolerance_mps"); report.json
  // records the one used, so a report says what its durations mean.
  double tolerance_mps = 0.5;
  // A change of the ingested v_gr by at least this starts an event; smaller wobbles (float
  // noise, mph rounding) do not. Postings move in 5 mph = 2.24 m/s steps.
  double change_epsilon_mps = 0.1;
  // Compliance counts a sample as compliant when |v - v_gr| <= this.
  double compliance_band_mps = 1.0;
  // The variability segments. Empty: three equal thirds of the run's mile-marker span, in
  // the direction of travel, named "mm A-B" (two decimals).
  std::vector<Segment> segments;
  // Optional gantry table, id -> mile marker, for "target reached before the gantry" and
  // for the gantry-crossing start of each event.
  std::map<int, double> gantry_mile_markers;
  // gps2vsl's threshold: a gantry becomes g_r this far before it (the crossing start).
  double gantry_threshold_mi = 0.15;
  // The feed's postings in time order (the feed-change start); empty: unknown.
  std::vector<FeedPosting> postings;
  // The CBF's safe gap t_min v + s_min (the firmware config's cbf.t_min_s, cbf.s_min_m)
  // that Safety's violation figures measure against.
  double cbf_t_min_s = 2.0, cbf_s_min_m = 15.0;
  // The scenario's scripted hazards and the reference manoeuvre that judges them (see
  // avoidance_min_gap_m): braking at avoid_brake_mps2 after avoid_lag_s (the car's lag).
  std::vector<Hazard> hazards;
  double avoid_lag_s = 0, avoid_brake_mps2 = 3.5;
  // Whether the samples' collision flag was observed (the plant's state: lockstep, or a
  // recording with its plant log); false: Safety::collisions is unknown, not 0.
  bool collisions_observed = true;
};

enum class EventKind { rise, fall };
std::string_view to_string(EventKind k) noexcept;

// How an event ended.
enum class EventEnd {
  reached,      // the speed came within tolerance of to_mps: complete, has a duration
  superseded,   // another v_gr change came first
  interrupted,  // controls stopped being allowed or the ego left the corridor
  run_ended,    // the series ended first
  // The speed was already within tolerance of to_mps when it was ingested (a v_gr change
  // back to a target the speed had not yet left): no response to time, not counted.
  already_within,
};
std::string_view to_string(EventEnd e) noexcept;

// What made an event's new limit apply to the ego, the later of: the ego crossing the
// threshold of the gantry g_r (its posting was already in the feed), or the feed changing
// that gantry's posting (the gantry was already reached). none: neither is known.
enum class EventTrigger { none, gantry, feed };
std::string_view to_string(EventTrigger t) noexcept;

// One rise or fall, as the paper measures it.
struct Event {
  EventKind kind = EventKind::rise;
  double t_s = 0;           // when the new v_gr was ingested
  double from_mps = 0;      // the previous v_gr
  double to_mps = 0;        // the new v_gr
  double v_start_mps = 0;   // the ego speed at t_s
  double duration_s = kNaN; // t of the first sample within tolerance minus t_s; NaN unless reached
  EventEnd end = EventEnd::run_ended;
  double t_end_s = kNaN;    // time of the sample that ended it (any end but run_ended)
  bool constrained = false; // cbf_active or driver_intervened at any sample from t_s to the end
  int gantry = kNoGantry;   // the gantry g_r at t_s (whose posting was ingested)
  // Only when the gantry's mile marker is known and the gantry was still ahead of the ego
  // at t_s: whether the speed was reached before the ego passed under it (false when the
  // event did not complete). Empty otherwise (same-gantry update after passing it, or no
  // gantry table).
  std::optional<bool> reached_before_gantry;
  // The event's two earlier starts (NaN when unknown), next to t_s, the ingestion:
  // t_gantry_s: the ego (its true position) crossed the threshold gantry_threshold_mi
  //   before the gantry g_r, interpolated between samples; NaN without a gantry table, or
  //   when the run started past it. It can follow t_s by a sample when GPS noise made the
  //   firmware see the crossing early.
  // t_feed_s: the posting that carries to_mps (the first of the gantry's run of postings
  //   of that speed up to t_s) appeared in the feed; NaN when the gantry had no posting up
  //   to t_s (its default limit, in the feed before the run) or none of that speed.
  double t_gantry_s = kNaN;
  double t_feed_s = kNaN;
  EventTrigger trigger = EventTrigger::none;
  // Complete events measured from the start that triggered them (NaN otherwise):
  // t_end_s - t_gantry_s when trigger is gantry, t_end_s - t_feed_s when it is feed.
  double duration_from_gantry_s = kNaN;
  double duration_from_feed_s = kNaN;

  [[nodiscard]] bool complete() const noexcept { return end == EventEnd::reached; }
  // Counted in the rise/fall statistics.
  [[nodiscard]] bool counted() const noexcept { return complete() && !constrained; }
};

// Statistics over the counted (complete, unconstrained) events of one kind. min/max/mean
// are NaN when count is 0.
struct DurationStats {
  int count = 0;
  double min_s = kNaN;
  double max_s = kNaN;
  double mean_s = kNaN;
};

// The counted events of one kind whose trigger is one start, measured from that start:
// `duration` to the speed within tolerance, `lag` to the ingestion (t_s - start: the part
// of the duration the pipeline took: detection, fetch, snapshot age).
struct StartStats {
  DurationStats duration;
  DurationStats lag;
};

// One row of the pilot-versus-ego variability table. Means and population standard
// deviations over the samples in the segment that have both speeds (the pilot's speed at
// the same instants, binned by the ego's position). reduction_pct = 100 (1 - CV_ego /
// CV_pilot) with CV = std / mean: positive when the ego's speed varies less, relative to
// its mean, than the pilot's (the paper's 10-25%). NaN when undefined (no samples, or a
// pilot CV below 1e-6: a pilot at constant speed up to rounding has nothing to reduce).
struct VariabilityRow {
  std::string segment;
  int samples = 0;
  double pilot_mean_mps = kNaN;
  double pilot_std_mps = kNaN;
  double ego_mean_mps = kNaN;
  double ego_std_mps = kNaN;
  double reduction_pct = kNaN;
};

struct Safety {
  int collisions = 0;              // rising edges of the collision flag
  bool collisions_observed = true;  // false: no plant state, collisions unknown (null in report.json)
  double min_gap_m = kNaN;         // smallest lead gap over the run; NaN when never a lead
  double min_time_gap_s = kNaN;    // smallest time gap; NaN when never a lead
  double cbf_active_fraction = 0;  // engaged samples with the CBF binding / engaged samples
  // The CBF's safe gap h = gap - (t_min v + s_min) < 0 on engaged samples with a lead: the
  // deepest violation (m, and as a fraction of t_min v + s_min at that sample) and the
  // time spent in violation while moving (s, v >= 0.1 m/s, each sample standing for the
  // interval to the next: standing behind a stopped lead inside s_min is not counted).
  double cbf_violation_max_m = 0, cbf_violation_max_fraction = 0, cbf_violation_s = 0;
  // The hazards (AnalysisConfig::hazards): how many, and the reference manoeuvre's
  // smallest gap over them (NaN without one; <= 0: the car could not have avoided a
  // collision), its hazard's time and the state there (first sample at or after it).
  int hazards = 0;
  double avoid_min_gap_m = kNaN, hazard_t_s = kNaN, hazard_gap_m = kNaN, hazard_v_mps = kNaN, hazard_lead_v_mps = kNaN;
  // No hazard, or the manoeuvre avoids every one: a collision is the controller's failure.
  [[nodiscard]] bool avoidable() const noexcept { return hazards == 0 || avoid_min_gap_m > 0; }
};

// The reference avoidance manoeuvre: from gap_m, the ego holds v_mps for lag_s and then
// brakes at brake_mps2 (> 0) to a stop; the lead, at lead_v_mps, brakes at
// lead_decel_mps2 (<= 0; 0 holds its speed) down to lead_to_speed_mps and holds it. The
// smallest gap on the way (m, integrated at 1 ms; <= 0: it could not avoid a collision).
struct AvoidanceCase {
  double gap_m = 0, v_mps = 0, lead_v_mps = 0;
  double lead_decel_mps2 = 0, lead_to_speed_mps = 0;
  double lag_s = 0, brake_mps2 = 3.5;
};
double avoidance_min_gap_m(const AvoidanceCase& c);

struct Analysis {
  std::vector<Event> events;
  DurationStats rise, fall;              // from the ingestion (the paper's measure)
  StartStats rise_from_gantry, fall_from_gantry;
  StartStats rise_from_feed, fall_from_feed;
  std::vector<VariabilityRow> variability;
  Safety safety;
  // Fraction of the samples that are engaged, in the corridor, with a v_gr, and neither CBF
  // active nor driver intervening, whose speed is within compliance_band_mps of v_gr.
  // NaN when there is no such sample.
  double compliance = kNaN;
  double tolerance_mps = 0.5;  // the AnalysisConfig's: what the durations were measured to
};

// Event rules (the paper's rise/fall time, made exact):
// - A sample is *active* when engaged, in_corridor and v_gr is finite. The first active
//   sample after an inactive one only sets the reference v_gr: engaging is not an event.
// - On an active sample whose v_gr differs from the reference by >= change_epsilon_mps an
//   event starts: kind rise when the new v_gr is above the reference, fall when below;
//   from_mps is the reference, to_mps the new v_gr, which becomes the reference.
// - It ends at the first sample after the start whose speed is within tolerance_mps of
//   to_mps: complete, duration_s = that sample's t_s - start t_s. If the speed is already
//   within tolerance at the start sample it ends there as already_within. It ends
//   incomplete when another change starts an event first (superseded), on an inactive
//   sample (interrupted), or at the end of the series (run_ended). Incomplete events are
//   listed but never counted in rise/fall.
// - constrained: cbf_active or driver_intervened on any sample from the start to the
//   sample that ended it, both included.
std::vector<Event> find_events(const std::vector<Sample>& samples, const AnalysisConfig& cfg);
DurationStats duration_stats(const std::vector<Event>& events, EventKind kind);
// Fills each event's t_gantry_s, t_feed_s, trigger and durations from those starts.
void find_event_starts(std::vector<Event>& events, const std::vector<Sample>& samples, const AnalysisConfig& cfg);
StartStats start_stats(const std::vector<Event>& events, EventKind kind, EventTrigger trigger);

// The default segments for a series: thirds of its mile-marker span in travel direction
// (travel direction from the first to the last finite mile marker; westbound when equal).
std::vector<Segment> default_segments(const std::vector<Sample>& samples);
std::vector<VariabilityRow> variability(const std::vector<Sample>& samples, const std::vector<Segment>& segments);
// Collisions, gaps, the CBF figures against t_min v + s_min, and the hazards' avoidance.
Safety safety(const std::vector<Sample>& samples, const AnalysisConfig& cfg = {});
double compliance(const std::vector<Sample>& samples, double band_mps);

// Throws std::invalid_argument naming `what` unless tol is a finite speed > 0 (m/s).
void check_settle_tolerance(double tol, std::string_view what);

// Everything report.json needs. Throws std::invalid_argument on a bad tolerance.
Analysis analyse(const std::vector<Sample>& samples, const AnalysisConfig& cfg = {});

}  // namespace sail::bench
