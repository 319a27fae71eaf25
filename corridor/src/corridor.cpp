#include "sail/corridor/corridor.hpp"
#include "sail/text/json_document.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace sail::corridor {

std::string_view to_string(Direction d) noexcept {
  switch (d) {
    case Direction::unknown: return "unknown";
    case Direction::west: return "west";
    case Direction::east: return "east";
  }
  return "unknown";
}

char code(Direction d) noexcept {
  switch (d) {
    case Direction::west: return 'w';
    case Direction::east: return 'e';
    case Direction::unknown: break;
  }
  return '?';
}

namespace {

using nlohmann::json;

// Reads one document; every message is "<origin>: corridor: <key>: <what>".
class Reader {
 public:
  explicit Reader(std::string_view origin) : origin_(origin) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::invalid_argument(std::string(origin_) + ": corridor: " + key + ": " + what);
  }

  const json& member(const json& obj, const std::string& path, const char* name) const {
    if (!obj.is_object()) fail(path.empty() ? "(top level)" : path, "expected an object");
    auto it = obj.find(name);
    if (it == obj.end()) fail(key(path, name), "missing");
    return *it;
  }
  const json& array(const json& obj, const char* name) const {
    const json& v = member(obj, "", name);
    if (!v.is_array()) fail(name, "expected an array");
    return v;
  }
  double number(const json& v, const std::string& k) const {
    if (!v.is_number()) fail(k, "expected a number, got " + v.dump());
    return v.get<double>();
  }
  double number(const json& obj, const std::string& path, const char* name) const {
    return number(member(obj, path, name), key(path, name));
  }
  int integer(const json& obj, const std::string& path, const char* name, long long lo, long long hi) const {
    const json& v = member(obj, path, name);
    if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi)
      fail(key(path, name), "expected an integer " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + v.dump());
    return v.get<int>();
  }
  Direction direction(const json& obj, const std::string& path, const char* name) const {
    const json& v = member(obj, path, name);
    if (v == "w") return Direction::west;
    if (v == "e") return Direction::east;
    fail(key(path, name), "expected \"w\" or \"e\", got " + v.dump());
  }
  LatLon lat_lon(double lat, double lon, const std::string& k) const {
    if (lat < -90.0 || lat > 90.0) fail(k, "latitude " + std::to_string(lat) + " outside -90..90");
    if (lon < -180.0 || lon > 180.0) fail(k, "longitude " + std::to_string(lon) + " outside -180..180");
    return {lat, lon};
  }
  LatLon lat_lon(const json& obj, const std::string& path) const {
    return lat_lon(number(obj, path, "lat"), number(obj, path, "lon"), path);
  }

  static std::string key(const std::string& path, const char* name) {
    return path.empty() ? std::string(name) : path + "." + name;
  }
  static std::string at(const char* list, std::size_t i) { return std::string(list) + "[" + std::to_string(i) + "]"; }

 private:
  std::string_view origin_;
};

constexpr long long kMaxGantryId = 255;  // a gantry id travels in one byte of the firmware's telemetry
constexpr long long kMaxDetectorId = 1'000'000;

}  // namespace

