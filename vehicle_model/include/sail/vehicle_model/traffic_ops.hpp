// The emulated traffic operations centre of the I-24 SMART Corridor: detector stations
// measure the mean speed of the traffic passing them every 30 s, and either a tapered
// speed-reduction rule posts a limit on every gantry at 1-minute intervals (30-70 mph in
// 5 mph steps, following the measured speed downstream, stepping down gradually on the
// gantries leading up to a slow zone, 70 when nothing is wrong), or a scenario's fixed
// schedule is posted as given. Postings go to a PostingSink (the VSL feed).
//
// Sites are plain {id, s} pairs (route position s in m, increasing westbound, i.e.
// downstream), so this does not depend on the route table's types.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "sail/vehicle_model/traffic.hpp"

namespace sail::vehicle_model {

struct Site {
  int id = 0;
  double s = 0;  // m
};

struct VslPosting {
  double t = 0;  // s since scenario start
  int gantry_id = 0;
  int mph = 70;
  bool operator==(const VslPosting&) const = default;
};

// Where postings go: in-process now, the VSL feed's server later.
class PostingSink {
 public:
  virtual ~PostingSink() = default;
  virtual void post(const VslPosting& posting) = 0;
};

// Keeps every posting (tests, logs).
class RecordingPostingSink final : public PostingSink {
 public:
  void post(const VslPosting& posting) override { postings.push_back(posting); }
  std::vector<VslPosting> postings;
};

// One detector's 30 s aggregate.
struct DetectorReading {
  double t_end = 0;        // end of the aggregation window
  int detector_id = 0;
  int count = 0;           // simulated vehicles that crossed it in the window
  std::optional<double> mean_speed_mps;  // none: nothing passed and no background
  bool from_background = false;           // the mean is the background field's
};

// The tapered speed-reduction rule. For each gantry g at s_g, the measured speed is the
// minimum over the detectors in [s_g, s_g + lookahead_m] (downstream) with data:
//   raw(g) = max_mph                          when none has data or it is >= no_action_mph
//          = clamp(floor(mph / step) * step, min_mph, max_mph)   otherwise
// then, sweeping from the most downstream gantry upstream, the taper
//   p(g) = min(raw(g), p(next downstream gantry) + max_upstream_step_mph)
// so a slow zone is announced by limits stepping down on the gantries leading up to it
// (never more than max_upstream_step_mph above the next gantry downstream). Evaluated at
// every posting_interval_s boundary; a gantry is posted only when its limit changes.
struct TaperRule {
  double aggregation_s = 30.0;       // detector window
  double posting_interval_s = 60.0;  // a multiple of aggregation_s
  int max_mph = 70;                  // the default limit
  int min_mph = 30;
  int step_mph = 5;
  int max_upstream_step_mph = 10;    // a multiple of step_mph
  double no_action_mph = 60.0;       // at or above: nothing is wrong, post max_mph
  double lookahead_m = 1609.344;     // 1 mile downstream of the gantry
  double background_sample_s = 1.0;  // background field sampling inside a window
  void validate() const;             // throws std::invalid_argument naming the key
};

// The rule on one set of detector speeds (m/s; none = no data), pure. Gantries and
// detectors in any order; returns mph per gantry in the given gantry order.
std::vector<int> taper_postings(const TaperRule& rule, std::span<const Site> gantries, std::span<const Site> detectors,
                                std::span<const std::optional<double>> detector_speed_mps);

struct ScheduledPosting {
  double t = 0;
  int gantry_id = 0;
  int mph = 70;
};

struct TrafficOpsConfig {
  enum class Mode : std::uint8_t { rule, schedule };
  Mode mode = Mode::rule;
  std::vector<Site> detectors;
  std::vector<Site> gantries;
  TaperRule rule;
  // schedule mode: posted at exactly these times (stable order for equal times);
  // mph must be a multiple of 5 in 30..70 and the gantry one of `gantries`.
  std::vector<ScheduledPosting> schedule;
  void validate() const;  // throws std::invalid_argument naming the key
};

class TrafficOps {
 public:
  // `background` (may be null; must outlive this) gives detectors that no simulated
  // vehicle passes in a window the field's mean speed over the window.
  explicit TrafficOps(TrafficOpsConfig config, const SpeedField* background = nullptr);

  // Advances to time t (non-decreasing). `vehicles` are the lane's vehicles at t
  // (include the ego, id kEgoVehicleId, if it should be counted; negative ids are
  // ignored); a vehicle whose id was seen in the
  // previous call and that moved across a detector counts there, at the crossing time
  // and speed interpolated linearly between the calls. Every window ending in
  // (previous t, t] closes in order; in rule mode postings are stamped with their
  // posting-interval boundary (k * 60 s), in schedule mode with their scheduled time.
  void step(double t, std::span<const Vehicle> vehicles, PostingSink& sink);

  // Readings of the last closed window, one per detector in the given order.
  const std::vector<DetectorReading>& latest_readings() const { return latest_; }
  // The limit now posted on a gantry (max_mph before anything was posted).
  int posted_mph(int gantry_id) const;
  const TrafficOpsConfig& config() const { return config_; }

 private:
  struct Prev {
    double s = 0, v = 0;
    bool seen = false;
    // The first detector beyond s (detector_s_sorted_ index): vehicles only move forward,
    // so it is found by stepping from the last one instead of a search every 100 ms.
    std::size_t next_detector = 0;
  };
  struct Crossing {
    double t;
    std::size_t detector;
    double v;
  };
  void close_window(std::int64_t window, PostingSink& sink);

  TrafficOpsConfig config_;
  const SpeedField* background_ = nullptr;
  std::vector<std::size_t> detector_order_;  // detector indices by s
  std::vector<double> detector_s_sorted_;
  std::vector<double> sum_v_;
  std::vector<int> count_;
  std::vector<DetectorReading> latest_;
  std::vector<int> posted_;  // per gantry (config order)
  std::vector<std::optional<double>> speeds_;  // scratch
  std::vector<Prev> prev_;   // by vehicle id
  std::vector<Crossing> crossings_;  // scratch
  std::vector<std::size_t> schedule_order_;
  std::size_t schedule_next_ = 0;
  std::int64_t window_ = 0;  // index of the open window: [window * agg, (window + 1) * agg)
  std::int64_t windows_per_posting_ = 2;
  double t_prev_ = 0;
  bool started_ = false;
};

}  // namespace sail::vehicle_model
