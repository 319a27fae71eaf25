// The I-24 route over the project's corridor table (corridor/data/i24_corridor.json).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <string>

#include "sail/vehicle_model/route.hpp"

namespace {

using sail::vehicle_model::Corridor;
using sail::vehicle_model::Direction;
using sail::vehicle_model::LatLon;
using sail::vehicle_model::Route;

constexpr double kMile = sail::vehicle_model::kRouteMetersPerMile;
constexpr double kDeg = std::numbers::pi / 180.0;

const Corridor& corridor() {
  static const Corridor c = sail::corridor::load(sail::corridor::source_path());
  return c;
}
const Route& west() {
  static const Route r(corridor(), Direction::westbound);
  return r;
}
const Route& east() {
  static const Route r(corridor(), Direction::eastbound);
  return r;
}

double haversine_m(LatLon a, LatLon b) {
  const double p1 = a.lat_deg * kDeg, p2 = b.lat_deg * kDeg;
  const double dp = p2 - p1, dl = (b.lon_deg - a.lon_deg) * kDeg;
  const double h = std::sin(dp / 2) * std::sin(dp / 2) + std::cos(p1) * std::cos(p2) * std::sin(dl / 2) * std::sin(dl / 2);
  return 2 * sail::vehicle_model::kEarthRadiusM * std::asin(std::sqrt(h));
}

// `d` metres from p along bearing `deg` (local flat Earth, fine for a few km).
LatLon offset(LatLon p, double bearing_deg, double d) {
  const double m_per_deg = sail::vehicle_model::kEarthRadiusM * kDeg;
  return {p.lat_deg + d * std::cos(bearing_deg * kDeg) / m_per_deg,
          p.lon_deg + d * std::sin(bearing_deg * kDeg) / (m_per_deg * std::cos(p.lat_deg * kDeg))};
}

}  // namespace

TEST(VmRoute, TableCoversTheRouteEvery0_01Mile) {
  const auto& line = corridor().centre_line;
  ASSERT_GE(line.size(), 1761u);
  EXPECT_LE(line.front().mile_marker, 53.0);
  EXPECT_GE(line.back().mile_marker, 70.6);
  for (std::size_t i = 1; i < line.size(); ++i)
    ASSERT_NEAR(line[i].mile_marker - line[i - 1].mile_marker, 0.01, 1e-9) << "at " << line[i].mile_marker;
  EXPECT_EQ(corridor().gantries.size(), 67u);
  EXPECT_FALSE(corridor().source.empty());
  EXPECT_LT(std::filesystem::file_size(sail::corridor::source_path()), 200u * 1024u);
}

TEST(VmRoute, MileMarkerConvention) {
  const Route& r = west();
  EXPECT_DOUBLE_EQ(r.length_m(), 17.5 * kMile);
  EXPECT_DOUBLE_EQ(r.mile_marker(0.0), 70.5);
  EXPECT_NEAR(r.mile_marker(r.length_m()), 53.0, 1e-12);
  EXPECT_NEAR(r.mile_marker(1609.344), 69.5, 1e-12);
  for (double mm : {53.0, 53.19, 61.234, 70.33, 70.5}) EXPECT_NEAR(r.mile_marker(r.s_of_mile_marker(mm)), mm, 1e-12);
  EXPECT_NEAR(east().mile_marker(0.0), 53.0, 1e-12);
  EXPECT_NEAR(east().mile_marker(kMile), 54.0, 1e-12);
  // The surveyed polyline is 17.5 mi within 1 %.
  EXPECT_NEAR(r.path_length_m() / kMile, 17.5, 0.175);
  EXPECT_NEAR(east().path_length_m(), r.path_length_m(), 1e-6);
}

TEST(VmRoute, EquirectangularAgreesWithHaversine) {
  // Sum of haversine segment lengths over the route vs the route's own polyline length.
  double h = 0.0;
  const auto& line = corridor().centre_line;
  for (std::size_t i = 1; i < line.size(); ++i)
    if (line[i - 1].mile_marker >= 53.0 - 1e-9 && line[i].mile_marker <= 70.5 + 1e-9)
      h += haversine_m({line[i - 1].lat_deg, line[i - 1].lon_deg}, {line[i].lat_deg, line[i].lon_deg});
  EXPECT_NEAR(west().path_length_m(), h, 1e-3);  // summed over 1750 segments
  // Segment by segment: ground_scale * 0.01 mi is the segment's length.
  for (double mm = 53.005; mm < 70.5; mm += 0.37) {
    const double s = west().s_of_mile_marker(mm);
    const double a = std::floor(mm * 100) / 100, b = a + 0.01;
    const double len = haversine_m(west().position(west().s_of_mile_marker(a)), west().position(west().s_of_mile_marker(b)));
    EXPECT_NEAR(west().ground_scale(s) * 0.01 * kMile, len, 1e-3) << "mm " << mm;
    EXPECT_GT(west().ground_scale(s), 0.85);
    EXPECT_LT(west().ground_scale(s), 1.10);
  }
}

