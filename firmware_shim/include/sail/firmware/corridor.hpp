#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace sail::fw {

// The I-24 corridor table the firmware navigates by: the centre line (mile marker ->
// lat/lon every 0.01 mile), the VSL gantries and the SMART Corridor polygon. Format
// sail.i24_corridor/1 (vehicle_model/data/i24_corridor.json, derived from ../shared by
// tools/derive-i24-tables; compiled into the firmware as the default, see embedded()).
// Mile markers grow eastbound; westbound traffic sees them fall.
enum class Direction { unknown = 0, west = 1, east = 2 };
std::string_view to_string(Direction d) noexcept;

struct LatLon {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
};

struct CentrePoint {
  double mile_marker = 0.0;  // mi
  double lat_deg = 0.0;
  double lon_deg = 0.0;
};

struct Gantry {
  int id = 0;
  Direction direction = Direction::unknown;
  double mile_marker = 0.0;  // mi
  double lat_deg = 0.0;
  double lon_deg = 0.0;
};

// A point's projection onto the centre line.
struct Projection {
  double mile_marker = 0.0;  // mi, interpolated along the nearest segment
  double offset_m = 0.0;     // distance from the centre line
  std::size_t segment = 0;   // index of the segment's first point (a hint for the next call)
};

inline constexpr double kMetresPerMile = 1609.344;

class Corridor {
 public:
  // Throws std::invalid_argument naming the key ("corridor: gantries[3].mile_marker:
  // expected a number") for a table that is not sail.i24_corridor/1.
  static Corridor from_json(const nlohmann::json& j);
  // Parses JSON text first; `source` names it in messages.
  static Corridor from_text(std::string_view json_text, std::string_view source = "corridor");
  // vehicle_model/data/i24_corridor.json as compiled into the program (parsed once).
  static const Corridor& embedded();

  [[nodiscard]] const std::vector<CentrePoint>& centre_line() const noexcept { return centre_; }
  [[nodiscard]] const std::vector<Gantry>& gantries() const noexcept { return gantries_; }
  [[nodiscard]] const std::vector<LatLon>& polygon() const noexcept { return polygon_; }
  [[nodiscard]] const Gantry* gantry(int id) const noexcept;
  // Gantries of one direction in the order a car meets them (westbound: falling mile marker).
  [[nodiscard]] std::vector<Gantry> in_travel_order(Direction d) const;

  // Inside the SMART Corridor polygon (even-odd rule).
  [[nodiscard]] bool inside(LatLon p) const noexcept;
  // Nearest point of the centre line. With a hint (the last segment) only nearby
  // segments are searched, falling back to all of them when the point has moved far.
  [[nodiscard]] Projection project(LatLon p, std::optional<std::size_t> hint = std::nullopt) const noexcept;
  // The centre-line position at a mile marker (clamped to the table's ends).
  [[nodiscard]] LatLon point_at(double mile_marker) const noexcept;

 private:
  Projection project_range(LatLon p, std::size_t first, std::size_t last) const noexcept;
  std::vector<CentrePoint> centre_;  // sorted by mile marker
  std::vector<Gantry> gantries_;
  std::vector<LatLon> polygon_;
};

}  // namespace sail::fw
