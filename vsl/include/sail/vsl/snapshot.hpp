// The VSL feed's functional core: gantries, postings, and the snapshot that joins each
// gantry's default limit with its latest posting inside a time window. No I/O, no clocks:
// "now" is always passed in, so the same code serves the HTTP feed (wall clock) and the
// lockstep bench (simulated clock). Times are integer nanoseconds since the Unix epoch
// (or the simulation's epoch); speeds are whole mph because that is what gantries show.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "sail/corridor/corridor.hpp"

namespace sail::vsl {

inline constexpr std::int64_t kNsPerSecond = 1'000'000'000;
inline constexpr std::int64_t kDefaultWindowNs = 86'400 * kNsPerSecond;  // the paper's T = 24 h
inline constexpr int kDefaultMph = 70;  // I-24's normal limit, shown when nothing is posted

// A gantry as the feed publishes and stores it: the corridor table's gantry (its id,
// carriageway and position) with the limit it shows when nothing is posted.
struct Gantry {
  int id = 0;
  char direction = 'w';     // 'e' eastbound, 'w' westbound
  double mile_marker = 0;   // mi, grows eastbound
  double lat = 0, lon = 0;  // deg WGS84
  int default_mph = kDefaultMph;
  friend bool operator==(const Gantry&, const Gantry&) = default;
};

// One change traffic operations made to a gantry. Postings are append-only: a later
// posting supersedes an earlier one, nothing is edited.
struct Posting {
  std::int64_t id = 0;  // store row id, or insertion order in a PostingLog; breaks ties in time
  int gantry = 0;
  int mph = 0;
  std::int64_t posted_at_ns = 0;
  std::string source;    // "http", "replay", "csv", "bench", ...
  std::string operator_name;
  friend bool operator==(const Posting&, const Posting&) = default;
};

// The latest posting per gantry at any time, for snapshot builds. Postings may be added
// in any order; lookups cost O(log n) per gantry.
class PostingIndex {
 public:
  PostingIndex() = default;
  // Bulk build: buckets and sorts once, O(n log n) for postings in any order (add() one
  // by one is O(1) in time order but moves entries when they arrive out of order).
  explicit PostingIndex(const std::vector<Posting>& postings);
  void add(const Posting& p);
  void add(int gantry, int mph, std::int64_t posted_at_ns, std::int64_t id);
  // The latest posting of `gantry` with now_ns - window_ns < posted_at_ns <= now_ns (a
  // posting exactly window_ns old has expired; postings after now are not yet visible).
  // Ties in time go to the higher id.
  struct Hit {
    int mph = 0;
    std::int64_t posted_at_ns = 0;
    std::int64_t id = 0;
  };
  std::optional<Hit> latest(int gantry, std::int64_t now_ns, std::int64_t window_ns) const;
  std::size_t size() const { return size_; }
  void clear();

 private:
  struct Entry {
    std::int64_t t_ns;
    std::int64_t id;
    int mph;
  };
  std::unordered_map<int, std::vector<Entry>> by_gantry_;  // each sorted by (t_ns, id)
  std::size_t size_ = 0;
};

struct GantryState {
  Gantry gantry;
  int posted_mph = kDefaultMph;  // what the gantry shows: the posting's mph, else the default
  bool triggered = false;        // posted_mph below the default
  std::optional<std::int64_t> posted_at_ns;  // empty when no posting in the window
  friend bool operator==(const GantryState&, const GantryState&) = default;
};

struct Snapshot {
  std::int64_t generated_at_ns = 0;
  std::int64_t window_ns = kDefaultWindowNs;
  std::vector<GantryState> gantries;  // in the order of the gantry list given to the build
  friend bool operator==(const Snapshot&, const Snapshot&) = default;
};

// The paper's pipeline stage 2: every gantry's default joined with its latest posting
// inside the window ending at now_ns.
Snapshot build_snapshot(const std::vector<Gantry>& gantries, const PostingIndex& postings, std::int64_t now_ns,
                        std::int64_t window_ns = kDefaultWindowNs);

// A subset of a snapshot: one direction and/or a mile-marker range (both ends inclusive).
struct SubsetFilter {
  std::optional<char> direction;
  std::optional<double> mm_min, mm_max;
  bool empty() const { return !direction && !mm_min && !mm_max; }
};
Snapshot filter_snapshot(const Snapshot& s, const SubsetFilter& f);
// Reads direction / mm_min / mm_max from query parameters (name, value pairs). Throws
// std::invalid_argument: `direction must be "e" or "w", got "x"`, `mm_min must be a
// number, got "abc"`, `mm_min 60 is above mm_max 55`, `unknown query parameter "foo"
// (known: direction, mm_min, mm_max)`.
SubsetFilter parse_subset_filter(const std::vector<std::pair<std::string, std::string>>& params);

// {"generated_at": "2026-12-12T09:00:00Z", "window_s": 86400, "gantries": [{"id": 41,
// "direction": "w", "mile_marker": 53.19, "lat": 36.1161374, "lon": -86.7252193,
// "default_mph": 70, "posted_mph": 45, "triggered": true, "posted_at": "..."|null}, ...]}
// Numbers are the shortest text that reads back to the same double.
std::string to_json(const Snapshot& s);

// The original feed's array-of-rows shape (current_vsl_speeds.json) that gps2vsl reads
// with {row[2]: row[9]}. The original's other columns are not published; ours are:
// [0] road "I-24", [1] direction, [2] gantry id, [3] mile_marker, [4] lat, [5] lon,
// [6] default_mph, [7] triggered, [8] posted_at (ISO-8601 or null), [9] mph shown.
inline constexpr int kRowGantryIndex = 2;
inline constexpr int kRowMphIndex = 9;
std::string to_rows_json(const Snapshot& s);

// ISO-8601 UTC: "2026-12-12T09:00:00Z", with as many fraction digits (3, 6 or 9) as
// needed to be exact. Parse accepts that, any 0-9 fraction digits, and "+00:00";
// throws std::invalid_argument `bad time "..." (expected ISO-8601 UTC like
// 2026-12-12T09:00:00Z)`.
std::string format_iso8601(std::int64_t t_ns);
std::int64_t parse_iso8601(std::string_view text);

// What a gantry may show: min..max mph in steps of `step` (the I-24 signs: 30-70 by 5).
struct PostingRules {
  int min_mph = 30;
  int max_mph = 70;
  int step_mph = 5;
};

// A posting as a client or a schedule asks for it, before it has an id and a time.
struct PostingRequest {
  int gantry = 0;
  int mph = 0;
  std::string source;
  std::string operator_name;
};

// The gantries by id, for validation.
class GantryTable {
 public:
  GantryTable() = default;
  explicit GantryTable(const std::vector<Gantry>& gantries);
  const Gantry* find(int id) const;
  const std::vector<Gantry>& all() const { return list_; }

