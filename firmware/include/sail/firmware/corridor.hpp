#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sail/corridor/corridor.hpp"

namespace sail::firmware {

// The corridor table's types (sail/corridor/corridor.hpp); the firmware navigates by the
// geometry queries of Corridor below.
using corridor::CentrePoint;
using corridor::Direction;
using corridor::Gantry;
using corridor::LatLon;
using corridor::to_string;

// A point's projection onto the centre line.
struct Projection {
  double mile_marker = 0.0;  // mi, interpolated along the nearest segment
  double offset_m = 0.0;     // distance from the centre line
  std::size_t segment = 0;   // index of the segment's first point (a hint for the next call)
};

inline constexpr double kMetresPerMile = 1609.344;

class Corridor {
 public:
  explicit Corridor(const corridor::Table& table);
  // corridor::parse(): throws std::invalid_argument naming `source` and the key
  // ("t.json: corridor: gantries[3].mile_marker: expected a number, got \"x\"").
  static Corridor from_text(std::string_view json_text, std::string_view source = "corridor");
  // The compiled-in table (corridor::embedded()), built once.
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
  std::vector<CentrePoint> centre_;  // strictly increasing mile marker
  std::vector<Gantry> gantries_;
  std::vector<LatLon> polygon_;
};

}  // namespace sail::firmware