TEST(VmRoute, WestboundGantries) {
  const auto& g = west().gantries();
  ASSERT_EQ(g.size(), 34u);
  std::set<int> ids;
  for (const auto& x : g) ids.insert(x.gantry.id);
  EXPECT_EQ(ids.size(), 34u);
  EXPECT_EQ(*ids.begin(), 41);
  EXPECT_EQ(*ids.rbegin(), 74);
  EXPECT_EQ(g.front().gantry.id, 73);
  EXPECT_DOUBLE_EQ(g.front().gantry.mile_marker, 70.33);
  EXPECT_EQ(g.back().gantry.id, 41);
  EXPECT_DOUBLE_EQ(g.back().gantry.mile_marker, 53.19);
  for (std::size_t i = 0; i < g.size(); ++i) {
    EXPECT_EQ(g[i].gantry.direction, sail::corridor::Direction::west);
    EXPECT_NEAR(g[i].s, (70.5 - g[i].gantry.mile_marker) * kMile, 1e-6);
    if (i) {
      EXPECT_GT(g[i].s, g[i - 1].s);
      const double gap = g[i - 1].gantry.mile_marker - g[i].gantry.mile_marker;
      EXPECT_GE(gap, 0.27 - 1e-9);
      EXPECT_LE(gap, 0.79 + 1e-9);
    }
    // On the centre line at its mile marker (the table rounds to 1e-7 deg, ~1 cm).
    const LatLon p = west().position(g[i].s);
    EXPECT_LT(haversine_m(p, {g[i].gantry.lat_deg, g[i].gantry.lon_deg}), 0.02) << "gantry " << g[i].gantry.id;
    // The source's longitude is the gantry over the westbound carriageway: 5-40 m east.
    const double east_m = (g[i].gantry.listed_lon_deg - p.lon_deg) * kDeg * sail::vehicle_model::kEarthRadiusM *
                          std::cos(p.lat_deg * kDeg);
    EXPECT_GT(east_m, 5.0) << "gantry " << g[i].gantry.id;
    EXPECT_LT(east_m, 40.0) << "gantry " << g[i].gantry.id;
  }
}

TEST(VmRoute, EastboundGantries) {
  const auto& g = east().gantries();
  ASSERT_EQ(g.size(), 33u);
  for (std::size_t i = 0; i < g.size(); ++i) {
    EXPECT_EQ(g[i].gantry.direction, sail::corridor::Direction::east);
    EXPECT_EQ(g[i].gantry.id, static_cast<int>(i) + 1);  // ids 1-33 in travel order
    EXPECT_NEAR(g[i].s, (g[i].gantry.mile_marker - 53.0) * kMile, 1e-6);
  }
  EXPECT_DOUBLE_EQ(g.front().gantry.mile_marker, 53.17);
  EXPECT_DOUBLE_EQ(g.back().gantry.mile_marker, 69.57);
}

TEST(VmRoute, DetectorStationsOfEachSide) {
  const auto& w = west().detectors();
  ASSERT_EQ(w.size(), 50u);
  EXPECT_EQ(w.front().detector.id, 654);  // mm 70.09, the first passed westbound
  EXPECT_EQ(w.back().detector.id, 570);   // mm 53.00
  for (std::size_t i = 0; i < w.size(); ++i) {
    EXPECT_EQ(w[i].detector.road_side, sail::corridor::Direction::west);
    if (i) {
      EXPECT_GE(w[i].s, w[i - 1].s);
    }
    const auto pr = west().project(w[i].detector.lat_deg, w[i].detector.lon_deg);
    EXPECT_LT(pr.distance_m, 60.0) << "detector " << w[i].detector.id;
    // The listed mile marker agrees with the surveyed position within 20 m.
    EXPECT_NEAR(pr.s, w[i].s, 20.0) << "detector " << w[i].detector.id;
  }
  EXPECT_EQ(east().detectors().size(), 45u);
  for (const auto& d : east().detectors()) EXPECT_EQ(d.detector.road_side, sail::corridor::Direction::east);
}

TEST(VmRoute, PositionsProjectBackOntoThemselves) {
  for (const Route* r : {&west(), &east()}) {
    for (double s = 0.0; s <= r->length_m(); s += 7.31) {
      const LatLon p = r->position(s);
      const auto pr = r->project(p.lat_deg, p.lon_deg);
      ASSERT_NEAR(pr.s, s, 1e-3) << "s " << s;
      ASSERT_LT(pr.distance_m, 1e-3);
      ASSERT_NEAR(pr.mile_marker, r->mile_marker(s), 1e-6);
    }
    const LatLon end = r->position(r->length_m());
    EXPECT_NEAR(r->project(end.lat_deg, end.lon_deg).s, r->length_m(), 1e-3);
  }
}