 private:
  std::vector<Gantry> list_;
  std::unordered_map<int, std::size_t> by_id_;
};

// "" when valid, else `unknown gantry 99` or `mph must be 30..70 in steps of 5, got 42`.
std::string validate_posting(const PostingRequest& p, const GantryTable& gantries, const PostingRules& rules = {});

// A POST /vsl/postings body: one object {"gantry": 65, "mph": 45, "source"?: "...",
// "operator"?: "..."} or a list of them. Throws std::invalid_argument with messages such
// as `body is not valid JSON (at byte 3)`, `expected a posting object or a list of
// them`, `no postings in the body`, `posting 2: "mph" must be a whole number`,
// `posting 1: unknown key "speed" (known: gantry, mph, source, operator)`. Postings are
// numbered from 1 in a list; a single object is "posting 1". Source defaults to
// `default_source`, operator to "".
std::vector<PostingRequest> parse_postings_json(std::string_view body, const std::string& default_source = "http");

// The lockstep bench's in-memory store: gantries and an append-only posting log.
class PostingLog {
 public:
  explicit PostingLog(std::vector<Gantry> gantries, PostingRules rules = {});
  // Appends at posted_at_ns; returns the new postings (ids 1, 2, ... in append order).
  // Validates every request first and appends all or none: the first error (prefixed
  // `posting N: `, N counted from 1) is thrown as std::invalid_argument.
  std::vector<Posting> append(const std::vector<PostingRequest>& requests, std::int64_t posted_at_ns);
  Posting append(const PostingRequest& request, std::int64_t posted_at_ns);
  Snapshot snapshot(std::int64_t now_ns, std::int64_t window_ns = kDefaultWindowNs) const;
  const std::vector<Posting>& postings() const { return postings_; }
  const GantryTable& gantries() const { return table_; }
  const PostingRules& rules() const { return rules_; }

 private:
  GantryTable table_;
  PostingRules rules_;
  std::vector<Posting> postings_;
  PostingIndex index_;
};

// The feed's gantries of a corridor table (corridor/data/i24_corridor.json, format
// sail.i24_corridor/1, read by corridor::parse), each given `default_mph`, in the table's
// order. parse_corridor_json throws std::invalid_argument naming `origin` and what is wrong
// ("corridor table: corridor: gantries[0].lat: missing").
Gantry feed_gantry(const corridor::Gantry& g, int default_mph = kDefaultMph);
std::vector<Gantry> feed_gantries(const corridor::Table& table, int default_mph = kDefaultMph);
std::vector<Gantry> parse_corridor_json(std::string_view text, int default_mph = kDefaultMph,
                                        std::string_view origin = "corridor table");

// A scenario's posting schedule (vehicle_model/scenarios/*.json, its "vsl" section:
// {"mode": "schedule", "schedule": [{"t_s": 60, "gantry": 71, "mph": 65}, ...]}), or a
// bare list of such postings. Sorted by t_s (stable). Throws std::invalid_argument.
struct ScheduledPosting {
  double t_s = 0;
  int gantry = 0;
  int mph = 0;
  friend bool operator==(const ScheduledPosting&, const ScheduledPosting&) = default;
};
std::vector<ScheduledPosting> parse_schedule_json(std::string_view text);

// Postings CSV: header `id,gantry,mph,posted_at,source,operator`, posted_at ISO-8601,
// source/operator quoted when they hold a comma, quote or newline.
std::string postings_to_csv(const std::vector<Posting>& postings);
// Reads that format (the id column may be empty or absent: ids are the store's). Throws
// std::invalid_argument `line 3: ...`.
std::vector<Posting> parse_postings_csv(std::string_view text);

}  // namespace sail::vsl
