// The traffic lane: wave field, speed profiles and their files, car-following models,
// the pilot, cut-ins, and the invariants (no overlap, no reversing, order) over seeds.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "sail/vehicle_model/traffic.hpp"

using namespace sail::vehicle_model;

namespace {

using sail::test::error_of;

SpeedProfile parse_profile(const std::string& text) {
  std::istringstream in(text);
  return parse_profile_csv(in, "p.csv");
}

// A simple human ego for closed-loop tests: IDM on its leader, never past the gap floor.
struct TestEgo {
  EgoState st;
  double v0 = 30.0;
  void step(double dt, const Traffic& tr) {
    double a = 1.0 * (1.0 - std::pow(st.v / v0, 4));
    if (auto l = tr.leader_of_ego(st)) {
      const double ss = 2.0 + std::max(0.0, st.v * 1.4 + st.v * (st.v - l->speed_mps) / (2.0 * std::sqrt(1.5)));
      a -= 1.0 * std::pow(ss / std::max(l->gap_m, 0.1), 2);
    }
    a = std::max(a, -9.0);
    const double v_new = std::max(0.0, st.v + a * dt);
    double s_new = st.s + 0.5 * (st.v + v_new) * dt;
    if (auto l = tr.leader_of_ego(st)) s_new = std::max(st.s, std::min(s_new, st.s + l->gap_m - 0.2));
    st.s = s_new;
    st.v = v_new;
  }
};

}  // namespace

// ----------------------------------------------------------------------------- field

TEST(VmTrafficField, WavesTravelUpstreamAtTheWaveSpeed) {
  WaveFieldConfig c;
  c.free_speed_mps = 30;
  c.congested_speed_mps = 14;
  c.amplitude_mps = 10;
  c.wave_speed_mps = 5;
  c.period_s = 90;
  const WaveField f(c);
  double lo = 1e9, hi = -1e9;
  for (int i = 0; i < 500; ++i) {
    const double s = 37.0 * i, t = 3.1 * i;
    // the pattern seen at (s, t) is seen dt later c dt upstream
    EXPECT_NEAR(f.speed_mps(s - 5.0 * 17.0, t + 17.0), f.speed_mps(s, t), 1e-9);
    // and repeats every period at a fixed point
    EXPECT_NEAR(f.speed_mps(s, t + 90.0), f.speed_mps(s, t), 1e-9);
    lo = std::min(lo, f.speed_mps(s, t));
    hi = std::max(hi, f.speed_mps(s, t));
  }
  EXPECT_GE(lo, 4.0 - 1e-9);
  EXPECT_LE(hi, 24.0 + 1e-9);
  EXPECT_LT(lo, 5.0);
  EXPECT_GT(hi, 23.0);
}

TEST(VmTrafficField, EnvelopesConfineTheWaves) {
  WaveFieldConfig c;
  c.zone_begin_m = 1000;
  c.zone_end_m = 2000;
  c.zone_ramp_m = 200;
  c.t_on_s = 100;
  c.t_off_s = 200;
  c.time_ramp_s = 0;
  const WaveField f(c);
  for (double t : {150.0, 160.0}) {
    EXPECT_DOUBLE_EQ(f.speed_mps(700, t), c.free_speed_mps);
    EXPECT_DOUBLE_EQ(f.speed_mps(2300, t), c.free_speed_mps);
    EXPECT_LT(f.speed_mps(1500, t), c.free_speed_mps);
  }
  EXPECT_DOUBLE_EQ(f.speed_mps(1500, 99.9), c.free_speed_mps);   // step in time
  EXPECT_DOUBLE_EQ(f.speed_mps(1500, 200.1), c.free_speed_mps);
  // halfway down the ramp: halfway between free and the zone speed
  const double zone = f.speed_mps(2000, 150), half = f.speed_mps(2100, 150);
  WaveFieldConfig whole = c;
  whole.zone_end_m = 1e12;
  const double zone_at_2100 = WaveField(whole).speed_mps(2100, 150);
  EXPECT_NEAR(half, 0.5 * (c.free_speed_mps + zone_at_2100), 1e-9);
  EXPECT_LE(zone, c.free_speed_mps);
}

TEST(VmTrafficField, BadValuesNameTheKey) {
  WaveFieldConfig c;
  c.wave_speed_mps = 0;
  EXPECT_NE(error_of([&] { WaveField f(c); }).find("waves.wave_speed_mps: expected a number > 0, got 0"), std::string::npos);
  c = {};
  c.congested_speed_mps = 40;
  EXPECT_NE(error_of([&] { WaveField f(c); }).find("waves.congested_speed_mps"), std::string::npos);
  c = {};
  c.zone_end_m = -1e13;
  EXPECT_NE(error_of([&] { WaveField f(c); }).find("waves.zone_end_m"), std::string::npos);
}

