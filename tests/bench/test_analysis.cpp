#include <gtest/gtest.h>

#include <cmath>

#include "sail/bench/analysis.hpp"
#include "sail/vehicle_model/dynamics.hpp"
#include "sail/vehicle_model/params.hpp"
#include "synthetic.hpp"

namespace sail::bench {
namespace {

using test::active_sample;

// First-order approach to the new v_gr after a step at sample `step_at`:
// v = to - (to - from) exp(-(t - t_step) / tau).
std::vector<Sample> first_order_step(double from, double to, int step_at, double tau, int n) {
  std::vector<Sample> out;
  for (int k = 0; k < n; ++k) {
    const double since = (k - step_at) / 10.0;
    const double v = k < step_at ? from : to - (to - from) * std::exp(-since / tau);
    out.push_back(active_sample(k, v, k < step_at ? from : to));
  }
  return out;
}

TEST(BenchEvents, FirstOrderRiseEndsAtTheFirstSampleWithinTolerance) {
  // 10 mph step; within 0.5 m/s after tau ln(4.4704 / 0.5) = 4.3816 s, so the first sample
  // inside is 4.4 s after the step at t = 5.0 s.
  const auto samples = first_order_step(20.0, 24.4704, 50, 2.0, 200);
  const std::vector<Event> ev = find_events(samples, AnalysisConfig{});
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, EventKind::rise);
  EXPECT_EQ(ev[0].t_s, 5.0);
  EXPECT_EQ(ev[0].from_mps, 20.0);
  EXPECT_EQ(ev[0].to_mps, 24.4704);
  EXPECT_EQ(ev[0].v_start_mps, 20.0);
  EXPECT_EQ(ev[0].end, EventEnd::reached);
  EXPECT_DOUBLE_EQ(ev[0].duration_s, 4.4);
  EXPECT_DOUBLE_EQ(ev[0].t_end_s, 9.4);
  EXPECT_NEAR(ev[0].duration_s, 2.0 * std::log(4.4704 / 0.5), 0.1);  // within one sample
  EXPECT_FALSE(ev[0].constrained);
  EXPECT_TRUE(ev[0].counted());
  EXPECT_EQ(ev[0].gantry, 60);
  EXPECT_FALSE(ev[0].reached_before_gantry.has_value());  // no gantry table

