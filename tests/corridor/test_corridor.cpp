// The corridor table's one parser (sail_corridor): what it reads, and the key each error names.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "sail/corridor/corridor.hpp"

namespace {

using sail::corridor::Direction;

std::string error_of(const std::string& json) {
  try {
    sail::corridor::parse(json, "t.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

const char* kMinimal = R"({"format": "sail.i24_corridor/1",
  "centre_line": [[53.0, 36.0, -86.7], [53.01, 36.0001, -86.7001]],
  "gantries": [{"id": 1, "direction": "w", "mile_marker": 53.0, "lat": 36.0, "lon": -86.7}],
  "detectors": [{"id": 7, "road_side": "e", "mile_marker": 53.01, "lat": 36.0002, "lon": -86.7}],
  "corridor_polygon": [[35.9, -86.8], [36.1, -86.8], [36.1, -86.6]]})";

std::string with(const std::string& from, const std::string& to) {
  std::string s = kMinimal;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

}  // namespace

TEST(Corridor, ReadsAMinimalTable) {
  const auto t = sail::corridor::parse(kMinimal, "t.json");
  ASSERT_EQ(t.centre_line.size(), 2u);
  EXPECT_DOUBLE_EQ(t.centre_line[1].lon_deg, -86.7001);
  ASSERT_EQ(t.gantries.size(), 1u);
  EXPECT_EQ(t.gantries[0].id, 1);
  EXPECT_EQ(t.gantries[0].direction, Direction::west);
  // The optional keys default to the calculated ones.
  EXPECT_DOUBLE_EQ(t.gantries[0].rounded_mile_marker, 53.0);
  EXPECT_DOUBLE_EQ(t.gantries[0].listed_lon_deg, -86.7);
  ASSERT_EQ(t.detectors.size(), 1u);
  EXPECT_EQ(t.detectors[0].detector_id, 7);
  EXPECT_EQ(t.detectors[0].road_side, Direction::east);
  EXPECT_EQ(t.polygon.size(), 3u);
  // A ring closed by repeating its first vertex is kept open.
  EXPECT_EQ(sail::corridor::parse(with("[36.1, -86.6]]", "[36.1, -86.6], [35.9, -86.8]]"), "t.json").polygon.size(), 3u);
}

TEST(Corridor, ErrorsNameTheFileAndTheKey) {
  EXPECT_EQ(error_of(kMinimal), "(no error)");
  EXPECT_EQ(error_of(R"({"format":"other"})"), "t.json: corridor: format: expected \"sail.i24_corridor/1\", got \"other\"");
  EXPECT_EQ(error_of(with("\"format\": \"sail.i24_corridor/1\",", "")), "t.json: corridor: format: missing");
  EXPECT_EQ(error_of("[1]"), "t.json: corridor: (top level): expected an object");
  EXPECT_EQ(error_of("{"), "t.json: corridor: line 1, column 2: not valid JSON: syntax error while parsing object key - "
                          "unexpected end of input; expected string literal");
  EXPECT_EQ(error_of(with("[53.01, 36.0001, -86.7001]", "[53.01, 36.0001, \"x\"]")),
            "t.json: corridor: centre_line[1][2]: expected a number, got \"x\"");
  EXPECT_NE(error_of(with("[53.01, 36.0001", "[52.0, 36.0001")).find("t.json: corridor: centre_line[1]: mile marker 52"),
            std::string::npos);
  EXPECT_NE(error_of(with("[53.0, 36.0, -86.7]", "[53.0, 96.0, -86.7]")).find("centre_line[0]: latitude 96"),
            std::string::npos);
  EXPECT_EQ(error_of(with("\"mile_marker\": 53.0", "\"mile_marker\": \"x\"")),
            "t.json: corridor: gantries[0].mile_marker: expected a number, got \"x\"");
  EXPECT_NE(error_of(with("\"mile_marker\": 53.0", "\"mile_marker\": 60.0")).find("gantries[0].mile_marker: mile marker 60"),
            std::string::npos);
  EXPECT_EQ(error_of(with("\"direction\": \"w\"", "\"direction\": \"n\"")),
            "t.json: corridor: gantries[0].direction: expected \"w\" or \"e\", got \"n\"");
  EXPECT_EQ(error_of(with("\"id\": 1, ", "")), "t.json: corridor: gantries[0].id: missing");
  EXPECT_EQ(error_of(with("\"id\": 1, ", "\"id\": 300, ")), "t.json: corridor: gantries[0].id: expected an integer 1..255, got 300");
  EXPECT_EQ(error_of(with("\"lat\": 36.0, \"lon\"", "\"lon\"")), "t.json: corridor: gantries[0].lat: missing");
  EXPECT_EQ(error_of(with("\"lon\": -86.7}]", "\"lon\": -86.7}, {\"id\": 1, \"direction\": \"e\", \"mile_marker\": 53.0, \"lat\": 36.0, \"lon\": -86.7}]")),
            "t.json: corridor: gantries[1].id: gantry 1 given twice");
  EXPECT_EQ(error_of(with("\"road_side\": \"e\"", "\"road_side\": \"x\"")),
            "t.json: corridor: detectors[0].road_side: expected \"w\" or \"e\", got \"x\"");
  EXPECT_EQ(error_of(with("\"detectors\"", "\"no_detectors\"")), "t.json: corridor: detectors: missing");
  EXPECT_EQ(error_of(with("[[35.9, -86.8], ", "[")), "t.json: corridor: corridor_polygon: expected at least 3 vertices");
  try {
    sail::corridor::load("/nonexistent/i24.json");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/i24.json"), std::string::npos);
  }
}

TEST(Corridor, TheCompiledInTableIsTheSourceFile) {
  const auto& t = sail::corridor::embedded();
  const auto file = sail::corridor::load(sail::corridor::source_path());
  EXPECT_EQ(t.source, file.source);
  EXPECT_EQ(t.centre_line.size(), file.centre_line.size());
  EXPECT_EQ(t.gantries.size(), 67u);
  EXPECT_EQ(t.detectors.size(), file.detectors.size());
  EXPECT_EQ(t.polygon.size(), file.polygon.size());
  EXPECT_EQ(sail::corridor::to_string(Direction::west), "west");
  EXPECT_EQ(sail::corridor::code(Direction::east), 'e');
}
