#include "sail/firmware/corridor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "sail/firmware/embedded.hpp"

namespace sail::fw {

std::string_view to_string(Direction d) noexcept {
  switch (d) {
    case Direction::unknown: return "unknown";
    case Direction::west: return "west";
    case Direction::east: return "east";
  }
  return "unknown";
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMetresPerDegree = 6371000.0 * kPi / 180.0;  // spherical Earth, local plane

[[noreturn]] void bad(const std::string& key, const std::string& what) {
  throw std::invalid_argument("corridor: " + key + ": " + what);
}

double number(const nlohmann::json& j, const std::string& key) {
  if (!j.is_number()) bad(key, "expected a number, got " + j.dump());
  const double v = j.get<double>();
  if (!std::isfinite(v)) bad(key, "expected a finite number");
  return v;
}

const nlohmann::json& member(const nlohmann::json& obj, const char* name, const std::string& key) {
  auto it = obj.find(name);
  if (it == obj.end()) bad(key + "." + name, "missing");
  return *it;
}

}  // namespace

Corridor Corridor::from_json(const nlohmann::json& j) {
  if (!j.is_object()) bad("(top level)", "expected an object");
  const auto& format = member(j, "format", "corridor");
  if (!format.is_string() || format.get<std::string>() != "sail.i24_corridor/1")
    bad("format", "expected \"sail.i24_corridor/1\", got " + format.dump());
  Corridor c;
  const auto& line = member(j, "centre_line", "corridor");
  if (!line.is_array() || line.size() < 2) bad("centre_line", "expected an array of at least 2 [mm, lat, lon] points");
  for (std::size_t i = 0; i < line.size(); ++i) {
    const std::string key = "centre_line[" + std::to_string(i) + "]";
    const auto& p = line[i];
    if (!p.is_array() || p.size() != 3) bad(key, "expected [mile_marker, lat, lon]");
    c.centre_.push_back({number(p[0], key + "[0]"), number(p[1], key + "[1]"), number(p[2], key + "[2]")});
  }
  std::sort(c.centre_.begin(), c.centre_.end(),
            [](const CentrePoint& a, const CentrePoint& b) { return a.mile_marker < b.mile_marker; });
  for (std::size_t i = 1; i < c.centre_.size(); ++i)
    if (c.centre_[i].mile_marker == c.centre_[i - 1].mile_marker)
      bad("centre_line", "mile marker " + std::to_string(c.centre_[i].mile_marker) + " given twice");
  const auto& gantries = member(j, "gantries", "corridor");
  if (!gantries.is_array()) bad("gantries", "expected an array");
  for (std::size_t i = 0; i < gantries.size(); ++i) {
    const std::string key = "gantries[" + std::to_string(i) + "]";
    const auto& g = gantries[i];
    if (!g.is_object()) bad(key, "expected an object");
    Gantry out;
    const auto& id = member(g, "id", key);
    if (!id.is_number_integer() || id.get<long long>() <= 0 || id.get<long long>() > 255)
      bad(key + ".id", "expected an integer 1..255, got " + id.dump());
    out.id = id.get<int>();
    const auto& dir = member(g, "direction", key);
    if (dir == "w") out.direction = Direction::west;
    else if (dir == "e") out.direction = Direction::east;
    else bad(key + ".direction", "expected \"w\" or \"e\", got " + dir.dump());
    out.mile_marker = number(member(g, "mile_marker", key), key + ".mile_marker");
    out.lat_deg = number(member(g, "lat", key), key + ".lat");
    out.lon_deg = number(member(g, "lon", key), key + ".lon");
    if (c.gantry(out.id)) bad(key + ".id", "gantry " + std::to_string(out.id) + " given twice");
    c.gantries_.push_back(out);
  }
  const auto& poly = member(j, "corridor_polygon", "corridor");
  if (!poly.is_array() || poly.size() < 3) bad("corridor_polygon", "expected an array of at least 3 [lat, lon] points");
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const std::string key = "corridor_polygon[" + std::to_string(i) + "]";
    if (!poly[i].is_array() || poly[i].size() != 2) bad(key, "expected [lat, lon]");
    c.polygon_.push_back({number(poly[i][0], key + "[0]"), number(poly[i][1], key + "[1]")});
  }
  return c;
}

Corridor Corridor::from_text(std::string_view json_text, std::string_view source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text.begin(), json_text.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(std::string(source) + ": not JSON: " + e.what());
  }
  try {
    return from_json(j);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(source) + ": " + e.what());
  }
}

const Corridor& Corridor::embedded() {
  static const Corridor c = from_text(i24_corridor_text(), "i24_corridor.json (compiled in)");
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

}  // namespace sail::fw