// ----------------------------------------------------------------------------- profiles

TEST(VmTrafficProfile, HeldProfileInterpolatesAndIntegratesExactly) {
  const SpeedProfile p({10, 20, 30}, {5, 15, 15}, false);
  EXPECT_DOUBLE_EQ(p.speed_at(0), 5);
  EXPECT_DOUBLE_EQ(p.speed_at(15), 10);
  EXPECT_DOUBLE_EQ(p.speed_at(100), 15);
  EXPECT_DOUBLE_EQ(p.accel_at(12), 1.0);
  EXPECT_DOUBLE_EQ(p.accel_at(25), 0.0);
  EXPECT_DOUBLE_EQ(p.accel_at(40), 0.0);
  // distance from t = 0: 50 m at 5 m/s to t = 10, then the ramp, then constant
  EXPECT_DOUBLE_EQ(p.distance_at(10), 50);
  EXPECT_DOUBLE_EQ(p.distance_at(15), 50 + 5 * 5 + 0.5 * 1 * 25);
  EXPECT_DOUBLE_EQ(p.distance_at(20), 50 + 100);
  EXPECT_DOUBLE_EQ(p.distance_at(40), 150 + 15 * 20);
}

TEST(VmTrafficProfile, LoopedProfileRepeatsAndClosesTheLoop) {
  const SpeedProfile p({100, 101, 102}, {10, 12, 14}, true);  // shifted to start at 0
  EXPECT_DOUBLE_EQ(p.period(), 3.0);
  EXPECT_DOUBLE_EQ(p.speed_at(0), 10);
  EXPECT_DOUBLE_EQ(p.speed_at(2.5), 12);  // halfway back from 14 to 10
  EXPECT_DOUBLE_EQ(p.speed_at(4), 12);
  const double per_period = 11 + 13 + 12;
  EXPECT_DOUBLE_EQ(p.distance_at(3), per_period);
  EXPECT_NEAR(p.distance_at(3 * 7 + 1.5), 7 * per_period + p.distance_at(1.5), 1e-9);
  EXPECT_DOUBLE_EQ(p.distance_at(1.5), 11 + 12 * 0.5 + 0.5 * 2 * 0.25);
}

TEST(VmTrafficProfile, ProfileCsvWithHeaderAndComments) {
  const auto p = parse_profile("# a hard brake\nt,speed_mps\n0,20\n\n5, 20\n8,2.5\r\n");
  ASSERT_EQ(p.size(), 3u);
  EXPECT_FALSE(p.loop());
  EXPECT_DOUBLE_EQ(p.speed_at(6.5), 11.25);
  EXPECT_DOUBLE_EQ(p.speed_at(60), 2.5);
}

TEST(VmTrafficProfile, ProfileCsvErrorsNameTheLine) {
  EXPECT_EQ(error_of([] { parse_profile("t,speed_mps\n0,20\n1,x\n"); }),
            "p.csv:3: expected a speed in m/s in field 2, got 'x'");
  EXPECT_EQ(error_of([] { parse_profile("0,20\n1\n"); }), "p.csv:2: expected 2 comma-separated fields t,speed_mps, got 1");
  EXPECT_EQ(error_of([] { parse_profile("0,20\n0,21\n"); }),
            "p.csv:2: expected time to increase (previous 0 s), got 0");
  EXPECT_EQ(error_of([] { parse_profile("# c\n0,-1\n"); }), "p.csv:2: expected a speed >= 0 m/s, got -1");
  EXPECT_EQ(error_of([] { parse_profile("time,speed\n"); }), "p.csv:1: expected a time in s in field 1, got 'time'");
  EXPECT_EQ(error_of([] { parse_profile("# only a comment\n"); }), "p.csv: expected at least one row t,speed_mps, got none");
  EXPECT_EQ(error_of([] { load_profile_csv("/nonexistent/p.csv"); }), "/nonexistent/p.csv: cannot open for reading");
  // A device is read up to the cap of one document, not until memory runs out.
  EXPECT_EQ(error_of([] { load_trace_csv("/dev/zero"); }), "/dev/zero: is larger than 64 MiB, the most read from one file");
  EXPECT_EQ(error_of([] { load_profile_csv("/dev/zero"); }), "/dev/zero: is larger than 64 MiB, the most read from one file");
}

