// The emulated traffic operations centre: detector aggregation, the tapered
// speed-reduction rule, and the fixed schedule.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>

#include "sail/vehicle_model/traffic_ops.hpp"

using namespace sail::vehicle_model;

namespace {

constexpr double kMph = 0.44704;

using sail::test::error_of;

struct ConstantField final : SpeedField {
  double v;
  explicit ConstantField(double v_) : v(v_) {}
  double speed_mps(double, double) const override { return v; }
};

bool valid_mph(int mph) { return mph >= 30 && mph <= 70 && mph % 5 == 0; }

// The taper invariant: sorted by s, no gantry more than 10 above the next downstream,
// every limit a valid posting.
void expect_tapered(const std::vector<Site>& gantries, const std::vector<int>& mph) {
  std::vector<std::size_t> order(gantries.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return gantries[a].s < gantries[b].s; });
  for (std::size_t k = 0; k < order.size(); ++k) {
    ASSERT_TRUE(valid_mph(mph[order[k]])) << mph[order[k]];
    if (k + 1 < order.size()) { ASSERT_LE(mph[order[k]], mph[order[k + 1]] + 10) << "gantry " << gantries[order[k]].id; }
  }
}

}  // namespace

TEST(VmTrafficOpsRule, SlowZoneStepsDownUpstream) {
  TaperRule rule;
  rule.lookahead_m = 500;
  const std::vector<Site> gantries{{1, 0}, {2, 800}, {3, 1600}, {4, 2400}, {5, 3200}, {6, 4000}};
  const std::vector<Site> detectors{{10, 3300}, {11, 4100}};
  const std::vector<std::optional<double>> speeds{12.0 * kMph, 65 * kMph};
  EXPECT_EQ(taper_postings(rule, gantries, detectors, speeds), (std::vector<int>{70, 60, 50, 40, 30, 70}));
  // the slow zone moves downstream: so does the taper
  const std::vector<std::optional<double>> later{50 * kMph, 22 * kMph};
  EXPECT_EQ(taper_postings(rule, gantries, detectors, later), (std::vector<int>{70, 70, 60, 50, 40, 30}));
}

TEST(VmTrafficOpsRule, RoundsDownClampsAndLeavesFreeFlowAlone) {
  TaperRule rule;
  rule.lookahead_m = 100;
  const std::vector<Site> g{{1, 0}};
  const std::vector<Site> d{{1, 50}};
  auto one = [&](std::optional<double> mph) {
    std::vector<std::optional<double>> v{mph ? std::optional<double>(*mph * kMph) : std::nullopt};
    return taper_postings(rule, g, d, v)[0];
  };
  EXPECT_EQ(one(47.9), 45);
  EXPECT_EQ(one(45.0), 45);
  EXPECT_EQ(one(59.99), 55);
  EXPECT_EQ(one(60.0), 70);  // nothing wrong
  EXPECT_EQ(one(75.0), 70);
  EXPECT_EQ(one(31.0), 30);
  EXPECT_EQ(one(8.0), 30);
  EXPECT_EQ(one(0.0), 30);
  EXPECT_EQ(one(std::nullopt), 70);  // no data
  // detectors upstream of the gantry or beyond the lookahead do not count
  const std::vector<Site> far{{1, 150}};
  std::vector<std::optional<double>> slow{10 * kMph};
  EXPECT_EQ(taper_postings(rule, g, far, slow)[0], 70);
  const std::vector<Site> behind{{1, -10}};
  EXPECT_EQ(taper_postings(rule, g, behind, slow)[0], 70);
  // the slowest detector in range wins
  const std::vector<Site> two{{1, 20}, {2, 90}};
  std::vector<std::optional<double>> sp{52 * kMph, 38 * kMph};
  EXPECT_EQ(taper_postings(rule, g, two, sp)[0], 35);
}

TEST(VmTrafficOpsRule, TaperInvariantOverRandomSpeedFields) {
  std::mt19937_64 r(42);
  auto u = [&](double lo, double hi) { return lo + (hi - lo) * (double(r() >> 11) * 0x1.0p-53); };
  for (int trial = 0; trial < 2000; ++trial) {
    TaperRule rule;
    rule.lookahead_m = u(0, 2500);
    std::vector<Site> g, d;
    const int ng = 1 + int(u(0, 40)), nd = int(u(0, 60));
    for (int i = 0; i < ng; ++i) g.push_back({i, u(0, 28000)});  // unsorted
    for (int i = 0; i < nd; ++i) d.push_back({100 + i, u(0, 28000)});
    std::vector<std::optional<double>> sp;
    for (int i = 0; i < nd; ++i) sp.push_back(u(0, 1) < 0.2 ? std::nullopt : std::optional<double>(u(0, 35)));
    const auto mph = taper_postings(rule, g, d, sp);
    ASSERT_EQ(mph.size(), g.size());
    expect_tapered(g, mph);
    // never above what the detectors downstream justify, and the largest such taper
    std::vector<int> raw(ng, 70);
    for (int i = 0; i < ng; ++i)
      for (int j = 0; j < nd; ++j) {
        const double ds = d[j].s - g[i].s;
        if (ds < 0 || ds > rule.lookahead_m || !sp[j]) continue;
        const double m = *sp[j] / kMph;
        if (m < 60) raw[i] = std::min(raw[i], std::clamp(int(std::floor(m / 5 + 1e-9)) * 5, 30, 70));
      }
    std::vector<int> order(ng);
    for (int i = 0; i < ng; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return g[a].s < g[b].s; });
    for (int k = ng - 1; k >= 0; --k) {
      const int i = order[k];
      const int cap = k + 1 < ng ? mph[order[k + 1]] + 10 : 70;
      ASSERT_EQ(mph[i], std::min(raw[i], cap));
    }
  }
}

