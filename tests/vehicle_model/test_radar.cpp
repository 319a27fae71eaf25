// The radar: LEAD_DISTANCE and the 16 TRACK_A tracks, quantisation, the can_to_ros
// matching rule, noise, dropouts and outages.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cmath>
#include <random>
#include <string>

#include "sail/vehicle_model/radar.hpp"

using namespace sail::vehicle_model;

namespace {

using sail::test::error_of;

bool on_grid(double x, double res) { return std::abs(x / res - std::round(x / res)) < 1e-6; }

// can_to_ros: the lead distance from DSU_CRUISE, the relative speed from the radar track
// within 1 m of it with |lateral| <= 0.5 m, for distances < 252 m. Returns the track or -1.
int can_to_ros_match(const RadarOutput& out) {
  if (out.lead_distance_m >= 252) return -1;
  for (int k = 0; k < kRadarTracks; ++k) {
    const auto& t = out.tracks[k];
    if (t.valid && std::abs(t.long_dist_m - out.lead_distance_m) <= 1.0 && std::abs(t.lat_dist_m) <= 0.5) return k;
  }
  return -1;
}

RadarScene lead_at(double gap, double rel, int id = 5, double ego_v = 20) {
  RadarScene s;
  s.lead = RadarObject{id, gap, 0.0, rel};
  s.ego_speed_mps = ego_v;
  return s;
}

}  // namespace

TEST(VmRadar, NoLeadOrOutOfRangeIs252) {
  Radar radar(RadarConfig{});
  RadarScene empty;
  auto out = radar.step(0, 0.05, empty);
  EXPECT_EQ(out.lead_distance_m, kRadarNoLeadDistance);
  EXPECT_FALSE(out.lead_distance());
  EXPECT_EQ(out.lead_track, -1);
  EXPECT_EQ(can_to_ros_match(out), -1);
  out = radar.step(0.05, 0.05, lead_at(200.5, 0));  // max range 200
  EXPECT_EQ(out.lead_distance_m, 252);
  EXPECT_EQ(out.lead_track, -1);
  out = radar.step(0.1, 0.05, lead_at(199.0, 0));
  EXPECT_NE(out.lead_distance_m, 252);
  EXPECT_LE(out.lead_distance_m, 251);
  for (const auto& t : out.tracks)
    if (!t.valid) { EXPECT_DOUBLE_EQ(t.long_dist_m, kRadarNoTrackLongDist); }
}

TEST(VmRadar, ExactValuesWithoutNoise) {
  RadarConfig c;
  c.long_noise_sd_m = c.lat_noise_sd_m = c.rel_speed_noise_sd_mps = 0;
  c.clutter_count = 0;
  Radar radar(c);
  const auto out = radar.step(0, 0.05, lead_at(35.123, -1.2345));
  EXPECT_EQ(out.lead_distance_m, 35);
  ASSERT_EQ(out.lead_track, 0);
  const auto& t = out.tracks[0];
  EXPECT_TRUE(t.valid);
  EXPECT_TRUE(t.new_track);
  EXPECT_EQ(t.object_id, 5);
  EXPECT_NEAR(t.long_dist_m, 35.12, 1e-12);
  EXPECT_NEAR(t.lat_dist_m, 0.0, 1e-12);
  EXPECT_NEAR(t.rel_speed_mps, -1.225, 1e-12);  // -49.38 steps of 0.025 -> -49
  EXPECT_EQ(radar.step(0.05, 0.05, lead_at(35.5, 0)).lead_distance_m, 36);  // whole metres, nearest
  EXPECT_EQ(radar.step(0.1, 0.05, lead_at(-0.3, 0)).lead_distance_m, 0);    // overlapping: 0, not 252
  const auto fast = radar.step(0.15, 0.05, lead_at(50, -80));
  EXPECT_NEAR(fast.tracks[fast.lead_track].rel_speed_mps, kRadarRelMin, 1e-12);  // the signal's range
}

