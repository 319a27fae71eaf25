#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "sail/firmware/gps2vsl.hpp"

namespace sail::firmware {
namespace {

constexpr double kMetresPerDegreeForTests = 6371000.0 * M_PI / 180.0;

struct Change {
  int gantry;
  double mile_marker;  // where it became relevant
};

// Drives the real centre line from `from_mm` to `to_mm` at `speed_mps` with 10 Hz fixes
// (a recorded-style track: one fix per 0.1 s on the line) and records the gantry changes.
std::vector<Change> drive(Gps2Vsl& g, const Corridor& c, double from_mm, double to_mm, double speed_mps = 30.0) {
  std::vector<Change> changes;
  const double step_mi = speed_mps * 0.1 / kMetresPerMile;
  const double sign = to_mm < from_mm ? -1.0 : 1.0;
  for (double mm = from_mm; sign * (to_mm - mm) >= 0; mm += sign * step_mi) {
    const auto out = g.step(Gps2VslInputs{c.point_at(mm)}, 0.1);
    if (out.gantry_changed && out.gantry_id != 0) changes.push_back({out.gantry_id, out.mile_marker});
  }
  return changes;
}

TEST(FwGps2Vsl, EmbeddedCorridorHasTheRealGantries) {
  const Corridor& c = Corridor::embedded();
  EXPECT_EQ(c.gantries().size(), 67u);
  const auto west = c.in_travel_order(Direction::west);
  const auto east = c.in_travel_order(Direction::east);
  ASSERT_EQ(west.size(), 34u);
  ASSERT_EQ(east.size(), 33u);
  EXPECT_EQ(west.front().id, 73);
  EXPECT_DOUBLE_EQ(west.front().mile_marker, 70.33);
  EXPECT_EQ(west.back().id, 41);
  EXPECT_DOUBLE_EQ(west.back().mile_marker, 53.19);
  EXPECT_EQ(east.front().id, 1);
  EXPECT_EQ(east.back().id, 33);
  EXPECT_EQ(c.centre_line().size(), 2800u);
}

TEST(FwGps2Vsl, ProjectionGivesTheCentreLineMileMarker) {
  const Corridor& c = Corridor::embedded();
  for (double mm : {53.005, 55.5, 60.131, 66.0, 70.33, 80.5}) {
    const Projection p = c.project(c.point_at(mm));
    EXPECT_NEAR(p.mile_marker, mm, 1e-6) << mm;
    EXPECT_LT(p.offset_m, 0.01) << mm;
  }
  // With a stale hint far away the search still finds the right place.
  const Projection far = c.project(c.point_at(54.0), std::size_t{2000});
  EXPECT_NEAR(far.mile_marker, 54.0, 1e-6);
}

TEST(FwGps2Vsl, PolygonCoversTheCorridorOnly) {
  const Corridor& c = Corridor::embedded();
  EXPECT_TRUE(c.inside(c.point_at(60.0)));
  EXPECT_TRUE(c.inside(c.point_at(70.5)));
  EXPECT_FALSE(c.inside(c.point_at(75.0)));           // past the east end
  EXPECT_FALSE(c.inside(LatLon{36.2, -86.6}));        // miles off the road
}

TEST(FwGps2Vsl, WestboundTrackMakesEveryGantryRelevantInOrderAtTheThreshold) {
  const Corridor& c = Corridor::embedded();
  Gps2Vsl g(Gps2VslConfig{}, c);
  const auto changes = drive(g, c, 70.6, 53.0);
  const auto west = c.in_travel_order(Direction::west);
  ASSERT_EQ(changes.size(), west.size());
  const double step_mi = 3.0 / kMetresPerMile;
  for (std::size_t i = 0; i < west.size(); ++i) {
    EXPECT_EQ(changes[i].gantry, west[i].id) << "change " << i;
    // Relevant at the first fix within 0.15 mile before it (westbound: 0.15 mi east of it).
    EXPECT_LE(changes[i].mile_marker - west[i].mile_marker, 0.15 + 1e-9) << west[i].id;
    EXPECT_GT(changes[i].mile_marker - west[i].mile_marker, 0.15 - step_mi - 1e-6) << west[i].id;
  }
  EXPECT_EQ(g.last().state, GantryState::active);
  EXPECT_EQ(g.last().gantry_id, 41);  // held after passing the last gantry
  EXPECT_EQ(g.last().direction, Direction::west);
}

TEST(FwGps2Vsl, DetectionPeriodPicksTheGantryOnlyOnItsGrid) {
  const Corridor& c = Corridor::embedded();
  EXPECT_DOUBLE_EQ(Gps2VslConfig{}.detection_period_s, 0.0);
  Gps2VslConfig cfg;
  cfg.detection_period_s = 1.0;
  Gps2Vsl g(cfg, c);
  Gps2Vsl every(Gps2VslConfig{}, c);
  // 10 Hz fixes at 30 m/s: each change comes at a whole second, at most 1 s (30 m) after
  // the fix that crossed the threshold, and in the same order.
  const double step_mi = 3.0 / kMetresPerMile;
  std::vector<std::pair<int, int>> changes, immediate;  // (gantry, fix index)
  int k = 0;
  for (double mm = 70.6; mm >= 60.0; mm -= step_mi, ++k) {
    const auto a = g.step(Gps2VslInputs{c.point_at(mm)}, k == 0 ? 0.0 : 0.1);
    const auto b = every.step(Gps2VslInputs{c.point_at(mm)}, k == 0 ? 0.0 : 0.1);
    if (a.gantry_changed && a.gantry_id != 0) changes.emplace_back(a.gantry_id, k);
    if (b.gantry_changed && b.gantry_id != 0) immediate.emplace_back(b.gantry_id, k);
  }
  ASSERT_EQ(changes.size(), immediate.size());
  ASSERT_GT(changes.size(), 10u);
  for (std::size_t i = 0; i < changes.size(); ++i) {
    EXPECT_EQ(changes[i].first, immediate[i].first);
    EXPECT_EQ(changes[i].second % 10, 0) << i;  // t = k * 0.1 s on the 1 s grid
    EXPECT_GE(changes[i].second, immediate[i].second);
    EXPECT_LT(changes[i].second - immediate[i].second, 10) << i;
  }
  EXPECT_THROW(Gps2Vsl(Gps2VslConfig{0.15, true, true, 10.0, 2.0, -1.0}, c), std::invalid_argument);
}

TEST(FwGps2Vsl, EastboundTrackToo) {
  const Corridor& c = Corridor::embedded();
  Gps2Vsl g(Gps2VslConfig{}, c);
  const auto changes = drive(g, c, 53.0, 70.5);
  const auto east = c.in_travel_order(Direction::east);
  ASSERT_EQ(changes.size(), east.size());
  for (std::size_t i = 0; i < east.size(); ++i) {
    EXPECT_EQ(changes[i].gantry, east[i].id);
    EXPECT_LE(east[i].mile_marker - changes[i].mile_marker, 0.15 + 1e-9) << east[i].id;
    EXPECT_GT(east[i].mile_marker - changes[i].mile_marker, 0.14) << east[i].id;
  }
  EXPECT_EQ(g.last().direction, Direction::east);
}

TEST(FwGps2Vsl, StartsIdleAndHoldsTheGantryBetweenThresholds) {
  const Corridor& c = Corridor::embedded();
  Gps2Vsl g(Gps2VslConfig{}, c);
  auto out = g.step(Gps2VslInputs{c.point_at(60.6)}, 0.1);
  EXPECT_EQ(out.state, GantryState::idle);
  EXPECT_EQ(out.why, Gps2VslReason::direction_unknown);  // one fix: no direction yet
  EXPECT_FALSE(out.in_corridor);
  drive(g, c, 60.6, 60.40);  // gantry 74 at 60.13 is 0.27 mi ahead: not yet
  EXPECT_EQ(g.last().state, GantryState::idle);
  EXPECT_EQ(g.last().why, Gps2VslReason::approaching);
  EXPECT_TRUE(g.last().in_corridor);
  drive(g, c, 60.40, 60.05);  // relevant at 60.28, passed at 60.13, held after it
  EXPECT_EQ(g.last().gantry_id, 74);
  EXPECT_EQ(g.last().why, Gps2VslReason::active);
  drive(g, c, 60.05, 59.70);  // next (53 at 59.44) qualifies at 59.59
  EXPECT_EQ(g.last().gantry_id, 74);
  drive(g, c, 59.70, 59.55);
  EXPECT_EQ(g.last().gantry_id, 53);
}

TEST(FwGps2Vsl, ReversingReturnsToIdle) {
  const Corridor& c = Corridor::embedded();
  Gps2VslConfig cfg;
  cfg.eastbound = false;  // the paper's westbound-only corridor
  Gps2Vsl g(cfg, c);
  drive(g, c, 60.40, 60.20);
  EXPECT_EQ(g.last().gantry_id, 74);
  drive(g, c, 60.20, 60.25);  // U-turn: eastbound now
  EXPECT_EQ(g.last().state, GantryState::idle);
  EXPECT_EQ(g.last().gantry_id, 0);
  EXPECT_EQ(g.last().direction, Direction::east);
  EXPECT_EQ(g.last().why, Gps2VslReason::direction_not_followed);
  EXPECT_FALSE(g.last().in_corridor);
}

TEST(FwGps2Vsl, LeavingThePolygonReturnsToIdle) {
  const Corridor& c = Corridor::embedded();
  Gps2Vsl g(Gps2VslConfig{}, c);
  drive(g, c, 53.6, 53.30);
  EXPECT_EQ(g.last().gantry_id, 41);
  // An exit ramp: the car leaves the road northwards, out of the polygon.
  LatLon p = c.point_at(53.30);
  for (int k = 0; k < 100; ++k) {
    p.lat_deg += 0.0003;
    g.step(Gps2VslInputs{p}, 0.1);
  }
  EXPECT_FALSE(g.last().inside_polygon);
  EXPECT_EQ(g.last().state, GantryState::idle);
  EXPECT_EQ(g.last().why, Gps2VslReason::outside_polygon);
}

TEST(FwGps2Vsl, GpsLostAfterTheTimeout) {
  const Corridor& c = Corridor::embedded();
  Gps2Vsl g(Gps2VslConfig{}, c);
  drive(g, c, 60.40, 60.20);
  ASSERT_EQ(g.last().gantry_id, 74);
  for (int k = 0; k < 19; ++k) g.step(Gps2VslInputs{}, 0.1);  // 1.9 s without a fix
  EXPECT_TRUE(g.last().gps_ok);
  EXPECT_EQ(g.last().gantry_id, 74);
  g.step(Gps2VslInputs{}, 0.11);  // past 2 s
  EXPECT_FALSE(g.last().gps_ok);
  EXPECT_TRUE(g.last().gantry_changed);
  EXPECT_EQ(g.last().gantry_id, 0);
  EXPECT_EQ(g.last().why, Gps2VslReason::gps_lost);
  EXPECT_FALSE(g.last().in_corridor);
  // Back: the direction is learnt again from the movement, then the gantry.
  drive(g, c, 60.19, 60.15);
  EXPECT_TRUE(g.last().gps_ok);
  EXPECT_EQ(g.last().gantry_id, 74);
}

TEST(FwGps2Vsl, HeadingFromSuccessiveFixes) {
  const Corridor& c = Corridor::embedded();
  Gps2Vsl g(Gps2VslConfig{}, c);
  const LatLon a{36.0, -86.6};
  g.step(Gps2VslInputs{a}, 0.1);
  EXPECT_FALSE(g.last().heading_deg.has_value());
  g.step(Gps2VslInputs{LatLon{36.0 + 20.0 / 111194.9, -86.6}}, 0.5);  // 20 m north in 0.5 s
  ASSERT_TRUE(g.last().heading_deg.has_value());
  EXPECT_NEAR(*g.last().heading_deg, 0.0, 0.01);
  g.step(Gps2VslInputs{LatLon{36.0 + 20.0 / 111194.9, -86.6 - 20.0 / (111194.9 * std::cos(36.0 * M_PI / 180))}}, 0.5);
  EXPECT_NEAR(*g.last().heading_deg, 270.0, 0.01);  // then 20 m west
}

// The fault matrix's gps_jump_small: a 15 m multipath jump (and the jump back) while
// westbound read as movement made a southward jump look like driving east, a reversal:
// gps2vsl went Idle and the firmware left the VSL speed until the next gantry's threshold
// (18 s on the set speed, above the posted limit). A jump now restarts the heading
// reference instead.
TEST(FwGps2Vsl, APositionJumpIsNotAReversal) {
  const Corridor& c = Corridor::embedded();
  Gps2Vsl g(Gps2VslConfig{}, c);
  drive(g, c, 60.40, 60.20, 22.0);
  ASSERT_EQ(g.last().gantry_id, 74);
  ASSERT_EQ(g.last().direction, Direction::west);
  const double step_mi = 22.0 * 0.1 / kMetresPerMile;
  double mm = 60.20;
  for (int k = 0; k < 50; ++k, mm -= step_mi) {
    LatLon p = c.point_at(mm);
    if (k >= 10 && k < 30) p.lat_deg -= 15.0 / kMetresPerDegreeForTests;  // 15 m south for 2 s, then back
    g.step(Gps2VslInputs{p}, 0.1);
    ASSERT_EQ(g.last().direction, Direction::west) << k;
    ASSERT_EQ(g.last().gantry_id, 74) << k;
    ASSERT_TRUE(g.last().in_corridor) << k;
  }
  // A real movement of the same size is still one: 15 m south over 1 s moves the reference.
  Gps2Vsl h(Gps2VslConfig{}, c);
  const LatLon a{36.0, -86.6};
  h.step(Gps2VslInputs{a}, 0.1);
  h.step(Gps2VslInputs{LatLon{36.0 - 15.0 / kMetresPerDegreeForTests, -86.6}}, 1.0);
  ASSERT_TRUE(h.last().heading_deg.has_value());
  EXPECT_NEAR(*h.last().heading_deg, 180.0, 0.01);
  // The same 15 m in 0.1 s (150 m/s, past 70 m/s + 2 m) is a jump: no heading from it.
  Gps2Vsl j(Gps2VslConfig{}, c);
  j.step(Gps2VslInputs{a}, 0.1);
  j.step(Gps2VslInputs{LatLon{36.0 - 15.0 / kMetresPerDegreeForTests, -86.6}}, 0.1);
  EXPECT_FALSE(j.last().heading_deg.has_value());
}

}  // namespace
}  // namespace sail::firmware