TEST(VmTrafficOps, DetectorsAverageTheVehiclesCrossingThemEvery30s) {
  TrafficOpsConfig c;
  c.detectors = {{7, 1000}};
  TrafficOps ops(c);
  RecordingPostingSink sink;
  // vehicle i passes s = 1000 at tc[i] at speed 20 + i; 0.125 s steps are exact in binary,
  // so the crossing at 30 s is exactly on the window boundary
  const double tc[6] = {5, 15, 30, 35, 45, 55};
  std::vector<Vehicle> vs(6);
  for (int i = 0; i < 6; ++i) vs[i].id = i + 1;
  for (int k = 0; k <= 480; ++k) {  // to 60 s
    const double t = 0.125 * k;
    for (int i = 0; i < 6; ++i) {
      vs[i].v = 20.0 + i;
      vs[i].s = 1000 + vs[i].v * (t - tc[i]);
    }
    ops.step(t, vs, sink);
    if (k == 240) {  // t = 30: the window [0, 30) has closed
      const auto& r = ops.latest_readings()[0];
      EXPECT_EQ(r.detector_id, 7);
      EXPECT_DOUBLE_EQ(r.t_end, 30.0);
      EXPECT_EQ(r.count, 2);  // 5 and 15 s; the crossing at exactly 30 s opens the next window
      EXPECT_DOUBLE_EQ(*r.mean_speed_mps, 20.5);
      EXPECT_FALSE(r.from_background);
    }
  }
  const auto& r = ops.latest_readings()[0];  // [30, 60): 30, 35, 45, 55 s
  EXPECT_DOUBLE_EQ(r.t_end, 60.0);
  EXPECT_EQ(r.count, 4);
  EXPECT_DOUBLE_EQ(*r.mean_speed_mps, (22.0 + 23 + 24 + 25) / 4);
  EXPECT_TRUE(sink.postings.empty());  // no gantries
}

TEST(VmTrafficOps, CrossingSpeedIsInterpolated) {
  TrafficOpsConfig c;
  c.detectors = {{1, 100}};
  TrafficOps ops(c);
  RecordingPostingSink sink;
  Vehicle v;
  v.id = 3;
  v.s = 90;
  v.v = 10;
  ops.step(1.0, {&v, 1}, sink);
  v.s = 120;  // crosses at a third of the way: 10 + (20 - 10) / 3
  v.v = 20;
  ops.step(2.0, {&v, 1}, sink);
  ops.step(30.0, {&v, 1}, sink);
  EXPECT_EQ(ops.latest_readings()[0].count, 1);
  EXPECT_NEAR(*ops.latest_readings()[0].mean_speed_mps, 10 + 10.0 / 3, 1e-12);
  // a vehicle first seen already past the detector does not count
  Vehicle w;
  w.id = 4;
  w.s = 200;
  ops.step(31.0, {&w, 1}, sink);
  w.s = 250;
  ops.step(60.0, {&w, 1}, sink);
  EXPECT_EQ(ops.latest_readings()[0].count, 0);
  EXPECT_FALSE(ops.latest_readings()[0].mean_speed_mps);
}