TEST(VmRadar, QuantisedAndFoundByCanToRosOverManySeeds) {
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    std::mt19937_64 r(seed);
    auto u = [&](double lo, double hi) { return lo + (hi - lo) * (double(r() >> 11) * 0x1.0p-53); };
    RadarConfig c;
    c.seed = seed;
    c.long_noise_sd_m = u(0, 0.4);
    c.lat_noise_sd_m = u(0, 0.3);
    c.rel_speed_noise_sd_mps = u(0, 0.3);
    c.clutter_count = int(u(0, 10));
    Radar radar(c);
    for (int k = 0; k < 300; ++k) {
      const double gap = u(0.5, 199.0), ego_v = u(0, 35);
      RadarScene s = lead_at(gap, u(-10, 10), 17, ego_v);
      s.others.push_back({18, gap + u(5, 40), 0.0, u(-5, 5)});     // the car beyond the lead
      s.others.push_back({19, u(0, 150), u(3, 4.5), u(-5, 5)});    // a neighbour in the next lane
      const auto out = radar.step(0.05 * k, 0.05, s);
      for (const auto& t : out.tracks) {
        if (!t.valid) continue;
        ASSERT_TRUE(on_grid(t.long_dist_m, kRadarLongRes)) << t.long_dist_m;
        ASSERT_TRUE(on_grid(t.lat_dist_m, kRadarLatRes)) << t.lat_dist_m;
        ASSERT_TRUE(on_grid(t.rel_speed_mps, kRadarRelSpeedRes)) << t.rel_speed_mps;
        ASSERT_GE(t.long_dist_m, 0.0);
      }
      ASSERT_GE(out.lead_track, 0);
      const auto& lead = out.tracks[out.lead_track];
      ASSERT_EQ(lead.object_id, 17);
      ASSERT_LE(std::abs(lead.long_dist_m - out.lead_distance_m), 0.5 + 1e-9);
      ASSERT_LE(std::abs(lead.lat_dist_m), 0.4 + 1e-9);
      ASSERT_EQ(out.lead_distance_m, std::lround(lead.long_dist_m));
      // can_to_ros finds exactly the lead (the track scan order is by slot; only the lead qualifies)
      const int m = can_to_ros_match(out);
      ASSERT_EQ(m, out.lead_track) << "seed " << seed << " gap " << gap;
      for (int k2 = 0; k2 < kRadarTracks; ++k2) {
        const auto& t = out.tracks[k2];
        if (k2 != m && t.valid && t.object_id != 17) {
          ASSERT_FALSE(std::abs(t.long_dist_m - out.lead_distance_m) <= 1.0 && std::abs(t.lat_dist_m) <= 0.5);
        }
      }
    }
  }
}

TEST(VmRadar, NoiseHasTheConfiguredSpread) {
  RadarConfig c;
  c.long_noise_sd_m = 0.2;
  c.rel_speed_noise_sd_mps = 0.1;
  c.clutter_count = 0;
  Radar radar(c);
  double sum = 0, sum2 = 0, rsum = 0, rsum2 = 0;
  const int n = 40000;
  for (int k = 0; k < n; ++k) {
    const auto out = radar.step(0.05 * k, 0.05, lead_at(60.0, 1.0));
    const auto& t = out.tracks[out.lead_track];
    sum += t.long_dist_m - 60.0;
    sum2 += (t.long_dist_m - 60.0) * (t.long_dist_m - 60.0);
    rsum += t.rel_speed_mps - 1.0;
    rsum2 += (t.rel_speed_mps - 1.0) * (t.rel_speed_mps - 1.0);
  }
  EXPECT_NEAR(sum / n, 0.0, 0.006);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.2, 0.006);
  EXPECT_NEAR(rsum / n, 0.0, 0.003);
  EXPECT_NEAR(std::sqrt(rsum2 / n), std::sqrt(0.01 + 0.025 * 0.025 / 12), 0.004);  // + quantisation
}