  const Analysis a = analyse(samples);
  EXPECT_EQ(a.rise.count, 1);
  EXPECT_DOUBLE_EQ(a.rise.min_s, 4.4);
  EXPECT_DOUBLE_EQ(a.rise.max_s, 4.4);
  EXPECT_DOUBLE_EQ(a.rise.mean_s, 4.4);
  EXPECT_EQ(a.fall.count, 0);
  EXPECT_TRUE(std::isnan(a.fall.mean_s));
}

TEST(BenchEvents, LinearFallAndTheToleranceIsConfigurable) {
  // Down 4.4704 m/s linearly over 3 s: inside 0.5 m/s once 3 (3.9704 / 4.4704) = 2.6645 s
  // have passed, so at the 2.7 s sample; with a 1 m/s tolerance at 2.3291 s, so 2.4 s.
  const auto samples = test::linear_step(30.0, 30.0 - 4.4704, 20, 3.0, 80);
  const Analysis a = analyse(samples);
  ASSERT_EQ(a.events.size(), 1u);
  EXPECT_EQ(a.events[0].kind, EventKind::fall);
  EXPECT_EQ(a.events[0].t_s, 2.0);
  EXPECT_DOUBLE_EQ(a.events[0].duration_s, 2.7);
  EXPECT_EQ(a.fall.count, 1);
  EXPECT_DOUBLE_EQ(a.fall.mean_s, 2.7);
  EXPECT_EQ(a.rise.count, 0);

  AnalysisConfig loose;
  loose.tolerance_mps = 1.0;
  EXPECT_DOUBLE_EQ(find_events(samples, loose)[0].duration_s, 2.4);
}

TEST(BenchEvents, StatsOverSeveralEvents) {
  // Rise 20 -> 24.4704 in 3 s (done at t = 6.7 s), fall back in 2 s (done at t = 13.8 s).
  std::vector<Sample> s = test::linear_step(20.0, 24.4704, 40, 3.0, 100);
  const auto down = test::linear_step(24.4704, 20.0, 20, 2.0, 100);
  for (std::size_t k = 0; k < down.size(); ++k) {
    Sample x = down[k];
    const int idx = static_cast<int>(s.size());
    x.t_s = idx / 10.0;
    x.mile_marker = 70.0 - idx * 0.001;
    s.push_back(x);
  }
  const Analysis a = analyse(s);
  ASSERT_EQ(a.events.size(), 2u);
  EXPECT_EQ(a.events[0].kind, EventKind::rise);
  EXPECT_DOUBLE_EQ(a.events[0].duration_s, 2.7);
  EXPECT_EQ(a.events[1].kind, EventKind::fall);
  EXPECT_EQ(a.events[1].t_s, 12.0);
  EXPECT_DOUBLE_EQ(a.events[1].duration_s, 1.8);
  EXPECT_EQ(a.rise.count, 1);
  EXPECT_EQ(a.fall.count, 1);
}

TEST(BenchEvents, AStepSupersededBeforeItCompletesIsListedButNotCounted) {
  // v_gr 20 -> 25 at t = 1 s, then 25 -> 22 at t = 2 s while the speed is still near 21;
  // the second is a fall (kind follows the v_gr change) and completes when v reaches 21.5.
  std::vector<Sample> s;
  for (int k = 0; k < 60; ++k) {
    const double v_gr = k < 10 ? 20.0 : (k < 20 ? 25.0 : 22.0);
    const double v = k < 10 ? 20.0 : std::min(20.0 + 0.1 * (k - 10), 22.0);
    s.push_back(active_sample(k, v, v_gr));
  }
  const Analysis a = analyse(s);
  ASSERT_EQ(a.events.size(), 2u);
  EXPECT_EQ(a.events[0].kind, EventKind::rise);
  EXPECT_EQ(a.events[0].end, EventEnd::superseded);
  EXPECT_EQ(a.events[0].t_end_s, 2.0);
  EXPECT_TRUE(std::isnan(a.events[0].duration_s));
  EXPECT_FALSE(a.events[0].counted());
  EXPECT_EQ(a.events[1].kind, EventKind::fall);
  EXPECT_EQ(a.events[1].from_mps, 25.0);
  EXPECT_EQ(a.events[1].to_mps, 22.0);
  EXPECT_DOUBLE_EQ(a.events[1].duration_s, 0.5);  // v = 21.5 at k = 25
  EXPECT_EQ(a.rise.count, 0);
  EXPECT_EQ(a.fall.count, 1);
}

TEST(BenchEvents, AChangeBackBeforeTheSpeedMovedIsAlreadyWithinAndNotCounted) {
  // 20 -> 25 at t = 1 s, back to 20 at t = 1.2 s while v is 20.2: nothing to time. Then
  // 20 -> 22.5 at t = 3 s with v reaching 22.1 one sample later: 0.1 s, counted.
  std::vector<Sample> s;
  for (int k = 0; k < 50; ++k) {
    const double v_gr = (k >= 10 && k < 12) ? 25.0 : (k < 30 ? 20.0 : 22.5);
    const double v = k < 10 ? 20.0 : (k < 30 ? 20.2 : (k == 30 ? 20.2 : 22.1));
    s.push_back(active_sample(k, v, v_gr));
  }
  AnalysisConfig cfg;
  cfg.gantry_mile_markers = {{60, 69.0}};
  const Analysis a = analyse(s, cfg);
  ASSERT_EQ(a.events.size(), 3u);
  EXPECT_EQ(a.events[0].end, EventEnd::superseded);
  EXPECT_EQ(a.events[0].reached_before_gantry, std::optional<bool>(false));
  EXPECT_EQ(a.events[1].kind, EventKind::fall);
  EXPECT_EQ(a.events[1].end, EventEnd::already_within);
  EXPECT_EQ(a.events[1].t_end_s, 1.2);
  EXPECT_TRUE(std::isnan(a.events[1].duration_s));
  EXPECT_FALSE(a.events[1].complete());
  EXPECT_EQ(a.events[1].reached_before_gantry, std::optional<bool>(true));
  EXPECT_EQ(a.events[2].end, EventEnd::reached);
  EXPECT_NEAR(a.events[2].duration_s, 0.1, 1e-12);  // 3.1 - 3.0
  EXPECT_EQ(a.fall.count, 0);
  EXPECT_EQ(a.rise.count, 1);
}

TEST(BenchEvents, CbfOrDriverDuringAnEventMakesItConstrainedAndExcluded) {
  auto cbf = test::linear_step(20.0, 24.4704, 10, 3.0, 60);
  cbf[25].cbf_active = true;
  cbf[25].mode = ControlMode::cbf;
  const Analysis a = analyse(cbf);
  ASSERT_EQ(a.events.size(), 1u);
  EXPECT_TRUE(a.events[0].constrained);
  EXPECT_TRUE(a.events[0].complete());
  EXPECT_DOUBLE_EQ(a.events[0].duration_s, 2.7);
  EXPECT_EQ(a.rise.count, 0);
  EXPECT_TRUE(std::isnan(a.rise.mean_s));

  auto driver = test::linear_step(20.0, 24.4704, 10, 3.0, 60);
  driver[37].driver_intervened = true;  // the sample that completes it (t = 3.7 s)
  EXPECT_TRUE(find_events(driver, {})[0].constrained);
  auto before = test::linear_step(20.0, 24.4704, 10, 3.0, 60);
  before[9].cbf_active = true;  // before the step: not part of the event
  before[38].cbf_active = true;  // after it completed
  EXPECT_FALSE(find_events(before, {})[0].constrained);
}

TEST(BenchEvents, DisengagingInterruptsAndReEngagingIsNotAnEvent) {
  auto s = test::linear_step(20.0, 24.4704, 10, 3.0, 80);
  for (int k = 20; k < 30; ++k) s[k].engaged = false;
  for (int k = 30; k < 80; ++k) s[k].v_gr = 29.0;  // posted while disengaged
  const Analysis a = analyse(s);
  ASSERT_EQ(a.events.size(), 1u);
  EXPECT_EQ(a.events[0].end, EventEnd::interrupted);
  EXPECT_EQ(a.events[0].t_end_s, 2.0);
  EXPECT_EQ(a.rise.count, 0);

  // Leaving the corridor likewise.
  auto out = test::linear_step(20.0, 24.4704, 10, 3.0, 80);
  out[15].in_corridor = false;
  EXPECT_EQ(find_events(out, {})[0].end, EventEnd::interrupted);
}

TEST(BenchEvents, SmallWobblesAreNoEventsAndTheRunEndCutsAnOpenOne) {
  std::vector<Sample> s;
  for (int k = 0; k < 30; ++k) s.push_back(active_sample(k, 20.0, k % 2 ? 20.05 : 20.0));
  EXPECT_TRUE(find_events(s, {}).empty());
  s.push_back(active_sample(30, 20.0, 30.0));
  const auto ev = find_events(s, {});
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].from_mps, 20.0);  // the reference stayed at the first v_gr
  EXPECT_EQ(ev[0].end, EventEnd::run_ended);
  EXPECT_TRUE(std::isnan(ev[0].t_end_s));
}