TEST(VmTrafficOps, BackgroundFieldPostsAtTheMinuteBoundary) {
  TrafficOpsConfig c;
  c.detectors = {{1, 500}, {2, 3000}};
  c.gantries = {{41, 0}, {42, 800}, {43, 1600}, {44, 2400}};
  c.rule.lookahead_m = 700;
  const ConstantField slow(33 * kMph);
  TrafficOps ops(c, &slow);
  RecordingPostingSink sink;
  for (int k = 0; k <= 1300; ++k) ops.step(0.05 * k, {}, sink);  // to 65 s
  // gantry 41 sees detector 1 (500 m ahead) and 44 detector 2; 42 and 43 see none and
  // step down towards 44: 50, 40
  ASSERT_EQ(sink.postings.size(), 4u);
  EXPECT_EQ(sink.postings[0], (VslPosting{60.0, 41, 30}));
  EXPECT_EQ(sink.postings[1], (VslPosting{60.0, 42, 50}));
  EXPECT_EQ(sink.postings[2], (VslPosting{60.0, 43, 40}));
  EXPECT_EQ(sink.postings[3], (VslPosting{60.0, 44, 30}));
  EXPECT_TRUE(ops.latest_readings()[0].from_background);
  EXPECT_NEAR(*ops.latest_readings()[0].mean_speed_mps, 33 * kMph, 1e-12);
  EXPECT_EQ(ops.posted_mph(42), 50);
  EXPECT_THROW(ops.posted_mph(99), std::out_of_range);
}

TEST(VmTrafficOps, RuleModeOverRandomWaveFieldsAndSteps) {
  // Postings only at minute boundaries, only valid limits, only changes, and the whole
  // board tapered after every evaluation.
  for (std::uint64_t seed = 1; seed <= 25; ++seed) {
    std::mt19937_64 r(seed);
    auto u = [&](double lo, double hi) { return lo + (hi - lo) * (double(r() >> 11) * 0x1.0p-53); };
    WaveFieldConfig w;
    w.congested_speed_mps = u(3, 25);
    w.amplitude_mps = u(0, 12);
    w.period_s = u(40, 400);
    w.zone_begin_m = u(0, 15000);
    w.zone_end_m = w.zone_begin_m + u(0, 10000);
    const WaveField field(w);
    TrafficOpsConfig c;
    for (int i = 0; i < 50; ++i) c.detectors.push_back({i, 563.0 * i});  // every 0.35 mile
    for (int i = 0; i < 34; ++i) c.gantries.push_back({74 - i, 50 + 804.672 * i});  // every 0.5 mile
    TrafficOps ops(c, &field);
    RecordingPostingSink sink;
    std::map<int, int> board;
    for (const auto& g : c.gantries) board[g.id] = 70;
    double t = 0;
    std::size_t seen = 0;
    while (t < 1800) {
      t += u(0.01, 7.0);
      ops.step(t, {}, sink);
      for (; seen < sink.postings.size(); ++seen) {
        const auto& p = sink.postings[seen];
        ASSERT_EQ(std::fmod(p.t, 60.0), 0.0) << p.t;
        ASSERT_GT(p.t, 0.0);
        ASSERT_LE(p.t, t);
        ASSERT_TRUE(valid_mph(p.mph)) << p.mph;
        ASSERT_NE(board[p.gantry_id], p.mph) << "an unchanged limit was posted";
        board[p.gantry_id] = p.mph;
      }
      std::vector<int> mph;
      for (const auto& g : c.gantries) {
        mph.push_back(board[g.id]);
        ASSERT_EQ(ops.posted_mph(g.id), board[g.id]);
      }
      expect_tapered(c.gantries, mph);
    }
    EXPECT_FALSE(sink.postings.empty()) << "seed " << seed;
  }
}

TEST(VmTrafficOps, NoDataPostsNothing) {
  TrafficOpsConfig c;
  c.detectors = {{1, 100}};
  c.gantries = {{41, 0}};
  TrafficOps ops(c);
  RecordingPostingSink sink;
  for (int k = 0; k <= 100; ++k) ops.step(10.0 * k, {}, sink);
  EXPECT_TRUE(sink.postings.empty());
  EXPECT_EQ(ops.posted_mph(41), 70);
  EXPECT_FALSE(ops.latest_readings()[0].mean_speed_mps);
}

TEST(VmTrafficOps, RecoversToSeventyWhenTheJamClears) {
  struct Switching final : SpeedField {
    double speed_mps(double, double t) const override { return t < 120 ? 20 * kMph : 65 * kMph; }
  } field;
  TrafficOpsConfig c;
  c.detectors = {{1, 100}};
  c.gantries = {{41, 0}, {42, 1000}};
  c.rule.lookahead_m = 200;
  TrafficOps ops(c, &field);
  RecordingPostingSink sink;
  for (int k = 0; k <= 300; ++k) ops.step(k, {}, sink);
  ASSERT_EQ(sink.postings.size(), 2u);
  EXPECT_EQ(sink.postings[0], (VslPosting{60, 41, 30}));
  EXPECT_EQ(sink.postings[1], (VslPosting{180, 41, 70}));  // window [150, 180) is clear
}

