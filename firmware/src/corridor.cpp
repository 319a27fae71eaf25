#include "sail/firmware/corridor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sail::firmware {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMetresPerDegree = 6371000.0 * kPi / 180.0;  // spherical Earth, local plane

}  // namespace

Corridor::Corridor(const corridor::Table& table)
    : centre_(table.centre_line), gantries_(table.gantries), polygon_(table.polygon) {}

Corridor Corridor::from_text(std::string_view json_text, std::string_view source) {
  return Corridor(corridor::parse(json_text, source));
}

const Corridor& Corridor::embedded() {
  static const Corridor c(corridor::embedded());
  return c;
}

const Gantry* Corridor::gantry(int id) const noexcept {
  for (const auto& g : gantries_)
    if (g.id == id) return &g;
  return nullptr;
}

std::vector<Gantry> Corridor::in_travel_order(Direction d) const {
  std::vector<Gantry> out;
  for (const auto& g : gantries_)
    if (g.direction == d) out.push_back(g);
  std::sort(out.begin(), out.end(), [d](const Gantry& a, const Gantry& b) {
    return d == Direction::west ? a.mile_marker > b.mile_marker : a.mile_marker < b.mile_marker;
  });
  return out;
}

bool Corridor::inside(LatLon p) const noexcept {
  bool in = false;
  const std::size_t n = polygon_.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const LatLon& a = polygon_[i];
    const LatLon& b = polygon_[j];
    if ((a.lat_deg > p.lat_deg) != (b.lat_deg > p.lat_deg)) {
      const double lon_cross = a.lon_deg + (p.lat_deg - a.lat_deg) * (b.lon_deg - a.lon_deg) / (b.lat_deg - a.lat_deg);
      if (p.lon_deg < lon_cross) in = !in;
    }
  }
  return in;
}

Projection Corridor::project_range(LatLon p, std::size_t first, std::size_t last) const noexcept {
  // A local plane around the point: metres east (x) and north (y).
  const double kx = kMetresPerDegree * std::cos(p.lat_deg * kPi / 180.0);
  const double ky = kMetresPerDegree;
  Projection best;
  double best_d2 = std::numeric_limits<double>::infinity();
  double best_t = 0.0;
  for (std::size_t i = first; i < last; ++i) {
    const CentrePoint& a = centre_[i];
    const CentrePoint& b = centre_[i + 1];
    const double ax = (a.lon_deg - p.lon_deg) * kx, ay = (a.lat_deg - p.lat_deg) * ky;
    const double bx = (b.lon_deg - p.lon_deg) * kx, by = (b.lat_deg - p.lat_deg) * ky;
    const double dx = bx - ax, dy = by - ay;
    const double len2 = dx * dx + dy * dy;
    double t = len2 > 0.0 ? -(ax * dx + ay * dy) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    const double cx = ax + t * dx, cy = ay + t * dy;
    const double d2 = cx * cx + cy * cy;
    if (d2 < best_d2) {
      best_d2 = d2;
      best.segment = i;
      best_t = t;
    }
  }
  const CentrePoint& a = centre_[best.segment];
  const CentrePoint& b = centre_[best.segment + 1];
  best.mile_marker = a.mile_marker + best_t * (b.mile_marker - a.mile_marker);
  best.offset_m = std::sqrt(best_d2);
  return best;
}

Projection Corridor::project(LatLon p, std::optional<std::size_t> hint) const noexcept {
  const std::size_t segments = centre_.size() - 1;
  constexpr std::size_t kWindow = 40;  // 0.4 mile either side of the last segment
  if (hint && *hint < segments) {
    const std::size_t first = *hint > kWindow ? *hint - kWindow : 0;
    const std::size_t last = std::min(segments, *hint + kWindow);
    const Projection local = project_range(p, first, last);
    const bool at_edge = (local.segment == first && first > 0) || (local.segment + 1 == last && last < segments);
    if (!at_edge) return local;
  }
  return project_range(p, 0, segments);
}

LatLon Corridor::point_at(double mile_marker) const noexcept {
  if (mile_marker <= centre_.front().mile_marker) return {centre_.front().lat_deg, centre_.front().lon_deg};
  if (mile_marker >= centre_.back().mile_marker) return {centre_.back().lat_deg, centre_.back().lon_deg};
  auto it = std::upper_bound(centre_.begin(), centre_.end(), mile_marker,
                             [](double m, const CentrePoint& c) { return m < c.mile_marker; });
  const CentrePoint& b = *it;
  const CentrePoint& a = *(it - 1);
  const double t = (mile_marker - a.mile_marker) / (b.mile_marker - a.mile_marker);
  return {a.lat_deg + t * (b.lat_deg - a.lat_deg), a.lon_deg + t * (b.lon_deg - a.lon_deg)};
}

}  // namespace sail::firmware
