// The I-24 corridor table, format sail.i24_corridor/1 (corridor/data/i24_corridor.json,
// derived from ../shared by tools/derive-i24-tables):
//   {"format": "sail.i24_corridor/1", "source": "...",
//    "centre_line": [[mile_marker, lat, lon], ...],            every 0.01 mi, sorted
//    "gantries": [{"id", "direction": "w"|"e", "mile_marker", "lat", "lon",
//                  "rounded_mile_marker"?, "listed_lon"?}, ...],
//    "detectors": [{"id", "detector_id"?, "road_side": "w"|"e", "mile_marker", "lat", "lon"}, ...],
//    "corridor_polygon": [[lat, lon], ...]}                    the SMART Corridor
// Mile markers grow eastbound; westbound traffic sees them fall. The firmware, the VSL feed
// and the plant all read the table through parse() and build their own views from it.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace sail::corridor {

inline constexpr std::string_view kFormat = "sail.i24_corridor/1";

// A carriageway. `unknown` is for a direction not known yet (the firmware before the car
// has moved); the table itself only holds west and east.
enum class Direction { unknown = 0, west = 1, east = 2 };
// "unknown", "west", "east".
std::string_view to_string(Direction d) noexcept;
// The table's spelling: 'w', 'e' ('?' for unknown).
char code(Direction d) noexcept;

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
  int id = 0;  // 1..255
  Direction direction = Direction::unknown;
  double mile_marker = 0.0;  // mi, the calculated mile marker (0.01 mi)
  double lat_deg = 0.0;      // on the centre line at mile_marker
  double lon_deg = 0.0;
  double rounded_mile_marker = 0.0;  // the sign's label (0.1 mi); mile_marker when not given
  double listed_lon_deg = 0.0;       // the source's longitude (over its carriageway); lon_deg when not given
};

struct DetectorStation {
  int id = 0;           // link id: one per road side
  int detector_id = 0;  // the radar unit (shared by both road sides where it sees both); id when not given
  Direction road_side = Direction::unknown;
  double mile_marker = 0.0;
  double lat_deg = 0.0;  // as surveyed (20-50 m off the centre line)
  double lon_deg = 0.0;
};

struct Table {
  std::string source;
  std::vector<CentrePoint> centre_line;  // strictly increasing mile marker, at least 2 points
  std::vector<Gantry> gantries;          // ids unique, mile markers on the centre line
  std::vector<DetectorStation> detectors;
  std::vector<LatLon> polygon;  // open ring (a closing copy of the first vertex is dropped), at least 3
};

// Parses and checks a table. Throws std::invalid_argument naming `origin` and the key:
// "t.json: corridor: gantries[3].mile_marker: expected a number, got \"x\"".
Table parse(std::string_view json_text, std::string_view origin);
// Reads a file (std::runtime_error when it cannot be opened), then parse() naming the path.
Table load(const std::string& path);

// corridor/data/i24_corridor.json as compiled into the program.
const char* i24_corridor_text();
// That table, parsed once.
const Table& embedded();
// The table's path in the source tree (for tests and tools that check or regenerate it).
std::string source_path();

}  // namespace sail::corridor