TEST(VmTrafficOpsSchedule, PostsExactlyTheSchedule) {
  TrafficOpsConfig c;
  c.mode = TrafficOpsConfig::Mode::schedule;
  c.gantries = {{41, 0}, {42, 800}};
  c.schedule = {{90.5, 42, 45}, {10.0, 41, 55}, {90.5, 41, 40}, {0.0, 42, 70}, {300.25, 41, 70}};
  TrafficOps ops(c);
  RecordingPostingSink sink;
  ops.step(0.0, {}, sink);
  ASSERT_EQ(sink.postings.size(), 1u);
  EXPECT_EQ(sink.postings[0], (VslPosting{0.0, 42, 70}));
  for (double t = 0.3; t < 400; t += 0.3) ops.step(t, {}, sink);
  const std::vector<VslPosting> expected{{0.0, 42, 70}, {10.0, 41, 55}, {90.5, 42, 45}, {90.5, 41, 40}, {300.25, 41, 70}};
  EXPECT_EQ(sink.postings, expected);  // times exact, equal times in the given order
  EXPECT_EQ(ops.posted_mph(42), 45);
  EXPECT_EQ(ops.posted_mph(41), 70);

  // one big step posts everything due, in order
  TrafficOps once(c);
  RecordingPostingSink all;
  once.step(1000.0, {}, all);
  EXPECT_EQ(all.postings, expected);
}

TEST(VmTrafficOpsSchedule, BadEntriesNameTheKey) {
  TrafficOpsConfig c;
  c.mode = TrafficOpsConfig::Mode::schedule;
  c.gantries = {{41, 0}};
  c.schedule = {{0, 41, 70}, {60, 41, 42}};
  EXPECT_EQ(error_of([&] { TrafficOps o(c); }), "vsl.schedule[1].mph: expected a multiple of 5 in 30..70, got 42");
  c.schedule = {{0, 99, 50}};
  EXPECT_EQ(error_of([&] { TrafficOps o(c); }), "vsl.schedule[0].gantry_id: expected one of the route's gantries, got 99");
  c.schedule = {{-1, 41, 50}};
  EXPECT_EQ(error_of([&] { TrafficOps o(c); }), "vsl.schedule[0].t: expected a time >= 0 s, got -1");
  c.schedule = {{0, 41, 25}};
  EXPECT_NE(error_of([&] { TrafficOps o(c); }).find("vsl.schedule[0].mph"), std::string::npos);
}

TEST(VmTrafficOps, BadConfigNamesTheKey) {
  TrafficOpsConfig c;
  c.rule.posting_interval_s = 45;
  EXPECT_EQ(error_of([&] { TrafficOps o(c); }),
            "vsl.rule.posting_interval_s: expected a whole multiple of aggregation_s 30, got 45");
  c = {};
  c.rule.max_upstream_step_mph = 7;
  EXPECT_NE(error_of([&] { TrafficOps o(c); }).find("vsl.rule.max_upstream_step_mph"), std::string::npos);
  c = {};
  c.gantries = {{41, 0}, {41, 10}};
  EXPECT_EQ(error_of([&] { TrafficOps o(c); }), "vsl.gantries[1].id: expected a unique id, got a second 41");
  c = {};
  c.detectors = {{1, std::nan("")}};
  EXPECT_NE(error_of([&] { TrafficOps o(c); }).find("vsl.detectors[0].s"), std::string::npos);
  TrafficOps ok(TrafficOpsConfig{});
  RecordingPostingSink sink;
  ok.step(5, {}, sink);
  EXPECT_NE(error_of([&] { ok.step(4, {}, sink); }).find("expected a time >= the previous 5 s, got 4"), std::string::npos);
}

TEST(VmTrafficOps, MeasuresTheSimulatedLane) {
  // End to end with the traffic lane: a 12 m/s jam at the detector is posted as 25 ->
  // clamped 30 on the gantry just upstream.
  TrafficConfig tc;
  tc.vehicles_ahead = 15;
  tc.vehicles_behind = 5;
  tc.head.waves.amplitude_mps = 0;
  tc.head.waves.congested_speed_mps = tc.head.waves.free_speed_mps = 12;
  EgoState ego{0, 12};
  Traffic traffic(tc, ego);
  TrafficOpsConfig c;
  c.detectors = {{1, 400}};
  c.gantries = {{41, 0}};
  TrafficOps ops(c, traffic.field());
  RecordingPostingSink sink;
  for (int k = 0; k <= 700; ++k) {
    std::vector<Vehicle> all = traffic.vehicles();
    Vehicle e;
    e.id = kEgoVehicleId;
    e.s = ego.s;
    e.v = ego.v;
    all.push_back(e);
    ops.step(traffic.time(), all, sink);
    traffic.step(0.1, ego);
    ego.s += ego.v * 0.1;
  }
  const auto& r = ops.latest_readings()[0];
  EXPECT_GT(r.count, 0);
  EXPECT_FALSE(r.from_background);
  EXPECT_NEAR(*r.mean_speed_mps, 12.0, 0.05);
  ASSERT_EQ(sink.postings.size(), 1u);
  EXPECT_EQ(sink.postings[0], (VslPosting{60, 41, 30}));
}
