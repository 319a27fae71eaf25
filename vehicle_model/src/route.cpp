#include "sail/vehicle_model/route.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

namespace sail::vehicle_model {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kMetersPerDegree = kEarthRadiusM * kDegToRad;

// Local equirectangular offsets (east, north) in metres of b from a.
struct Xy {
  double x, y;
};
Xy offset_m(double lat_a, double lon_a, double cos_lat_a, double lat_b, double lon_b) {
  return {(lon_b - lon_a) * cos_lat_a * kMetersPerDegree, (lat_b - lat_a) * kMetersPerDegree};
}

double mid_cos(const CentrePoint& a, const CentrePoint& b) {
  return std::cos(0.5 * (a.lat_deg + b.lat_deg) * kDegToRad);
}

double bearing_deg(const Xy& d) {
  double b = std::atan2(d.x, d.y) / kDegToRad;
  if (b < 0.0) b += 360.0;
  if (b >= 360.0) b -= 360.0;
  return b;
}

}  // namespace

std::string_view direction_code(Direction d) { return d == Direction::westbound ? "w" : "e"; }

Direction parse_direction(std::string_view text) {
  if (text == "w" || text == "westbound") return Direction::westbound;
  if (text == "e" || text == "eastbound") return Direction::eastbound;
  throw std::invalid_argument("direction: expected \"w\", \"e\", \"westbound\" or \"eastbound\", got \"" +
                              std::string(text) + "\"");
}

corridor::Direction carriageway(Direction d) {
  return d == Direction::westbound ? corridor::Direction::west : corridor::Direction::east;
}

Route default_route(Direction direction) { return Route(corridor::embedded(), direction); }

Route::Route(Corridor corridor, Direction direction)
    : Route(std::move(corridor), direction,
            direction == Direction::westbound ? kWestboundStartMileMarker : kWestboundEndMileMarker,
            direction == Direction::westbound ? kWestboundEndMileMarker : kWestboundStartMileMarker) {}

Route::Route(Corridor corridor, Direction direction, double start_mm, double end_mm)
    : corridor_(std::move(corridor)),
      direction_(direction),
      start_mm_(start_mm),
      end_mm_(end_mm),
      length_m_(std::abs(start_mm - end_mm) * kRouteMetersPerMile) {
  const auto& line = corridor_.centre_line;
  if (line.size() < 2) throw std::invalid_argument("route: the centre line needs at least 2 points");
  const double lo = line.front().mile_marker, hi = line.back().mile_marker;
  auto range = [&](const char* what, double mm) {
    if (!std::isfinite(mm) || mm < lo || mm > hi)
      throw std::invalid_argument(std::string("route: ") + what + " mile marker " + std::to_string(mm) +
                                  " outside the centre line " + std::to_string(lo) + ".." +
                                  std::to_string(hi));
  };
  range("start", start_mm);
  range("end", end_mm);
  if (direction == Direction::westbound ? !(start_mm > end_mm) : !(start_mm < end_mm))
    throw std::invalid_argument("route: " + std::string(direction == Direction::westbound ? "westbound" : "eastbound") +
                                " needs a start mile marker " +
                                (direction == Direction::westbound ? "above" : "below") + " the end (start " +
                                std::to_string(start_mm) + ", end " + std::to_string(end_mm) + ")");

  // Route polyline in travel order: both ends plus every centre-line point strictly inside.
  auto add = [&](double mm, LatLon p) {
    path_.push_back({mm, p.lat_deg, p.lon_deg, s_of_mile_marker(mm), std::cos(p.lat_deg * kDegToRad)});
  };
  add(start_mm, at_mile_marker(start_mm));
  const double mm_min = std::min(start_mm, end_mm), mm_max = std::max(start_mm, end_mm);
  if (direction == Direction::westbound) {
    for (auto it = line.rbegin(); it != line.rend(); ++it)
      if (it->mile_marker > mm_min && it->mile_marker < mm_max) add(it->mile_marker, {it->lat_deg, it->lon_deg});
  } else {
    for (const CentrePoint& p : line)
      if (p.mile_marker > mm_min && p.mile_marker < mm_max) add(p.mile_marker, {p.lat_deg, p.lon_deg});
  }
  add(end_mm, at_mile_marker(end_mm));
  for (std::size_t i = 0; i + 1 < path_.size(); ++i) {  // the segment's mid-latitude scale
    path_[i].cos_lat = std::cos(0.5 * (path_[i].lat + path_[i + 1].lat) * kDegToRad);
    const Xy d = offset_m(path_[i].lat, path_[i].lon, path_[i].cos_lat, path_[i + 1].lat, path_[i + 1].lon);
    path_length_m_ += std::hypot(d.x, d.y);
  }

  const corridor::Direction side = carriageway(direction);
  for (const Gantry& g : corridor_.gantries)
    if (g.direction == side && g.mile_marker >= mm_min && g.mile_marker <= mm_max)
      gantries_.push_back({g, s_of_mile_marker(g.mile_marker)});
  std::stable_sort(gantries_.begin(), gantries_.end(),
                   [](const RouteGantry& a, const RouteGantry& b) { return a.s < b.s; });
  for (const DetectorStation& d : corridor_.detectors)
    if (d.road_side == side && d.mile_marker >= mm_min && d.mile_marker <= mm_max)
      detectors_.push_back({d, s_of_mile_marker(d.mile_marker)});
  std::stable_sort(detectors_.begin(), detectors_.end(),
                   [](const RouteDetector& a, const RouteDetector& b) { return a.s < b.s; });
}