TEST(VmTrafficProfile, TraceCsvErrorsNameTheLine) {
  std::istringstream bad_cols("0,1,2,3\n0.1,1,2\n");
  EXPECT_EQ(error_of([&] { parse_trace_csv(bad_cols, "tr.csv"); }),
            "tr.csv:2: expected at least 4 comma-separated columns (1: time s, 4: speed m/s), got 3");
  std::istringstream bad_speed("0,a,b,3\n0.1,a,b,nan?\n");
  EXPECT_EQ(error_of([&] { parse_trace_csv(bad_speed, "tr.csv"); }),
            "tr.csv:2: expected a speed in m/s in column 4, got 'nan?'");
  std::istringstream ok("0,not,used,3\n0.5,x,y,4\n");  // columns 2 and 3 are never read
  const auto p = parse_trace_csv(ok, "tr.csv");
  EXPECT_TRUE(p.loop());
  EXPECT_DOUBLE_EQ(p.period(), 1.0);
}

TEST(VmTrafficProfile, RealRingRoadTraceLoads) {
  const std::filesystem::path path = std::filesystem::path(SAIL_SHARED_DIR) / "data/traffic/ring_expA_vehicle_1.csv";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const auto p = load_trace_csv(path);
  EXPECT_EQ(p.size(), 12480u + 1);  // + the closing sample
  EXPECT_TRUE(p.loop());
  EXPECT_NEAR(p.period(), 416.0, 1e-6);  // 12480 samples at 30 Hz
  double lo = 1e9, hi = 0, sum = 0;
  for (int i = 0; i < 12480; ++i) {
    const double v = p.speed_at(i / 30.0);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    sum += v;
  }
  EXPECT_NEAR(lo, 4.2, 0.1);
  EXPECT_NEAR(hi, 12.7, 0.1);
  EXPECT_NEAR(sum / 12480, 9.0, 0.1);
  EXPECT_NEAR(p.speed_at(0.0), 7.833563475166838153, 1e-12);
  EXPECT_NEAR(p.speed_at(416.0 * 3), p.speed_at(0.0), 1e-9);
}

// ----------------------------------------------------------------------------- traffic

TEST(VmTraffic, BadConfigNamesTheKey) {
  TrafficConfig c;
  c.vehicles_ahead = -1;
  EXPECT_EQ(error_of([&] { Traffic t(c, {}); }), "traffic.vehicles_ahead: expected an integer >= 0, got -1");
  c = {};
  c.head.kind = HeadKind::profile;
  EXPECT_NE(error_of([&] { Traffic t(c, {}); }).find("traffic.head.profile"), std::string::npos);
  c = {};
  c.driver.idm.time_headway_s = -1;
  EXPECT_EQ(error_of([&] { Traffic t(c, {}); }), "traffic.idm.time_headway_s: expected a number >= 0, got -1");
  c = {};
  c.driver_variation = 0.6;
  EXPECT_NE(error_of([&] { Traffic t(c, {}); }).find("traffic.driver_variation"), std::string::npos);
  c = {};
  c.head.waves.period_s = 0;
  EXPECT_NE(error_of([&] { Traffic t(c, {}); }).find("traffic.head.waves.period_s"), std::string::npos);
  c = {};
  c.cut_in.min_front_gap_m = 0.1;
  EXPECT_NE(error_of([&] { Traffic t(c, {}); }).find("traffic.cut_in.min_front_gap_m"), std::string::npos);
  Traffic t(TrafficConfig{}, {});
  EXPECT_NE(error_of([&] { t.step(0.0, {}); }).find("expected dt > 0 s"), std::string::npos);
}