TEST(BenchEvents, ReachedBeforeTheGantryAheadOnly) {
  // Start at k = 50 (mm 69.950), reached at k = 94 (mm 69.906): westbound.
  const auto samples = first_order_step(20.0, 24.4704, 50, 2.0, 200);
  AnalysisConfig cfg;
  cfg.gantry_mile_markers = {{60, 69.90}};
  EXPECT_EQ(find_events(samples, cfg)[0].reached_before_gantry, std::optional<bool>(true));
  cfg.gantry_mile_markers = {{60, 69.91}};  // passed under it at mm 69.91 before reaching
  EXPECT_EQ(find_events(samples, cfg)[0].reached_before_gantry, std::optional<bool>(false));
  cfg.gantry_mile_markers = {{60, 69.96}};  // already behind at the start: not applicable
  EXPECT_FALSE(find_events(samples, cfg)[0].reached_before_gantry.has_value());
  cfg.gantry_mile_markers = {{61, 69.90}};  // g_r not in the table
  EXPECT_FALSE(find_events(samples, cfg)[0].reached_before_gantry.has_value());

  auto cut = samples;
  cut.resize(80);  // never reached: a gantry ahead was not reached before
  cfg.gantry_mile_markers = {{60, 69.90}};
  EXPECT_EQ(find_events(cut, cfg)[0].reached_before_gantry, std::optional<bool>(false));
}