TEST(VmRoute, CentreLinePointsLieOnTheRoute) {
  for (const auto& p : corridor().centre_line) {
    if (p.mile_marker < 53.0 || p.mile_marker > 70.5) continue;
    const auto pr = west().project(p.lat_deg, p.lon_deg);
    ASSERT_LT(pr.distance_m, 1e-3) << "mm " << p.mile_marker;
    ASSERT_NEAR(pr.mile_marker, p.mile_marker, 1e-6);
    const LatLon q = west().position(west().s_of_mile_marker(p.mile_marker));
    ASSERT_LT(haversine_m(q, {p.lat_deg, p.lon_deg}), 1e-3);
  }
}

TEST(VmRoute, SourceCentreLineLiesOnTheRoute) {
  // The real points of ../shared/data/i24/calc_mm_locations (unrounded) within 1 m.
  const std::string path = std::string(SAIL_SHARED_DIR) + "/data/i24/calc_mm_locations";
  std::ifstream in(path);
  if (!in) GTEST_SKIP() << path << " not found (../shared is optional)";
  std::string line;
  std::getline(in, line);  // header
  int checked = 0;
  while (std::getline(in, line)) {
    double mm = 0, lat = 0, lon = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf", &mm, &lat, &lon), 3) << line;
    if (mm < 53.0 || mm > 70.5) continue;
    const auto pr = west().project(lat, lon);
    ASSERT_LT(pr.distance_m, 0.05) << line;
    ASSERT_NEAR(pr.mile_marker, mm, 0.05 / kMile + 1e-9) << line;
    ++checked;
  }
  EXPECT_EQ(checked, 1751);
}

TEST(VmRoute, TableIsUpToDateWithTheSource) {
  const std::string shared = std::string(SAIL_SHARED_DIR) + "/data/i24";
  if (!std::filesystem::exists(shared + "/calc_mm_locations")) GTEST_SKIP() << shared << " not found";
  if (std::system("command -v python3 >/dev/null 2>&1") != 0) GTEST_SKIP() << "python3 not found";
  const std::string cmd = std::string("python3 ") + SAIL_SOURCE_DIR + "/tools/derive-i24-tables --check --shared " +
                          shared + " --out " + sail::corridor::source_path() + " >/dev/null";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << "run tools/derive-i24-tables";
}

TEST(VmRoute, HeadingIsTheCourseOfTravel) {
  for (double mm = 53.005; mm < 70.5; mm += 0.11) {
    const double s = west().s_of_mile_marker(std::floor(mm * 100) / 100 + 0.005);  // mid-segment
    const LatLon a = west().position(s - 2.0), b = west().position(s + 2.0);
    const double m_per_deg = sail::vehicle_model::kEarthRadiusM * kDeg;
    double bearing = std::atan2((b.lon_deg - a.lon_deg) * m_per_deg * std::cos(a.lat_deg * kDeg),
                                (b.lat_deg - a.lat_deg) * m_per_deg) / kDeg;
    if (bearing < 0) bearing += 360.0;
    const double h = west().heading_deg(s);
    EXPECT_NEAR(h, bearing, 0.01) << "mm " << mm;
    EXPECT_GE(h, 0.0);
    EXPECT_LT(h, 360.0);
    // Westbound I-24 runs from Murfreesboro north-west to Nashville.
    EXPECT_GT(h, 270.0 - 60.0) << "mm " << mm;
    const double e = east().heading_deg(east().s_of_mile_marker(std::floor(mm * 100) / 100 + 0.005));
    EXPECT_NEAR(std::fmod(e + 180.0, 360.0), h, 1e-9);
  }
  // At a centre-line point the heading is that of the segment ahead.
  const double s = west().s_of_mile_marker(60.0);
  const LatLon a = west().position(s), b = west().position(s + 5.0);
  const double m_per_deg = sail::vehicle_model::kEarthRadiusM * kDeg;
  double bearing = std::atan2((b.lon_deg - a.lon_deg) * m_per_deg * std::cos(a.lat_deg * kDeg),
                              (b.lat_deg - a.lat_deg) * m_per_deg) / kDeg;
  if (bearing < 0) bearing += 360.0;
  EXPECT_NEAR(west().heading_deg(s), bearing, 0.01);
}

TEST(VmRoute, GradeIsZeroWithoutElevationData) {
  for (double s = 0.0; s <= west().length_m(); s += 1000.0) EXPECT_EQ(west().grade(s), 0.0);
}