TEST(VmTraffic, LayoutPilotAheadOfTheEgoHeadInFront) {
  TrafficConfig c;
  c.vehicles_ahead = 4;
  c.vehicles_behind = 3;
  c.driver_variation = 0;
  const EgoState ego{1000, 20};
  Traffic t(c, ego);
  const auto& v = t.vehicles();
  ASSERT_EQ(v.size(), 7u);
  EXPECT_EQ(t.ego_index(), 4u);
  EXPECT_EQ(v[0].role, VehicleRole::head);
  for (std::size_t i = 1; i < v.size(); ++i) {
    EXPECT_EQ(v[i].role, VehicleRole::follower);
    EXPECT_LT(v[i].s, v[i - 1].s);
  }
  ASSERT_NE(t.pilot(), nullptr);
  EXPECT_EQ(t.pilot()->id, v[3].id);
  EXPECT_TRUE(v[3].pilot);
  const auto l = t.leader_of_ego(ego);
  ASSERT_TRUE(l);
  EXPECT_EQ(l->id, t.pilot()->id);
  // the IDM equilibrium gap at 20 m/s: (s0 + v T) / sqrt(1 - (v/v0)^4)
  const double eq = (2.0 + 20 * 1.5) / std::sqrt(1 - std::pow(20.0 / 31.0, 4));
  EXPECT_NEAR(l->gap_m, eq, 1e-9);
  EXPECT_NEAR(ego.s - c.ego_length_m - v[4].s, eq, 1e-9);  // the first follower behind
  std::set<int> ids;
  for (const auto& x : v) ids.insert(x.id);
  EXPECT_EQ(ids.size(), v.size());
  EXPECT_EQ(ids.count(kEgoVehicleId), 0u);

  TrafficConfig timed = c;  // a given starting time gap instead of the equilibrium
  timed.initial_time_gap_s = 2.0;
  Traffic tg(timed, ego);
  EXPECT_NEAR(tg.leader_of_ego(ego)->gap_m, 40.0, 1e-9);
  for (std::size_t i = 1; i < tg.vehicles().size(); ++i)
    if (i != tg.ego_index()) {
      EXPECT_NEAR(tg.vehicles()[i - 1].s - tg.vehicles()[i - 1].length - tg.vehicles()[i].s, 40.0, 1e-9);
    }
  timed.initial_time_gap_s = 0.05;  // never inside the jam distance
  EXPECT_NEAR(Traffic(timed, ego).leader_of_ego(ego)->gap_m, 2.0, 1e-9);

  TrafficConfig none = c;
  none.vehicles_ahead = 0;
  Traffic open(none, ego);
  EXPECT_FALSE(open.leader_of_ego(ego));
  EXPECT_EQ(open.pilot(), nullptr);
}

TEST(VmTraffic, EquilibriumIsSteady) {
  for (auto model : {FollowerModel::idm, FollowerModel::gunter_linear}) {
    TrafficConfig c;
    c.vehicles_ahead = 6;
    c.vehicles_behind = 4;
    c.driver_variation = 0;
    c.driver.model = model;
    c.head.waves.congested_speed_mps = c.head.waves.free_speed_mps = 25;  // a uniform 25 m/s field
    c.head.waves.amplitude_mps = 0;
    EgoState ego{0, 25};
    Traffic t(c, ego);
    for (int k = 0; k < 600; ++k) {
      t.step(0.1, ego);
      ego.s += 25 * 0.1;
      for (const auto& v : t.vehicles()) ASSERT_NEAR(v.a, 0.0, 1e-6) << "vehicle " << v.id << " step " << k;
    }
  }
}

TEST(VmTraffic, FollowerAccelerationsAreTheModels) {
  // A profile head at 20 m/s; everyone else starts at 25 m/s at their equilibrium gap,
  // so the pilot's first acceleration is the relative-speed term alone.
  TrafficConfig c;
  c.vehicles_ahead = 2;
  c.vehicles_behind = 0;
  c.driver_variation = 0;
  c.head.kind = HeadKind::profile;
  c.head.profile = SpeedProfile({0}, {20}, false);
  c.driver.model = FollowerModel::gunter_linear;
  const EgoState ego{0, 25};
  {
    Traffic t(c, ego);
    t.step(0.05, ego);
    const auto& p = c.driver.linear;
    EXPECT_NEAR(t.vehicles()[1].a, p.k2 * (20.0 - 25.0), 1e-9);  // k1 (s - s0 - tau v) = 0
  }
  c.driver.model = FollowerModel::idm;
  {
    Traffic t(c, ego);
    const double gap = t.vehicles()[0].s - t.vehicles()[0].length - t.vehicles()[1].s;
    t.step(0.05, ego);
    const auto& p = c.driver.idm;
    const double v = 25, dv = 5;
    const double ss = p.min_gap_m + v * p.time_headway_s + v * dv / (2 * std::sqrt(p.max_accel_mps2 * p.comfort_decel_mps2));
    const double expected = p.max_accel_mps2 * (1 - std::pow(v / p.v0_mps, 4) - std::pow(ss / gap, 2));
    EXPECT_NEAR(t.vehicles()[1].a, expected, 1e-9);
  }
}

TEST(VmTraffic, ProfileHeadReplaysItsProfileExactly) {
  TrafficConfig c;
  c.vehicles_ahead = 3;
  c.vehicles_behind = 0;
  c.head.kind = HeadKind::profile;
  c.head.profile = SpeedProfile({0, 10, 20, 30}, {25, 25, 5, 5}, false);  // hard-ish braking lead
  const EgoState ego{500, 25};
  Traffic a(c, ego), b(c, ego);
  const double s0 = a.vehicles()[0].s;
  for (int k = 1; k <= 400; ++k) {
    a.step(0.1, ego);
    if (k % 2 == 0) b.step(0.2, ego);
    const double t = 0.1 * k;
    ASSERT_NEAR(a.vehicles()[0].s, s0 + c.head.profile.distance_at(t), 1e-9);
    ASSERT_NEAR(a.vehicles()[0].v, c.head.profile.speed_at(t), 1e-9);
    if (k % 2 == 0) { ASSERT_NEAR(b.vehicles()[0].s, a.vehicles()[0].s, 1e-9); }  // independent of the step
  }
  EXPECT_NEAR(a.time(), 40.0, 1e-9);
}