// A 50 -> 55 mph step ingested at t = 6.0 (sample 60), the speed reaching it linearly over
// 4 s; the ego moves west 0.001 mi per sample from mm 70, so gantry 60 at mm 69.7955 has its
// 0.15 mi threshold (mm 69.9455) half way between samples 54 and 55: crossed at t = 5.45.
constexpr double kMphMps = 1609.344 / 3600.0;
Analysis starts_case(std::vector<FeedPosting> postings, double gantry_mm = 69.7955) {
  const auto samples = test::linear_step(50 * kMphMps, 55 * kMphMps, 60, 4.0, 200);
  AnalysisConfig cfg;
  cfg.gantry_mile_markers = {{60, gantry_mm}};
  cfg.postings = std::move(postings);
  return analyse(samples, cfg);
}

TEST(BenchEventStarts, TheCrossingTriggersWhenThePostingWasAlreadyInTheFeed) {
  const Analysis a = starts_case({{60, 50, 0.0}, {61, 55, 1.0}, {60, 55, 2.0}});
  ASSERT_EQ(a.events.size(), 1u);
  const Event& e = a.events[0];
  ASSERT_TRUE(e.complete());
  EXPECT_DOUBLE_EQ(e.t_s, 6.0);
  EXPECT_NEAR(e.duration_s, 3.2, 1e-9);  // (to - v) <= 0.5 from 3.105 s: sample 3.2 s
  EXPECT_NEAR(e.t_gantry_s, 5.45, 1e-9);
  EXPECT_DOUBLE_EQ(e.t_feed_s, 2.0);
  EXPECT_EQ(e.trigger, EventTrigger::gantry);
  EXPECT_NEAR(e.duration_from_gantry_s, 3.75, 1e-9);
  EXPECT_TRUE(std::isnan(e.duration_from_feed_s));
  EXPECT_EQ(a.rise_from_gantry.duration.count, 1);
  EXPECT_NEAR(a.rise_from_gantry.duration.mean_s, 3.75, 1e-9);
  EXPECT_NEAR(a.rise_from_gantry.lag.mean_s, 0.55, 1e-9);
  EXPECT_EQ(a.rise_from_feed.duration.count, 0);
  EXPECT_TRUE(std::isnan(a.rise_from_feed.duration.mean_s));
  EXPECT_EQ(a.fall_from_gantry.duration.count, 0);
}

TEST(BenchEventStarts, TheFeedTriggersWhenItChangedAGantryAlreadyReached) {
  // 55 mph posted at 5.8 s, after the crossing; a repeat at 5.9 s changes nothing.
  const Analysis a = starts_case({{60, 50, 0.0}, {60, 55, 5.8}, {60, 55, 5.9}});
  const Event& e = a.events.at(0);
  EXPECT_DOUBLE_EQ(e.t_feed_s, 5.8);
  EXPECT_EQ(e.trigger, EventTrigger::feed);
  EXPECT_NEAR(e.duration_from_feed_s, e.t_end_s - 5.8, 1e-12);
  EXPECT_TRUE(std::isnan(e.duration_from_gantry_s));
  EXPECT_EQ(a.rise_from_feed.duration.count, 1);
  EXPECT_NEAR(a.rise_from_feed.lag.max_s, 0.2, 1e-9);
  EXPECT_EQ(a.rise_from_gantry.duration.count, 0);
  // Back to 55 after another speed: the feed changed at the last 55's run, not the first.
  EXPECT_DOUBLE_EQ(starts_case({{60, 55, 0.5}, {60, 50, 1.0}, {60, 55, 4.0}, {60, 55, 4.5}}).events.at(0).t_feed_s, 4.0);
  // A posting after the ingestion is not what was ingested: the gantry's value then was its
  // default, in the feed before the run, so the crossing decides.
  const Event later = starts_case({{60, 55, 6.5}}).events.at(0);
  EXPECT_TRUE(std::isnan(later.t_feed_s));
  EXPECT_EQ(later.trigger, EventTrigger::gantry);
}