double Route::mile_marker(double s) const {
  return direction_ == Direction::westbound ? start_mm_ - s / kRouteMetersPerMile
                                            : start_mm_ + s / kRouteMetersPerMile;
}

double Route::s_of_mile_marker(double mm) const {
  return direction_ == Direction::westbound ? (start_mm_ - mm) * kRouteMetersPerMile
                                            : (mm - start_mm_) * kRouteMetersPerMile;
}

std::size_t Route::segment_ahead(double mm) const {
  const auto& line = corridor_.centre_line;
  const std::size_t last = line.size() - 2;  // index of the last segment
  // First point with mile marker > mm (eastbound: the segment ahead starts at or below
  // mm) or >= mm (westbound: at a point, the segment ahead is the one below it).
  auto it = direction_ == Direction::eastbound
                ? std::upper_bound(line.begin(), line.end(), mm,
                                   [](double v, const CentrePoint& p) { return v < p.mile_marker; })
                : std::lower_bound(line.begin(), line.end(), mm,
                                   [](const CentrePoint& p, double v) { return p.mile_marker < v; });
  const std::ptrdiff_t upper = it - line.begin();
  if (upper <= 0) return 0;
  return std::min<std::size_t>(static_cast<std::size_t>(upper - 1), last);
}

LatLon Route::at_mile_marker(double mm) const {
  const auto& line = corridor_.centre_line;
  const std::size_t i = segment_ahead(mm);
  const CentrePoint& a = line[i];
  const CentrePoint& b = line[i + 1];
  const double f = (mm - a.mile_marker) / (b.mile_marker - a.mile_marker);
  if (f == 0.0) return {a.lat_deg, a.lon_deg};
  if (f == 1.0) return {b.lat_deg, b.lon_deg};
  return {a.lat_deg + (b.lat_deg - a.lat_deg) * f, a.lon_deg + (b.lon_deg - a.lon_deg) * f};
}

LatLon Route::position(double s) const { return at_mile_marker(mile_marker(s)); }

double Route::heading_deg(double s) const {
  const auto& line = corridor_.centre_line;
  const std::size_t i = segment_ahead(mile_marker(s));
  const CentrePoint& a = line[i];
  const CentrePoint& b = line[i + 1];
  Xy d = offset_m(a.lat_deg, a.lon_deg, mid_cos(a, b), b.lat_deg, b.lon_deg);
  if (direction_ == Direction::westbound) d = {-d.x, -d.y};
  return bearing_deg(d);
}

double Route::grade(double) const { return 0.0; }

double Route::ground_scale(double s) const {
  const auto& line = corridor_.centre_line;
  const std::size_t i = segment_ahead(mile_marker(s));
  const CentrePoint& a = line[i];
  const CentrePoint& b = line[i + 1];
  const Xy d = offset_m(a.lat_deg, a.lon_deg, mid_cos(a, b), b.lat_deg, b.lon_deg);
  return std::hypot(d.x, d.y) / ((b.mile_marker - a.mile_marker) * kRouteMetersPerMile);
}

RouteProjection Route::project(double lat_deg, double lon_deg) const {
  RouteProjection best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < path_.size(); ++i) {
    const Vertex& a = path_[i];
    const Vertex& b = path_[i + 1];
    const Xy ab = offset_m(a.lat, a.lon, a.cos_lat, b.lat, b.lon);
    const Xy ap = offset_m(a.lat, a.lon, a.cos_lat, lat_deg, lon_deg);
    const double len2 = ab.x * ab.x + ab.y * ab.y;
    double t = len2 > 0.0 ? (ap.x * ab.x + ap.y * ab.y) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    const double ex = ap.x - t * ab.x, ey = ap.y - t * ab.y;
    const double d2 = ex * ex + ey * ey;
    if (d2 < best_d2) {
      best_d2 = d2;
      best.s = a.s + t * (b.s - a.s);
      const double len = std::sqrt(len2);
      // cross(ab, ap) > 0: the point is left of the travel direction.
      const double perpendicular = len > 0.0 ? -(ab.x * ap.y - ab.y * ap.x) / len : 0.0;
      best.distance_m = std::sqrt(d2);
      const bool beyond_end = (i == 0 && t == 0.0) || (i + 2 == path_.size() && t == 1.0);
      best.lateral_offset_m = beyond_end ? perpendicular : std::copysign(best.distance_m, perpendicular);
    }
  }
  best.s = std::clamp(best.s, 0.0, length_m_);
  best.mile_marker = mile_marker(best.s);
  return best;
}

bool Route::in_corridor(double lat_deg, double lon_deg) const {
  const auto& poly = corridor_.polygon;
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const LatLon& a = poly[i];
    const LatLon& b = poly[j];
    if ((a.lat_deg > lat_deg) != (b.lat_deg > lat_deg)) {
      const double x = a.lon_deg + (lat_deg - a.lat_deg) * (b.lon_deg - a.lon_deg) / (b.lat_deg - a.lat_deg);
      if (lon_deg < x) inside = !inside;
    }
  }
  return inside;
}

}  // namespace sail::vehicle_model