TEST(VmTraffic, TraceHeadLoops) {
  std::ostringstream csv;
  csv.precision(17);
  for (int i = 0; i < 300; ++i) csv << i / 30.0 << ",0,0," << 8.0 + 2.0 * std::sin(i / 20.0) << "\n";
  std::istringstream in(csv.str());
  TrafficConfig c;
  c.vehicles_ahead = 1;
  c.vehicles_behind = 0;
  c.head.kind = HeadKind::profile;
  c.head.profile = parse_trace_csv(in, "trace");
  const EgoState ego{0, 8};
  Traffic t(c, ego);
  const double period = c.head.profile.period();
  EXPECT_NEAR(period, 10.0, 1e-9);
  for (int k = 1; k <= 350; ++k) {  // 35 s: three and a half loops
    t.step(0.1, ego);
    ASSERT_NEAR(t.vehicles()[0].v, c.head.profile.speed_at(std::fmod(0.1 * k, period)), 1e-9);
  }
}

TEST(VmTraffic, WaveHeadTracksTheField) {
  TrafficConfig c;
  c.vehicles_ahead = 1;
  c.vehicles_behind = 0;
  const EgoState ego{0, 31};
  Traffic t(c, ego);
  const WaveField& f = *dynamic_cast<const WaveField*>(t.field());
  double lo = 1e9, hi = 0;
  for (int k = 0; k < 6000; ++k) {
    t.step(0.1, ego);
    const auto& h = t.vehicles()[0];
    ASSERT_LE(h.a, c.head.max_accel_mps2 + 1e-9);
    ASSERT_GE(h.a, -c.head.max_decel_mps2 - 1e-9);
    if (k > 600) {
      lo = std::min(lo, h.v);
      hi = std::max(hi, h.v);
    }
  }
  // stop-and-go: the head sees the congested band, within the field's bounds
  EXPECT_GT(hi - lo, 5.0);
  EXPECT_GE(lo, f.config().congested_speed_mps - f.config().amplitude_mps - 1.0);
  EXPECT_LE(hi, f.config().congested_speed_mps + f.config().amplitude_mps + 1.0);
}

TEST(VmTraffic, DeterministicForASeed) {
  TrafficConfig c;
  c.vehicles_ahead = 8;
  c.vehicles_behind = 4;
  c.driver_variation = 0.2;
  c.cut_in.rate_per_min = 2;
  auto run = [&](std::uint64_t seed) {
    c.seed = seed;
    TestEgo ego{{0, 20}, 22};
    Traffic t(c, ego.st);
    for (int k = 0; k < 3000; ++k) {
      t.step(0.1, ego.st);
      ego.step(0.1, t);
    }
    std::vector<double> out;
    for (const auto& v : t.vehicles()) out.insert(out.end(), {double(v.id), v.s, v.v, v.a});
    out.push_back(double(t.cut_ins().size()));
    return out;
  };
  EXPECT_EQ(run(7), run(7));  // bitwise
  EXPECT_NE(run(7), run(8));
}