Table parse(std::string_view json_text, std::string_view origin) {
  const Reader r(origin);
  json doc;
  try {
    doc = sail::text::parse_json_document(json_text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(origin) + ": corridor: " + e.what());
  }
  const json& format = r.member(doc, "", "format");
  if (format != kFormat) r.fail("format", "expected \"" + std::string(kFormat) + "\", got " + format.dump());
  Table t;
  if (auto it = doc.find("source"); it != doc.end() && it->is_string()) t.source = it->get<std::string>();

  const json& line = r.array(doc, "centre_line");
  t.centre_line.reserve(line.size());
  for (std::size_t i = 0; i < line.size(); ++i) {
    const std::string key = Reader::at("centre_line", i);
    const json& p = line[i];
    if (!p.is_array() || p.size() != 3) r.fail(key, "expected [mile_marker, lat, lon]");
    const double mm = r.number(p[0], key + "[0]");
    const LatLon ll = r.lat_lon(r.number(p[1], key + "[1]"), r.number(p[2], key + "[2]"), key);
    if (!t.centre_line.empty() && !(mm > t.centre_line.back().mile_marker))
      r.fail(key, "mile marker " + std::to_string(mm) + " not above the previous point's " +
                      std::to_string(t.centre_line.back().mile_marker) + " (expected sorted by mile marker)");
    t.centre_line.push_back({mm, ll.lat_deg, ll.lon_deg});
  }
  if (t.centre_line.size() < 2) r.fail("centre_line", "expected at least 2 points");
  const double mm_lo = t.centre_line.front().mile_marker;
  const double mm_hi = t.centre_line.back().mile_marker;
  // A gantry's or detector's mile_marker (on the centre line), lat and lon.
  auto place = [&](auto& out, const json& obj, const std::string& path) {
    out.mile_marker = r.number(obj, path, "mile_marker");
    if (out.mile_marker < mm_lo || out.mile_marker > mm_hi)
      r.fail(path + ".mile_marker", "mile marker " + std::to_string(out.mile_marker) + " outside the centre line " +
                                        std::to_string(mm_lo) + ".." + std::to_string(mm_hi));
    const LatLon p = r.lat_lon(obj, path);
    out.lat_deg = p.lat_deg;
    out.lon_deg = p.lon_deg;
  };

  const json& gantries = r.array(doc, "gantries");
  for (std::size_t i = 0; i < gantries.size(); ++i) {
    const std::string key = Reader::at("gantries", i);
    const json& g = gantries[i];
    Gantry out;
    out.id = r.integer(g, key, "id", 1, kMaxGantryId);
    out.direction = r.direction(g, key, "direction");
    place(out, g, key);
    out.rounded_mile_marker = g.contains("rounded_mile_marker") ? r.number(g, key, "rounded_mile_marker") : out.mile_marker;
    out.listed_lon_deg = g.contains("listed_lon") ? r.number(g, key, "listed_lon") : out.lon_deg;
    for (const Gantry& other : t.gantries)
      if (other.id == out.id) r.fail(key + ".id", "gantry " + std::to_string(out.id) + " given twice");
    t.gantries.push_back(out);
  }

  const json& detectors = r.array(doc, "detectors");
  for (std::size_t i = 0; i < detectors.size(); ++i) {
    const std::string key = Reader::at("detectors", i);
    const json& d = detectors[i];
    DetectorStation out;
    out.id = r.integer(d, key, "id", 0, kMaxDetectorId);
    out.detector_id = d.contains("detector_id") ? r.integer(d, key, "detector_id", 0, kMaxDetectorId) : out.id;
    out.road_side = r.direction(d, key, "road_side");
    place(out, d, key);
    t.detectors.push_back(out);
  }

  const json& poly = r.array(doc, "corridor_polygon");
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const std::string key = Reader::at("corridor_polygon", i);
    const json& p = poly[i];
    if (!p.is_array() || p.size() != 2) r.fail(key, "expected [lat, lon]");
    t.polygon.push_back(r.lat_lon(r.number(p[0], key + "[0]"), r.number(p[1], key + "[1]"), key));
  }
  if (t.polygon.size() > 1 && t.polygon.front().lat_deg == t.polygon.back().lat_deg &&
      t.polygon.front().lon_deg == t.polygon.back().lon_deg)
    t.polygon.pop_back();
  if (t.polygon.size() < 3) r.fail("corridor_polygon", "expected at least 3 vertices");
  return t;
}

Table load(const std::string& path) {
  sail::text::FileText f = sail::text::read_file_capped(path);
  if (f.open_failed) throw std::runtime_error(path + ": cannot open the corridor table: " + f.problem);
  if (!f) throw std::runtime_error(path + ": " + f.problem);
  return parse(f.text, path);
}

const Table& embedded() {
  static const Table t = parse(i24_corridor_text(), "i24_corridor.json (compiled in)");
  return t;
}

std::string source_path() { return std::string(SAIL_CORRIDOR_DATA_DIR) + "/i24_corridor.json"; }

}  // namespace sail::corridor
