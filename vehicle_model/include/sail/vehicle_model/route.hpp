// The I-24 route: centre line, gantries, detector stations and the SMART Corridor polygon
// from the project's table (corridor/data/i24_corridor.json, read by sail_corridor), and
// the route coordinate s used by every part of the plant.
//
// Route coordinate. s (m) runs along the direction of travel from the start mile marker
// and is tied to the mile markers, not to the surveyed arc length:
//   westbound (default, mm 70.5 -> 53.0): mm(s) = 70.5 - s / kMetersPerMile
//   eastbound (mm 53.0 -> 70.5):          mm(s) = 53.0 + s / kMetersPerMile
// so length_m() is exactly 17.5 mi. position(s) interpolates the centre line linearly in
// mile marker. The table's points are 0.01 mi of mile marker apart but 14.3-17.4 m of
// ground apart (the mile-marker line is uneven), so one metre of s is 0.89-1.08 m of
// ground (ground_scale(s)); path_length_m() is the polyline's own length (17.497 mi).
//
// Geometry. Distances, headings and projections use a local equirectangular projection
// per segment, from the segment's first point with the scale of its mid-latitude
// (x east = R cos(lat_mid) dlon, y north = R dlat, R = 6371008.8 m, the mean Earth
// radius). Over a 0.01 mi (16 m) segment it differs from the haversine distance by less
// than 0.01 mm (relative error below 1e-9; tested: the 17.5 mi polyline's length agrees
// within 5 cm); for a point 1 km off the line the lateral distance is within 0.2 m
// (the scale of the segment's latitude is used for the whole offset).
//
// Grade: the table has no elevation, so grade(s) is 0 everywhere.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "sail/corridor/corridor.hpp"

namespace sail::vehicle_model {

inline constexpr double kRouteMetersPerMile = 1609.344;  // statute mile
inline constexpr double kEarthRadiusM = 6371008.8;       // IUGG mean radius
inline constexpr double kWestboundStartMileMarker = 70.5;
inline constexpr double kWestboundEndMileMarker = 53.0;

enum class Direction { westbound, eastbound };
// "w" / "e" (the table's spelling).
std::string_view direction_code(Direction d);
// Accepts "w", "e", "westbound", "eastbound"; throws std::invalid_argument otherwise.
Direction parse_direction(std::string_view text);

// The corridor table's types (sail/corridor/corridor.hpp).
using corridor::CentrePoint;
using corridor::DetectorStation;
using corridor::Gantry;
using corridor::LatLon;
using Corridor = corridor::Table;

// The table's carriageway of a direction of travel.
corridor::Direction carriageway(Direction d);

struct RouteGantry {
  Gantry gantry;
  double s = 0.0;
};
struct RouteDetector {
  DetectorStation detector;
  double s = 0.0;
};

struct RouteProjection {
  double s = 0.0;                 // of the nearest point on the route polyline
  double mile_marker = 0.0;       // mm(s)
  // Signed distance to the polyline, > 0 right of the direction of travel; beyond either
  // end, the offset across the end segment's line.
  double lateral_offset_m = 0.0;
  double distance_m = 0.0;  // to the nearest point (|lateral_offset_m| except beyond the ends)
};

class Route {
 public:
  // The westbound run mm 70.5 -> 53.0, or the eastbound run mm 53.0 -> 70.5.
  explicit Route(Corridor corridor, Direction direction = Direction::westbound);
  // Any run inside the centre line; start/end must agree with the direction (westbound:
  // start > end). Throws std::invalid_argument.
  Route(Corridor corridor, Direction direction, double start_mile_marker,
        double end_mile_marker);

  Direction direction() const { return direction_; }
  double start_mile_marker() const { return start_mm_; }
  double end_mile_marker() const { return end_mm_; }
  // |start - end| * kRouteMetersPerMile (28163.52 m for the default runs).
  double length_m() const { return length_m_; }
  // Length of the centre-line polyline between the two ends.
  double path_length_m() const { return path_length_m_; }

  double mile_marker(double s) const;
  double s_of_mile_marker(double mm) const;
  // On the centre line. Outside the table's mile-marker range the end segment is
  // extended (the position keeps moving at the end segment's bearing).
  LatLon position(double s) const;
  // Course over ground of the route at s (deg from true north, clockwise, [0, 360)),
  // for this route's direction of travel: the bearing of the segment ahead of s.
  double heading_deg(double s) const;
  // Road grade (rise over run) at s: always 0, the table has no elevation.
  double grade(double s) const;
  // Ground metres per metre of s on the segment ahead of s (0.89-1.08 on I-24).
  double ground_scale(double s) const;
  // Nearest point on the route polyline (between the two ends; s in [0, length_m()]).
  RouteProjection project(double lat_deg, double lon_deg) const;

  // This direction's gantries / detector stations (road_side) between the ends, in the
  // order they are passed (s increasing).
  const std::vector<RouteGantry>& gantries() const { return gantries_; }
  const std::vector<RouteDetector>& detectors() const { return detectors_; }
  // Inside the SMART Corridor polygon (ray casting in lat/lon; the polygon is small).
  bool in_corridor(double lat_deg, double lon_deg) const;

  const Corridor& corridor() const { return corridor_; }

 private:
  struct Vertex {
    double mm, lat, lon, s;
    double cos_lat;  // cos of the mid-latitude of the segment starting here
  };
  // Index i of the centre-line segment [i, i+1] ahead of mile marker mm in the direction
  // of travel (clamped to the table).
  std::size_t segment_ahead(double mm) const;
  LatLon at_mile_marker(double mm) const;

  Corridor corridor_;
  Direction direction_;
  double start_mm_;
  double end_mm_;
  double length_m_;
  double path_length_m_ = 0.0;
  std::vector<Vertex> path_;  // route polyline in travel order, ends included
  std::vector<RouteGantry> gantries_;
  std::vector<RouteDetector> detectors_;
};

// Route over the compiled-in table (corridor::embedded()).
Route default_route(Direction direction = Direction::westbound);

}  // namespace sail::vehicle_model