TEST(BenchEventStarts, DefaultLimitsUnknownGantriesAndOtherSpeeds) {
  // No posting at all: the default limit was in the feed before the run; the crossing decides.
  Event e = starts_case({}).events.at(0);
  EXPECT_TRUE(std::isnan(e.t_feed_s));
  EXPECT_EQ(e.trigger, EventTrigger::gantry);
  // Only a posting of another speed: the new v_gr is not the feed's; neither start applies.
  e = starts_case({{60, 45, 1.0}}).events.at(0);
  EXPECT_EQ(e.trigger, EventTrigger::none);
  EXPECT_NEAR(e.t_gantry_s, 5.45, 1e-9);  // still said
  // Past the threshold at the first sample: no crossing in the run; the feed alone.
  e = starts_case({{60, 55, 2.0}}, 69.87).events.at(0);
  EXPECT_TRUE(std::isnan(e.t_gantry_s));
  EXPECT_EQ(e.trigger, EventTrigger::feed);
  // No gantry table: no crossing.
  const auto samples = test::linear_step(50 * kMphMps, 55 * kMphMps, 60, 4.0, 200);
  const Analysis none = analyse(samples, AnalysisConfig{});
  EXPECT_TRUE(std::isnan(none.events.at(0).t_gantry_s));
  EXPECT_EQ(none.events.at(0).trigger, EventTrigger::none);
  EXPECT_EQ(to_string(EventTrigger::gantry), "gantry");
  EXPECT_EQ(to_string(EventTrigger::feed), "feed");
  EXPECT_EQ(to_string(EventTrigger::none), "none");
}

// Six samples, two segments by hand:
// seg A mm 70.0-69.8: ego 20, 22, 24 (mean 22, std sqrt(8/3)), pilot 18, 22, 26 (mean 22,
//   std sqrt(32/3)): CV ratio 1/2, reduction 50%.
// seg B mm 69.75-69.5: ego 30, 30, 30 (std 0), pilot 28, 30, 32: reduction 100%.
std::vector<Sample> variability_series() {
  const double mm[] = {70.0, 69.9, 69.8, 69.7, 69.6, 69.5};
  const double ego[] = {20, 22, 24, 30, 30, 30};
  const double pilot[] = {18, 22, 26, 28, 30, 32};
  std::vector<Sample> s;
  for (int k = 0; k < 6; ++k) {
    Sample x = active_sample(k, ego[k], 30.0);
    x.mile_marker = mm[k];
    x.pilot_v = pilot[k];
    s.push_back(x);
  }
  Sample no_pilot = active_sample(6, 99.0, 30.0);  // skipped: no pilot speed
  no_pilot.mile_marker = 69.9;
  s.push_back(no_pilot);
  return s;
}

TEST(BenchVariability, HandComputedSegments) {
  const std::vector<Segment> segs = {{"A", 70.0, 69.8}, {"B", 69.75, 69.5}, {"C", 69.4, 69.0}};
  const auto rows = variability(variability_series(), segs);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].segment, "A");
  EXPECT_EQ(rows[0].samples, 3);
  EXPECT_DOUBLE_EQ(rows[0].ego_mean_mps, 22.0);
  EXPECT_DOUBLE_EQ(rows[0].ego_std_mps, std::sqrt(8.0 / 3.0));
  EXPECT_DOUBLE_EQ(rows[0].pilot_mean_mps, 22.0);
  EXPECT_DOUBLE_EQ(rows[0].pilot_std_mps, std::sqrt(32.0 / 3.0));
  EXPECT_DOUBLE_EQ(rows[0].reduction_pct, 50.0);
  EXPECT_EQ(rows[1].samples, 3);
  EXPECT_DOUBLE_EQ(rows[1].ego_std_mps, 0.0);
  EXPECT_DOUBLE_EQ(rows[1].reduction_pct, 100.0);
  EXPECT_EQ(rows[2].samples, 0);
  EXPECT_TRUE(std::isnan(rows[2].ego_mean_mps));
  EXPECT_TRUE(std::isnan(rows[2].reduction_pct));
}

TEST(BenchVariability, APilotAtConstantSpeedHasNothingToReduce) {
  std::vector<Sample> s;
  for (int k = 0; k < 10; ++k) {
    Sample x = active_sample(k, 26.0 + 0.1 * (k % 2), 26.0);
    x.pilot_v = 29.0576 + (k == 3 ? 4e-15 : 0.0);  // rounding noise only
    s.push_back(x);
  }
  const auto rows = variability(s, {{"all", 71.0, 69.0}});
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].samples, 10);
  EXPECT_GT(rows[0].pilot_std_mps, 0.0);
  EXPECT_NEAR(rows[0].ego_std_mps, 0.05, 1e-12);
  EXPECT_TRUE(std::isnan(rows[0].reduction_pct));
}