TEST(VmRoute, LateralOffsetIsSignedRightOfTravel) {
  for (double s = 500.0; s < west().length_m() - 500.0; s += 1234.5) {
    const LatLon p = west().position(s);
    const double h = west().heading_deg(s);
    const auto right = west().project(offset(p, h + 90.0, 20.0).lat_deg, offset(p, h + 90.0, 20.0).lon_deg);
    const auto left = west().project(offset(p, h - 90.0, 20.0).lat_deg, offset(p, h - 90.0, 20.0).lon_deg);
    EXPECT_NEAR(right.lateral_offset_m, 20.0, 0.5) << "s " << s;
    EXPECT_NEAR(left.lateral_offset_m, -20.0, 0.5) << "s " << s;
    EXPECT_NEAR(right.s, s, 3.0);
    EXPECT_NEAR(left.s, s, 3.0);
  }
  // Beyond the start: s clamps to 0.
  const LatLon before = offset(west().position(0.0), west().heading_deg(0.0) + 180.0, 100.0);
  const auto pr = west().project(before.lat_deg, before.lon_deg);
  EXPECT_EQ(pr.s, 0.0);
  EXPECT_NEAR(pr.distance_m, 100.0, 0.5);
  EXPECT_NEAR(pr.lateral_offset_m, 0.0, 0.5);
}

TEST(VmRoute, InCorridorAlongTheRouteAndNotOffIt) {
  for (const Route* r : {&west(), &east()}) {
    for (double s = 0.0; s <= r->length_m(); s += 25.0) {
      const LatLon p = r->position(s);
      ASSERT_TRUE(r->in_corridor(p.lat_deg, p.lon_deg)) << "s " << s;
      const double h = r->heading_deg(s);
      const LatLon l = offset(p, h - 90.0, 1000.0), q = offset(p, h + 90.0, 1000.0);
      ASSERT_FALSE(r->in_corridor(l.lat_deg, l.lon_deg)) << "1 km left at s " << s;
      ASSERT_FALSE(r->in_corridor(q.lat_deg, q.lon_deg)) << "1 km right at s " << s;
    }
  }
  // Beyond the ends of the corridor: 1 km further along the line.
  const LatLon past = offset(west().position(west().length_m()), west().heading_deg(west().length_m()), 1000.0);
  EXPECT_FALSE(west().in_corridor(past.lat_deg, past.lon_deg));
  const LatLon mm72 = west().position(west().s_of_mile_marker(72.0));  // beyond the polygon's east end
  EXPECT_FALSE(west().in_corridor(mm72.lat_deg, mm72.lon_deg));
}

TEST(VmRoute, ShorterRunsAndBadRanges) {
  const Route r(corridor(), Direction::westbound, 65.0, 60.0);
  EXPECT_NEAR(r.length_m(), 5.0 * kMile, 1e-9);
  EXPECT_EQ(r.gantries().front().gantry.id, 63);  // mm 64.82
  EXPECT_EQ(r.gantries().back().gantry.id, 74);   // mm 60.13
  const LatLon p = r.position(0.0), q = west().position(west().s_of_mile_marker(65.0));
  EXPECT_EQ(p.lat_deg, q.lat_deg);
  EXPECT_EQ(p.lon_deg, q.lon_deg);
  auto message = [&](Direction d, double a, double b) {
    try {
      Route(corridor(), d, a, b);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message(Direction::westbound, 60.0, 65.0).find("start mile marker above the end"), std::string::npos);
  EXPECT_NE(message(Direction::eastbound, 65.0, 60.0).find("below"), std::string::npos);
  EXPECT_NE(message(Direction::westbound, 90.0, 60.0).find("start mile marker 90"), std::string::npos);
  EXPECT_NE(message(Direction::westbound, 60.0, 40.0).find("end mile marker 40"), std::string::npos);
}

TEST(VmRoute, PositionBeyondTheTableExtendsTheEndSegment) {
  const Route r(corridor(), Direction::westbound);
  const LatLon a = r.position(r.s_of_mile_marker(53.01)), b = r.position(r.s_of_mile_marker(53.0));
  const LatLon c = r.position(r.s_of_mile_marker(52.99));
  EXPECT_NEAR(c.lat_deg - b.lat_deg, b.lat_deg - a.lat_deg, 1e-10);
  EXPECT_NEAR(c.lon_deg - b.lon_deg, b.lon_deg - a.lon_deg, 1e-10);
}

TEST(VmRoute, DirectionCodes) {
  EXPECT_EQ(sail::vehicle_model::parse_direction("w"), Direction::westbound);
  EXPECT_EQ(sail::vehicle_model::parse_direction("eastbound"), Direction::eastbound);
  EXPECT_EQ(sail::vehicle_model::direction_code(Direction::westbound), "w");
  EXPECT_THROW(sail::vehicle_model::parse_direction("north"), std::invalid_argument);
}
