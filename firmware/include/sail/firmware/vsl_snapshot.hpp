#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sail/firmware/corridor.hpp"

namespace sail::firmware {

// The VSL snapshot parser, for both formats the firmware reads:
//  - this project's snapshot (sail-vsl GET /vsl/current.json):
//      {"generated_at": ISO-8601, "window_s": 86400, "gantries": [{"id", "direction",
//       "mile_marker", "lat", "lon", "default_mph", "posted_mph", "triggered", "posted_at"}]}
//    the speed is posted_mph, or default_mph when posted_mph is null (nothing posted in
//    the window);
//  - the original feed's array of rows (gps2vsl): gantry id at index 2, posted mph at
//    index 9 (numbers or numeric strings).
// A document that is not JSON, is truncated, or has neither shape is rejected as a whole
// with the reason. A row with a missing or mistyped field, an absurd speed (outside
// [min_mph, max_mph]) or a repeated id is rejected alone, with the reason kept per gantry,
// and the other rows are used.
struct VslParseLimits {
  double min_mph = 10.0;  // plausible posted speeds, mph (the corridor posts 30-70)
  double max_mph = 85.0;
};

struct VslRow {
  int gantry_id = 0;
  double speed_mph = 0.0;                // the speed to follow
  std::optional<double> default_mph;     // project format
  std::optional<bool> triggered;         // project format
  Direction direction = Direction::unknown;
};

struct VslRejectedRow {
  std::size_t index = 0;           // position in the document's list
  std::optional<int> gantry_id;    // when readable
  std::string reason;              // "gantries[4] (id 52): posted_mph 200 outside 10..85 mph"
};

enum class VslFormat { project, rows };
std::string_view to_string(VslFormat f) noexcept;

struct VslSnapshot {
  VslFormat format = VslFormat::project;
  std::string generated_at;           // project format; empty otherwise
  std::vector<VslRow> rows;           // sorted by gantry id
  std::vector<VslRejectedRow> rejected;

  [[nodiscard]] const VslRow* find(int gantry_id) const noexcept;
  [[nodiscard]] const VslRejectedRow* rejection(int gantry_id) const noexcept;
};

struct VslParseResult {
  std::optional<VslSnapshot> snapshot;  // nullopt: rejected as a whole
  std::string error;                    // why, when rejected
};

VslParseResult parse_vsl_snapshot(std::string_view body, const VslParseLimits& limits = {});

}  // namespace sail::firmware