TEST(VmRadar, DropoutStatisticsOverManySeeds) {
  const double p = 0.08;
  long dropped = 0, total = 0, returns = 0, returns_new = 0;
  std::vector<double> per_seed;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    RadarConfig c;
    c.seed = seed;
    c.dropout_probability = p;
    Radar radar(c);
    bool was_dropped = false;
    long d = 0;
    for (int k = 0; k < 1000; ++k) {
      const auto out = radar.step(0.05 * k, 0.05, lead_at(40, 0));
      const bool lost = out.lead_distance_m == 252;
      EXPECT_EQ(lost, out.lead_dropped);
      EXPECT_EQ(lost, out.lead_track < 0);
      if (lost) {
        ++d;
        for (const auto& t : out.tracks) EXPECT_FALSE(t.valid && t.object_id == 5);
      } else if (was_dropped || k == 0) {
        ++returns;
        returns_new += out.tracks[out.lead_track].new_track;
      } else {
        EXPECT_FALSE(out.tracks[out.lead_track].new_track);
      }
      was_dropped = lost;
    }
    dropped += d;
    total += 1000;
    per_seed.push_back(d / 1000.0);
  }
  const double frac = double(dropped) / total;
  const double sd = std::sqrt(p * (1 - p) / total);
  EXPECT_NEAR(frac, p, 4 * sd);
  EXPECT_EQ(returns, returns_new);  // back after a dropout: a new track
  // per-seed fractions spread like a binomial of 1000
  double m = 0, v = 0;
  for (double f : per_seed) m += f;
  m /= per_seed.size();
  for (double f : per_seed) v += (f - m) * (f - m);
  v /= per_seed.size() - 1;
  EXPECT_NEAR(std::sqrt(v), std::sqrt(p * (1 - p) / 1000), 0.003);

  RadarConfig never;
  Radar r0(never);
  for (int k = 0; k < 2000; ++k) ASSERT_NE(r0.step(0.05 * k, 0.05, lead_at(40, 0)).lead_distance_m, 252);
}

TEST(VmRadar, OutageWindowsSilenceEverything) {
  RadarConfig c;
  c.outages = {{10.0, 12.0}};
  c.clutter_count = 3;
  Radar radar(c);
  for (int k = 0; k < 400; ++k) {
    const double t = 0.05 * k;
    const auto out = radar.step(t, 0.05, lead_at(30, 0));
    const bool inside = t >= 10.0 && t < 12.0;
    EXPECT_EQ(out.outage, inside) << t;
    if (inside) {
      EXPECT_EQ(out.lead_distance_m, 252);
      for (const auto& tr : out.tracks) EXPECT_FALSE(tr.valid);
    } else {
      EXPECT_NE(out.lead_distance_m, 252);
      const bool first_after = t >= 12.0 && t < 12.0 + 0.05 - 1e-9;
      if (k == 0 || first_after) { EXPECT_TRUE(out.tracks[out.lead_track].new_track) << t; }
      else { EXPECT_FALSE(out.tracks[out.lead_track].new_track) << t; }
    }
  }
}

TEST(VmRadar, TracksAreStableAndClutterStaysBesideTheLane) {
  RadarConfig c;
  c.clutter_count = 5;
  Radar radar(c);
  int lead_slot = -1, clutter_seen = 0, respawns = 0;
  std::array<int, kRadarTracks> last_id{};
  for (int k = 0; k < 4000; ++k) {
    RadarScene s = lead_at(25 + 5 * std::sin(k * 0.01), 0.3, 9, 30);
    s.others.push_back({10, 60, 0, 0});
    const auto out = radar.step(0.05 * k, 0.05, s);
    if (lead_slot < 0) lead_slot = out.lead_track;
    ASSERT_EQ(out.lead_track, lead_slot);  // the lead keeps its track
    for (int i = 0; i < kRadarTracks; ++i) {
      const auto& t = out.tracks[i];
      if (!t.valid) continue;
      if (t.object_id < 0) {  // clutter: stationary beside the road
        ++clutter_seen;
        ASSERT_GE(std::abs(t.lat_dist_m), c.clutter_min_lat_m - 0.3);
        ASSERT_NEAR(t.rel_speed_mps, -30.0, 0.3);
      }
      if (k > 0 && t.object_id != last_id[i]) {
        ASSERT_TRUE(t.new_track);
        ++respawns;
      }
      if (k > 0 && t.object_id == last_id[i]) { ASSERT_FALSE(t.new_track); }
      last_id[i] = t.object_id;
    }
  }
  EXPECT_GT(clutter_seen, 4000 * 4);
  EXPECT_GT(respawns, 10);  // clutter passes at 30 m/s and respawns far ahead
}