TEST(VmTraffic, InvariantsOverManySeeds) {
  // Random lanes, models, strong waves or a braking profile, heavy driver variation,
  // frequent cut-ins, a human ego and random step lengths: no gap below the floor, no
  // negative speed, no reversing, and the order only ever changes by a cut-in ahead of
  // the ego.
  int cut_ins = 0;
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    std::mt19937_64 r(seed * 7919);
    auto u = [&](double lo, double hi) { return lo + (hi - lo) * (double(r() >> 11) * 0x1.0p-53); };
    TrafficConfig c;
    c.seed = seed;
    c.vehicles_ahead = int(u(0, 12));
    c.vehicles_behind = int(u(0, 6));
    c.driver.model = seed % 2 ? FollowerModel::idm : FollowerModel::gunter_linear;
    c.driver_variation = u(0, 0.4);
    c.cut_in.rate_per_min = u(0, 6);
    c.cut_in.dwell_s = u(0, 5);
    c.cut_in.min_interval_s = u(0, 20);
    if (seed % 3 == 0) {
      c.head.kind = HeadKind::profile;
      c.head.profile = SpeedProfile({0, 20, 24, 60, 80, 84}, {30, 30, 0, 0, 25, 3}, false);  // emergency stops
    } else {
      c.head.waves.amplitude_mps = u(4, 15);
      c.head.waves.congested_speed_mps = u(5, 20);
      c.head.waves.period_s = u(30, 200);
    }
    TestEgo ego{{u(0, 1000), u(0, 30)}, u(15, 35)};
    Traffic t(c, ego.st);
    std::map<int, double> last_s;
    std::vector<int> order;
    for (const auto& v : t.vehicles()) order.push_back(v.id);
    const double floor = c.min_gap_m - 1e-9;
    for (int k = 0; k < 2500; ++k) {
      const double dt = u(0.02, 0.3);
      const std::size_t before = t.cut_ins().size();
      t.step(dt, ego.st);
      const auto& vs = t.vehicles();
      // order: the previous ids in the same order, plus cut-ins just ahead of the ego
      std::vector<int> ids;
      for (const auto& v : vs) ids.push_back(v.id);
      std::vector<int> kept;
      for (int id : ids)
        if (std::find(order.begin(), order.end(), id) != order.end()) kept.push_back(id);
      ASSERT_EQ(kept, order) << "seed " << seed << " step " << k;
      ASSERT_EQ(ids.size(), order.size() + (t.cut_ins().size() - before));
      if (t.cut_ins().size() > before) {
        ASSERT_EQ(vs[t.ego_index() - 1].id, t.cut_ins().back().vehicle_id);
        ASSERT_EQ(vs[t.ego_index() - 1].role, VehicleRole::cut_in);
      }
      order = ids;
      for (std::size_t i = 0; i < vs.size(); ++i) {
        ASSERT_GE(vs[i].v, 0.0);
        ASSERT_TRUE(std::isfinite(vs[i].s));
        if (last_s.count(vs[i].id)) { ASSERT_GE(vs[i].s, last_s[vs[i].id]) << "reversed, seed " << seed; }
        last_s[vs[i].id] = vs[i].s;
        if (i > 0 && i != t.ego_index()) { ASSERT_GE(vs[i - 1].s - vs[i - 1].length - vs[i].s, floor) << "seed " << seed; }
        if (i == t.ego_index()) { ASSERT_GE(ego.st.s - c.ego_length_m - vs[i].s, floor) << "seed " << seed; }
      }
      ego.step(dt, t);
    }
    cut_ins += int(t.cut_ins().size());
  }
  EXPECT_GT(cut_ins, 10);  // the cut-in path was exercised
}

TEST(VmTraffic, CutInsWhenTheEgoLeavesALargeGap) {
  TrafficConfig c;
  c.vehicles_ahead = 3;
  c.vehicles_behind = 2;
  c.head.waves.amplitude_mps = 0;
  c.head.waves.congested_speed_mps = c.head.waves.free_speed_mps = 30;  // prevailing 30 m/s
  c.cut_in.rate_per_min = 3;
  c.cut_in.dwell_s = 4;
  c.cut_in.min_interval_s = 15;
  c.cut_in.max_count = 5;
  EgoState ego{0, 20};  // the VSL-following ego, 10 m/s slower than traffic
  Traffic t(c, ego);
  const int pilot_id = t.pilot()->id;
  double gap_large_since = -1;
  for (int k = 0; k < 20000; ++k) {
    const auto l = t.leader_of_ego(ego);
    ASSERT_TRUE(l);
    const bool large = l->gap_m > c.cut_in.min_gap_m && l->gap_m / ego.v > c.cut_in.min_time_gap_s;
    if (large && gap_large_since < 0) gap_large_since = t.time();
    if (!large) gap_large_since = -1;
    const std::size_t before = t.cut_ins().size();
    t.step(0.1, ego);
    if (t.cut_ins().size() > before) {
      const auto& ev = t.cut_ins().back();
      EXPECT_GE(ev.t - gap_large_since, c.cut_in.dwell_s - 0.1 - 1e-9);
      if (before > 0) { EXPECT_GE(ev.t - t.cut_ins()[before - 1].t, c.cut_in.min_interval_s - 1e-9); }
      const auto nl = t.leader_of_ego(ego);
      EXPECT_EQ(nl->id, ev.vehicle_id);
      EXPECT_NEAR(nl->gap_m, ev.rear_gap_m, 1e-9);
      EXPECT_GE(ev.rear_gap_m, std::max(c.cut_in.min_rear_gap_m, c.cut_in.min_rear_time_gap_s * ego.v) - 1e-9);
      EXPECT_GE(ev.front_gap_m, c.cut_in.min_front_gap_m - 1e-9);
      EXPECT_NEAR(ev.rear_gap_m + ev.front_gap_m + c.vehicle_length_m, ev.gap_before_m, 1e-9);
      gap_large_since = -1;
    }
    ego.s += ego.v * 0.1;
  }
  EXPECT_EQ(t.cut_ins().size(), 5u);  // the pool runs out
  EXPECT_NE(t.leader_of_ego(ego)->id, pilot_id);
  EXPECT_EQ(t.vehicles().size(), 10u);

  c.cut_in.rate_per_min = 0;  // disabled
  Traffic none(c, EgoState{0, 20});
  ego = {0, 20};
  for (int k = 0; k < 5000; ++k) {
    none.step(0.1, ego);
    ego.s += ego.v * 0.1;
  }
  EXPECT_TRUE(none.cut_ins().empty());
  EXPECT_EQ(none.leader_of_ego(ego)->id, none.pilot()->id);
}

