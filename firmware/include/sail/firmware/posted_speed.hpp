#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "sail/firmware/vsl_snapshot.hpp"

namespace sail::firmware {

// PostedSpeed (PAPER_FACTS "gps2vsl"): the relevant gantry's posted speed. It asks for a
// snapshot when the gantry changes and every lookup_period_s while a gantry is relevant
// (one request in flight at a time), looks the gantry up in each snapshot that arrives
// (and in the cached one at once when the gantry changes), converts mph -> m/s once, and
// marks the value stale when it is older than stale_after_s or after failed_fetch_streak
// failed fetches in a row, saying why.
//
// FetchMode::poll is the deployed vsl2setSpeed.py's timing instead: a fetch every
// lookup_period_s from the first step, whether or not a gantry is relevant, into the cache;
// a gantry change only reads the cache (no fetch), so the value it finds can be up to
// lookup_period_s old (plus the server's snapshot age).
enum class FetchMode {
  on_gantry_change,  // fetch when g_r changes and every lookup_period_s while one is relevant
  poll,              // fetch every lookup_period_s; a gantry change reads the cached snapshot
};
std::string_view to_string(FetchMode m) noexcept;

struct PostedSpeedConfig {
  double lookup_period_s = 5.0;   // fetch period while a gantry is relevant
  double stale_after_s = 30.0;    // a value older than this is stale
  int failed_fetch_streak = 3;    // this many failed fetches in a row make the value stale
  double fetch_timeout_s = 3.0;   // a request unanswered this long counts as failed
  FetchMode fetch_mode = FetchMode::on_gantry_change;
};

enum class VslStatus {
  fresh = 0,
  idle = 1,            // no relevant gantry
  waiting = 2,         // a gantry is relevant, no snapshot yet
  unknown_gantry = 3,  // the snapshot has no row for the gantry
  rejected_row = 4,    // the snapshot's row for the gantry was rejected
  stale_age = 5,       // the last good value is older than stale_after_s
  fetch_failures = 6,  // failed_fetch_streak failed fetches in a row
  gps_lost = 7,        // set by the firmware: the GPS is lost (PostedSpeed never says it)
};
std::string_view to_string(VslStatus s) noexcept;

// What became of a fetch the stage asked for (at most one per step).
struct FetchOutcome {
  std::shared_ptr<const VslSnapshot> snapshot;  // null: failed
  std::string error;                            // why it failed ("HTTP 500", "timeout", parse error)
};

struct PostedSpeedInputs {
  int gantry_id = 0;                 // g_r from Gps2Vsl, 0 when Idle
  std::optional<FetchOutcome> fetched;
};

struct PostedSpeedOutputs {
  bool request_fetch = false;          // ask the shell for a snapshot now
  std::optional<double> speed_mps;     // the gantry's speed (also when stale)
  std::optional<double> speed_mph;
  bool fresh = false;
  VslStatus status = VslStatus::idle;
  double value_age_s = INFINITY;       // since the snapshot that gave the value
};

class PostedSpeed {
 public:
  explicit PostedSpeed(PostedSpeedConfig cfg = {});

  PostedSpeedOutputs step(const PostedSpeedInputs& in, double dt_s);
  // A sentence for the current status ("VSL stale: 3 failed fetches in a row (last: HTTP 500)").
  [[nodiscard]] std::string describe() const;
  [[nodiscard]] const PostedSpeedOutputs& last() const noexcept { return out_; }
  [[nodiscard]] bool in_flight() const noexcept { return in_flight_; }
  [[nodiscard]] int fail_streak() const noexcept { return fail_streak_; }
  [[nodiscard]] std::uint64_t timeouts() const noexcept { return timeouts_; }
  // Why the last fetch failed ("HTTP 500"); empty after a success.
  [[nodiscard]] const std::string& last_error() const noexcept { return last_error_; }
  // The last good snapshot (null before the first).
  [[nodiscard]] const std::shared_ptr<const VslSnapshot>& snapshot() const noexcept { return snapshot_; }
  [[nodiscard]] const PostedSpeedConfig& config() const noexcept { return cfg_; }

 private:
  void look_up();

  PostedSpeedConfig cfg_;
  PostedSpeedOutputs out_;
  double t_s_ = 0.0;
  double last_request_s_ = -INFINITY;
  double next_poll_s_ = 0.0;  // FetchMode::poll's grid
  bool in_flight_ = false;
  double in_flight_since_s_ = 0.0;
  int fail_streak_ = 0;
  std::uint64_t timeouts_ = 0;
  std::string last_error_;
  std::shared_ptr<const VslSnapshot> snapshot_;
  double snapshot_s_ = -INFINITY;
  int gantry_ = 0;
  int value_gantry_ = 0;
  std::optional<double> value_mph_;
  double value_s_ = -INFINITY;
  std::string row_reason_;
};

}  // namespace sail::firmware