TEST(VmRadar, DeterministicForASeed) {
  auto run = [](std::uint64_t seed) {
    RadarConfig c;
    c.seed = seed;
    c.dropout_probability = 0.1;
    Radar radar(c);
    std::vector<double> out;
    for (int k = 0; k < 500; ++k) {
      const auto o = radar.step(0.05 * k, 0.05, lead_at(50, -1));
      out.push_back(o.lead_distance_m);
      for (const auto& t : o.tracks) out.insert(out.end(), {double(t.valid), t.long_dist_m, t.lat_dist_m, t.rel_speed_mps});
    }
    return out;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(VmRadar, SceneFromTraffic) {
  TrafficConfig tc;
  tc.vehicles_ahead = 3;
  tc.vehicles_behind = 1;
  const EgoState ego{100, 20};
  Traffic traffic(tc, ego);
  const auto s = radar_scene(traffic, ego, 1);
  const auto l = traffic.leader_of_ego(ego);
  ASSERT_TRUE(s.lead);
  EXPECT_EQ(s.lead->id, l->id);
  EXPECT_DOUBLE_EQ(s.lead->long_dist_m, l->gap_m);
  EXPECT_DOUBLE_EQ(s.lead->rel_speed_mps, l->speed_mps - ego.v);
  EXPECT_DOUBLE_EQ(s.lead->lat_dist_m, 0);
  ASSERT_EQ(s.others.size(), 1u);
  const auto& beyond = traffic.vehicles()[traffic.ego_index() - 2];
  EXPECT_EQ(s.others[0].id, beyond.id);
  EXPECT_DOUBLE_EQ(s.others[0].long_dist_m, beyond.s - beyond.length - ego.s);
  EXPECT_EQ(radar_scene(traffic, ego, 5).others.size(), 2u);  // only two vehicles beyond
  tc.vehicles_ahead = 0;
  Traffic open(tc, ego);
  EXPECT_FALSE(radar_scene(open, ego).lead);
}

TEST(VmRadar, BadConfigNamesTheKey) {
  RadarConfig c;
  c.max_range_m = 300;
  EXPECT_EQ(error_of([&] { Radar r(c); }), "radar.max_range_m: expected a range in (0, 251] m, got 300");
  c = {};
  c.lead_lat_limit_m = 0.6;
  EXPECT_NE(error_of([&] { Radar r(c); }).find("radar.lead_lat_limit_m"), std::string::npos);
  c = {};
  c.dropout_probability = 1.5;
  EXPECT_NE(error_of([&] { Radar r(c); }).find("radar.dropout_probability"), std::string::npos);
  c = {};
  c.outages = {{5, 4}};
  EXPECT_NE(error_of([&] { Radar r(c); }).find("radar.outages[0].t_end"), std::string::npos);
  c = {};
  c.clutter_count = 16;
  EXPECT_NE(error_of([&] { Radar r(c); }).find("radar.clutter_count"), std::string::npos);
  Radar ok(RadarConfig{});
  EXPECT_NE(error_of([&] { ok.step(0, -1, {}); }).find("expected dt >= 0 s"), std::string::npos);
}