TEST(VmTraffic, CutInRateScalesTheCount) {
  // Exposure-based: with the gap always large, cut-ins come at about rate_per_min per
  // minute of exposure beyond the dwell (the interval limit off).
  auto count = [](double rate, std::uint64_t seed) {
    TrafficConfig c;
    c.seed = seed;
    c.vehicles_ahead = 1;
    c.vehicles_behind = 0;
    c.head.kind = HeadKind::profile;
    c.head.profile = SpeedProfile({0}, {30}, false);
    c.cut_in.rate_per_min = rate;
    c.cut_in.dwell_s = 0;
    c.cut_in.min_interval_s = 0;
    c.cut_in.min_time_gap_s = 0;
    c.cut_in.min_gap_m = 0;
    EgoState ego{0, 0};  // parked: the gap only grows
    Traffic t(c, ego);
    for (int k = 0; k < 6000; ++k) t.step(0.1, ego);  // 10 minutes
    return t.cut_ins().size();
  };
  std::size_t n1 = 0, n4 = 0;
  for (std::uint64_t s = 1; s <= 20; ++s) {
    n1 += count(1, s);
    n4 += count(4, s);
  }
  EXPECT_NEAR(n1 / 200.0, 1.0, 0.25);  // 20 runs x 10 min
  EXPECT_NEAR(n4 / 200.0, 4.0, 0.5);
}

TEST(VmTraffic, HardLeadBrakingIsSurvivedWithoutTheFloor) {
  // The linear (ACC-like) model alone brakes too late for a 6 m/s^2 stop from 30 m/s;
  // the driver override stops every follower short of the gap floor, within the
  // emergency deceleration.
  for (auto model : {FollowerModel::idm, FollowerModel::gunter_linear}) {
    TrafficConfig c;
    c.vehicles_ahead = 6;
    c.vehicles_behind = 0;
    c.driver.model = model;
    c.head.kind = HeadKind::profile;
    c.head.profile = SpeedProfile({0, 10, 15}, {30, 30, 0}, false);
    const EgoState ego{0, 30};
    Traffic t(c, ego);
    double min_gap = 1e9, min_a = 0;
    for (int k = 0; k < 600; ++k) {
      t.step(0.1, ego);
      const auto& vs = t.vehicles();
      for (std::size_t i = 1; i < vs.size(); ++i) {
        min_gap = std::min(min_gap, vs[i - 1].s - vs[i - 1].length - vs[i].s);
        min_a = std::min(min_a, vs[i].a);
      }
    }
    EXPECT_GT(min_gap, c.min_gap_m + 0.2) << int(model);
    EXPECT_GE(min_a, -c.emergency_decel_mps2 - 1e-9) << int(model);
    for (const auto& v : t.vehicles()) EXPECT_NEAR(v.v, 0.0, 1e-9);  // all stopped
  }
}

TEST(VmTraffic, TheFollowerBehindTheEgoSeesItBrake) {
  TrafficConfig c;
  c.vehicles_ahead = 0;
  c.vehicles_behind = 1;
  c.driver_variation = 0;
  c.driver.model = FollowerModel::gunter_linear;
  {
    Traffic t(c, EgoState{100, 25});
    t.step(0.05, EgoState{100, 25, 0.0});
    EXPECT_NEAR(t.vehicles()[0].a, 0.0, 1e-9);  // at equilibrium behind a steady ego
  }
  {
    Traffic t(c, EgoState{100, 25});
    t.step(0.05, EgoState{100, 25, -7.0});  // the ego brakes hard
    // stop behind it: v^2 / (2 (gap - aim + ego's stopping distance)), aim = jam / 2 = 1 m
    const double gap = 2.0 + 1.5 * 25;
    EXPECT_NEAR(t.vehicles()[0].a, -25.0 * 25 / (2 * (gap - 1.0 + 25.0 * 25 / 14)), 1e-9);
  }
}

// ----------------------------------------------------------------------------- scripted