TEST(BenchVariability, DefaultSegmentsAreThirdsInTravelDirection) {
  const auto segs = default_segments(variability_series());
  ASSERT_EQ(segs.size(), 3u);
  EXPECT_EQ(segs[0].name, "mm 70.00-69.83");
  EXPECT_EQ(segs[1].name, "mm 69.83-69.67");
  EXPECT_EQ(segs[2].name, "mm 69.67-69.50");
  EXPECT_DOUBLE_EQ(segs[0].from_mm, 70.0);
  EXPECT_EQ(segs[2].to_mm, 69.5);
  const auto rows = variability(variability_series(), segs);
  EXPECT_EQ(rows[0].samples + rows[1].samples + rows[2].samples, 6);

  std::vector<Sample> east = variability_series();
  for (Sample& x : east) x.mile_marker = 140.0 - x.mile_marker;  // 70.0 .. 70.5, eastbound
  EXPECT_EQ(default_segments(east)[0].name, "mm 70.00-70.17");
  EXPECT_TRUE(default_segments({}).empty());
}

TEST(BenchSafety, MinGapsCollisionEdgesAndCbfFraction) {
  std::vector<Sample> s;
  const double gap[] = {30, 20, 25, NAN, 40};
  const bool hit[] = {false, true, true, false, true};
  const bool engaged[] = {true, true, true, true, false};
  const bool cbf[] = {false, true, false, false, true};
  for (int k = 0; k < 5; ++k) {
    Sample x = active_sample(k, 25.0, 25.0);
    x.lead_gap_m = gap[k];
    x.time_gap_s = gap[k] / 25.0;
    x.collision = hit[k];
    x.engaged = engaged[k];
    x.cbf_active = cbf[k];
    s.push_back(x);
  }
  const Safety sf = safety(s);
  EXPECT_EQ(sf.collisions, 2);
  EXPECT_EQ(sf.min_gap_m, 20.0);
  EXPECT_DOUBLE_EQ(sf.min_time_gap_s, 0.8);
  EXPECT_DOUBLE_EQ(sf.cbf_active_fraction, 0.25);

  const Safety none = safety({active_sample(0, 25.0, 25.0)});
  EXPECT_EQ(none.collisions, 0);
  EXPECT_TRUE(std::isnan(none.min_gap_m));
  EXPECT_TRUE(std::isnan(none.min_time_gap_s));
  EXPECT_EQ(none.cbf_active_fraction, 0.0);
}

TEST(BenchSafety, CbfGapViolationDepthFractionAndDuration) {
  // v = 10 m/s: the CBF's gap is 2 x 10 + 15 = 35 m. Gaps 40, 30, 25, 36 and 20 m at 10 Hz,
  // the last sample not engaged (the driver's, not the CBF's).
  std::vector<Sample> s;
  const double gap[] = {40, 30, 25, 36, 20};
  for (int k = 0; k < 5; ++k) {
    Sample x = active_sample(k, 10.0, 10.0);
    x.lead_gap_m = gap[k];
    x.engaged = k < 4;
    s.push_back(x);
  }
  const Safety sf = safety(s);
  EXPECT_DOUBLE_EQ(sf.cbf_violation_max_m, 10.0);
  EXPECT_DOUBLE_EQ(sf.cbf_violation_max_fraction, 10.0 / 35.0);
  EXPECT_NEAR(sf.cbf_violation_s, 0.2, 1e-12);
  EXPECT_EQ(sf.hazards, 0);
  EXPECT_TRUE(sf.avoidable());
  // Standing still inside s_min counts in the depth but not in the time.
  std::vector<Sample> stopped = s;
  for (auto& x : stopped) x.v = 0.0, x.lead_gap_m = 10.0;
  const Safety st = safety(stopped);
  EXPECT_DOUBLE_EQ(st.cbf_violation_max_m, 5.0);
  EXPECT_EQ(st.cbf_violation_s, 0.0);
  // Another firmware's t_min and s_min move the gap: 1 s x 10 + 5 = 15 m is never violated.
  AnalysisConfig cfg;
  cfg.cbf_t_min_s = 1.0;
  cfg.cbf_s_min_m = 5.0;
  const Safety other = safety(s, cfg);
  EXPECT_EQ(other.cbf_violation_max_m, 0.0);
  EXPECT_EQ(other.cbf_violation_s, 0.0);
}

TEST(BenchSafety, AvoidanceManoeuvreKinematics) {
  // A lead holding its speed, closing at 5 m/s: the gap shrinks by 5 x 1 s of lag and
  // 5^2 / (2 x 3.5) while braking.
  AvoidanceCase c;
  c.gap_m = 20;
  c.v_mps = 25;
  c.lead_v_mps = 20;
  c.lag_s = 1.0;
  EXPECT_NEAR(avoidance_min_gap_m(c), 20 - 5 - 25.0 / 7.0, 0.02);
  // Equal speeds, the lead stopping at 8 m/s^2 from 20 m/s 10 m ahead: it stops in 25 m,
  // the ego in 20 + 400 / 7 m: no braking at 3.5 m/s^2 avoids it.
  c = {};
  c.gap_m = 10;
  c.v_mps = 20;
  c.lead_v_mps = 20;
  c.lead_decel_mps2 = -8;
  c.lag_s = 1.0;
  EXPECT_NEAR(avoidance_min_gap_m(c), 10 + 25 - 20 - 400.0 / 7.0, 0.05);
  // The lead stopping at 3.5 m/s^2 too: the ego loses only its lag's 20 m.
  c.gap_m = 30;
  c.lead_decel_mps2 = -3.5;
  EXPECT_NEAR(avoidance_min_gap_m(c), 10.0, 0.05);
  // Down to 15 m/s instead of a stop: closing ends once the ego is down to 15 m/s.
  c.lead_to_speed_mps = 15;
  c.lead_decel_mps2 = -5;
  // lead: 1 s to 15 m/s (17.5 m), then 15 m/s; ego: 20 m/s for 1 s, then 5/3.5 s down to 15.
  const double t_end = 1.0 + 5.0 / 3.5;
  const double ego = 20.0 + (20.0 * 20.0 - 15.0 * 15.0) / 7.0;
  const double lead = 17.5 + 15.0 * (t_end - 1.0);
  EXPECT_NEAR(avoidance_min_gap_m(c), 30 + lead - ego, 0.05);
}

TEST(BenchSafety, HazardsAreJudgedFromTheStateAtTheirTime) {
  // 25 m/s behind a lead at 25 m/s, 30 m ahead; it brakes at -8 m/s^2 to a stop at 1 s.
  std::vector<Sample> s;
  for (int k = 0; k < 30; ++k) {
    Sample x = active_sample(k, 25.0, 25.0);
    x.lead_gap_m = 30;
    x.lead_speed_mps = 25;
    s.push_back(x);
  }
  AnalysisConfig cfg;
  cfg.hazards = {{Hazard::Kind::lead_brake, 1.0, -8.0, 0.0}};
  cfg.avoid_lag_s = 0.5;
  Safety sf = safety(s, cfg);
  EXPECT_EQ(sf.hazards, 1);
  EXPECT_DOUBLE_EQ(sf.hazard_t_s, 1.0);
  EXPECT_DOUBLE_EQ(sf.hazard_gap_m, 30.0);
  // lead stops in 625 / 16 = 39.06 m, the ego in 12.5 + 625 / 7 = 101.8 m
  EXPECT_NEAR(sf.avoid_min_gap_m, 30 + 625.0 / 16 - 12.5 - 625.0 / 7, 0.05);
  EXPECT_FALSE(sf.avoidable());
  // The same at -3.5 m/s^2 is avoidable: the ego loses its lag's 12.5 m of 30.
  cfg.hazards[0].lead_decel_mps2 = -3.5;
  sf = safety(s, cfg);
  EXPECT_NEAR(sf.avoid_min_gap_m, 17.5, 0.05);
  EXPECT_TRUE(sf.avoidable());
  // A cut-in holds its speed: the sample at its time gives the gap and the closing speed.
  s[20].lead_gap_m = 5;
  s[20].lead_speed_mps = 20;
  cfg.hazards = {{Hazard::Kind::cut_in, 2.0, 0.0, 0.0}};
  sf = safety(s, cfg);
  EXPECT_DOUBLE_EQ(sf.hazard_gap_m, 5.0);
  EXPECT_NEAR(sf.avoid_min_gap_m, 5 - 5 * 0.5 - 25.0 / 7.0, 0.02);
  EXPECT_FALSE(sf.avoidable());
}