TEST(VmTraffic, ScriptedLeadDrivesItsProfileFromItsStartGap) {
  // The lead (pilot, not the head) brakes from 25 to 5 m/s at 5 m/s^2 from t = 10 s, and
  // starts 16 m + 2 s x 25 m/s = 66 m ahead of the ego.
  TrafficConfig c;
  c.vehicles_ahead = 3;
  c.vehicles_behind = 0;
  c.head.kind = HeadKind::profile;
  c.head.profile = SpeedProfile({0}, {25}, false);
  c.lead_script = SpeedProfile({0, 10, 14}, {25, 25, 5}, false);
  c.lead_gap_m = 16;
  c.lead_gap_s = 2;
  const EgoState ego{500, 25};
  Traffic tr(c, ego);
  ASSERT_NEAR(tr.leader_of_ego(ego)->gap_m, 66.0, 1e-9);
  const Vehicle lead0 = tr.vehicles()[2];
  EXPECT_TRUE(lead0.pilot);
  for (int k = 1; k <= 200; ++k) {
    tr.step(0.1, ego);
    const double t = 0.1 * k;
    const Vehicle& lead = tr.vehicles()[2];
    ASSERT_EQ(lead.id, lead0.id);
    ASSERT_NEAR(lead.v, c.lead_script.speed_at(t), 1e-9) << t;
    ASSERT_NEAR(lead.s, lead0.s + c.lead_script.distance_at(t), 1e-9) << t;
  }
  // The ego held still: the gap grew by the profile's distance.
  EXPECT_NEAR(tr.leader_of_ego(ego)->gap_m, 66.0 + c.lead_script.distance_at(20.0), 1e-9);
}

TEST(VmTraffic, ScriptedCutInAppearsAtItsGapAndHoldsItsSpeed) {
  TrafficConfig c;
  c.vehicles_ahead = 1;
  c.vehicles_behind = 0;
  c.head.kind = HeadKind::profile;
  c.head.profile = SpeedProfile({0}, {20}, false);
  c.lead_gap_m = 100;
  c.scripted_cut_ins = {{5.0, 12.0, -4.0}};
  EgoState ego{1000, 20};
  Traffic tr(c, ego);
  const int lead_id = tr.leader_of_ego(ego)->id;
  for (int k = 1; k <= 100; ++k) {
    ego.s += ego.v * 0.05;
    tr.step(0.05, ego);
    const auto l = tr.leader_of_ego(ego);
    ASSERT_TRUE(l);
    if (k < 100) {  // 5 s is the 100th step
      ASSERT_EQ(l->id, lead_id) << k;
    }
  }
  auto l = tr.leader_of_ego(ego);
  ASSERT_NE(l->id, lead_id);
  EXPECT_NEAR(l->gap_m, 12.0, 1e-9);
  EXPECT_NEAR(l->speed_mps, 16.0, 1e-9);
  ASSERT_EQ(tr.cut_ins().size(), 1u);
  EXPECT_NEAR(tr.cut_ins()[0].t, 5.0, 1e-9);
  EXPECT_NEAR(tr.cut_ins()[0].rear_gap_m, 12.0, 1e-9);
  for (int k = 0; k < 20; ++k) {
    ego.s += ego.v * 0.05;
    tr.step(0.05, ego);
  }
  l = tr.leader_of_ego(ego);
  EXPECT_NEAR(l->speed_mps, 16.0, 1e-9);      // scripted: it holds its speed
  EXPECT_NEAR(l->gap_m, 12.0 - 4.0, 1e-9);    // 1 s closing at 4 m/s
}

TEST(VmTraffic, ScriptedCutInThatDoesNotFitIsAnError) {
  TrafficConfig c;
  c.vehicles_ahead = 1;
  c.vehicles_behind = 0;
  c.head.kind = HeadKind::profile;
  c.head.profile = SpeedProfile({0}, {5}, false);
  c.lead_gap_m = 20;
  c.scripted_cut_ins = {{1.0, 15.0, 0.0}};
  const EgoState ego{1000, 0};
  Traffic tr(c, ego);
  std::string what = "(no error)";
  try {
    for (int k = 0; k < 30; ++k) tr.step(0.05, ego);
  } catch (const std::runtime_error& e) {
    what = e.what();
  }
  EXPECT_EQ(what, "scripted cut-in at 1 s: a vehicle 15 m ahead of the ego does not fit before its leader 25 m ahead (needs 8 m in front)");
  c.scripted_cut_ins = {{1.0, 0.1, 0.0}};
  EXPECT_EQ(error_of([&] { Traffic bad(c, ego); }),
            "traffic.scripted_cut_ins[0].gap_m: expected >= traffic.min_gap_m 0.5, got 0.1");
}