// The smallest gap when the fitted car (the shipped params), cruising at v, is commanded
// -3.5 m/s^2 from cmd_at_s on while the lead, gap_m ahead at v_l, stops at lead_decel.
double fitted_car_min_gap_m(double v, double v_l, double gap_m, double lead_decel, double cmd_at_s) {
  const vehicle_model::VehicleParams p = vehicle_model::default_params();
  auto st = vehicle_model::make_state<double>(p, v, 0.0, 0.0, 0.0, true);
  const double dt = 1e-3;
  double xl = gap_m, vl = v_l, min_gap = gap_m;
  for (int k = 0; k < 60000 && st.v > 0.0; ++k) {
    vehicle_model::DynamicsInput<double> in;
    in.net_command = true;
    in.accel_cmd = k * dt + 1e-9 >= cmd_at_s ? -3.5 : 0.0;
    vehicle_model::advance(st, in, p, dt);
    const double next = std::max(vl + lead_decel * dt, 0.0);
    xl += 0.5 * (vl + next) * dt;
    vl = next;
    min_gap = std::min(min_gap, xl - st.s);
  }
  return min_gap;
}

TEST(BenchSafety, TheReferenceIsStricterThanTheFittedCarItself) {
  // Safety sweep job 140 at its hazard (before the firmware's reserve): the ego at 30.07 m/s,
  // 75.89 m behind a lead at 30 m/s that stops at -6.5 m/s^2. The reference brakes at a
  // flat -3.5 after the car's dead time; the fitted car, commanded the same from the onset,
  // keeps about 2.3 m less (its powertrain decays over 0.78 s while the brakes bite), and
  // from the firmware's first possible frame (0.133 s, the second radar update) it hits.
  const vehicle_model::VehicleParams p = vehicle_model::default_params();
  AvoidanceCase c;
  c.gap_m = 75.887;
  c.v_mps = 30.0697;
  c.lead_v_mps = 30.0;
  c.lead_decel_mps2 = -6.5;
  c.lag_s = p.actuator_dead_time_s + p.brake_activation_delay_s + p.brake_tau_s;
  const double reference = avoidance_min_gap_m(c);
  EXPECT_NEAR(reference, 5.45, 0.05);
  const double at_onset = fitted_car_min_gap_m(30.0697, 30.0, 75.887, -6.5, 0.0);
  EXPECT_GT(at_onset, 2.8);
  EXPECT_LT(at_onset, 3.6);
  EXPECT_GT(reference - at_onset, 2.0);
  const double second_update = fitted_car_min_gap_m(30.0697, 30.0, 75.887, -6.5, 0.1);
  EXPECT_GT(second_update, 0.0);
  EXPECT_LT(second_update, 0.5);
  const double frame = fitted_car_min_gap_m(30.0697, 30.0, 75.887, -6.5, 0.1333);
  EXPECT_LT(frame, -0.4);
  EXPECT_GT(frame, -1.2);
}

TEST(BenchCompliance, CountsUnconstrainedActiveSamplesWithinOneMetrePerSecond) {
  std::vector<Sample> s = {active_sample(0, 25.5, 25.0), active_sample(1, 26.0, 25.0), active_sample(2, 26.01, 25.0),
                           active_sample(3, 23.0, 25.0)};
  Sample cbf = active_sample(4, 10.0, 25.0);
  cbf.cbf_active = true;
  Sample driver = active_sample(5, 10.0, 25.0);
  driver.driver_intervened = true;
  Sample off = active_sample(6, 10.0, 25.0);
  off.engaged = false;
  Sample outside = active_sample(7, 10.0, 25.0);
  outside.in_corridor = false;
  s.insert(s.end(), {cbf, driver, off, outside});
  EXPECT_DOUBLE_EQ(compliance(s, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(analyse(s).compliance, 0.5);
  EXPECT_TRUE(std::isnan(compliance({off}, 1.0)));
}

TEST(BenchEvents, Words) {
  EXPECT_EQ(to_string(EventKind::rise), "rise");
  EXPECT_EQ(to_string(EventKind::fall), "fall");
  EXPECT_EQ(to_string(EventEnd::reached), "reached");
  EXPECT_EQ(to_string(EventEnd::superseded), "superseded");
  EXPECT_EQ(to_string(EventEnd::interrupted), "interrupted");
  EXPECT_EQ(to_string(EventEnd::run_ended), "run_ended");
  EXPECT_EQ(to_string(EventEnd::already_within), "already_within");
}

}  // namespace
}  // namespace sail::bench
