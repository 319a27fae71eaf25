#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sail/bench/report.hpp"
#include "synthetic.hpp"

namespace sail::bench {
namespace {

using nlohmann::json;

// A rise (3 s ramp, counted), a constrained fall and a run that ends with one open.
std::vector<Sample> three_event_series() {
  std::vector<Sample> s;
  for (int k = 0; k < 400; ++k) {
    double v_gr = 20.0, v = 20.0;
    if (k >= 50 && k < 150) v_gr = 24.4704, v = std::min(20.0 + 4.4704 * (k - 50) / 30.0, 24.4704);
    if (k >= 150 && k < 300) v_gr = 22.2352, v = std::max(24.4704 - 2.2352 * (k - 150) / 15.0, 22.2352);
    if (k >= 300) v_gr = 26.8224, v = 22.2352;
    Sample x = test::active_sample(k, v, v_gr);
    x.pilot_v = v + ((k % 20) < 10 ? 1.0 : -1.0);
    x.lead_gap_m = 40.0 + (k % 7);
    x.lead_speed_mps = v;
    x.time_gap_s = x.lead_gap_m / v;
    x.cbf_active = k == 160;
    s.push_back(x);
  }
  return s;
}

RunInfo run_info(double wall_s) {
  RunInfo r;
  r.scenario = "synthetic";
  r.seed = 42;
  r.mode = "lockstep";
  r.simulated_s = 39.9;
  r.wall_s = wall_s;
  return r;
}

TEST(BenchReportJson, EventStartsAndTheirFigures) {
  // The three-event series' rise (5.0 s -> 7.7 s) with a gantry whose threshold it crossed
  // at 4.45 s (mm 69.9555, half way between samples 44 and 45); no posting: its default limit.
  AnalysisConfig cfg;
  cfg.gantry_mile_markers = {{60, 69.8055}};
  const json j = make_report_json(run_info(0.01), analyse(three_event_series(), cfg));
  EXPECT_EQ(j["events"][0]["t_gantry_s"], 4.45);
  EXPECT_EQ(j["events"][0]["t_feed_s"], nullptr);
  EXPECT_EQ(j["events"][0]["trigger"], "gantry");
  EXPECT_EQ(j["events"][0]["duration_from_gantry_s"], 3.25);
  EXPECT_EQ(j["events"][0]["duration_from_feed_s"], nullptr);
  EXPECT_EQ(j["rise_from_gantry"], json::parse(R"({"count": 1, "min_s": 3.25, "max_s": 3.25, "mean_s": 3.25,
      "lag_min_s": 0.55, "lag_max_s": 0.55, "lag_mean_s": 0.55})"));
}

TEST(BenchReportJson, HasExactlyTheIssuesKeys) {
  const json j = make_report_json(run_info(0.01), analyse(three_event_series()));
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"compliance", "events", "fall", "fall_from_feed", "fall_from_gantry", "mode",
                                            "rise", "rise_from_feed", "rise_from_gantry", "safety", "scenario", "seed",
                                            "settle_tolerance_mps", "simulated_s", "variability", "wall_s"}));
  EXPECT_EQ(j["settle_tolerance_mps"], 0.5);
  // No gantry table and no postings here: the two other starts are unknown.
  EXPECT_EQ(j["rise_from_gantry"], json::parse(R"({"count": 0, "min_s": null, "max_s": null, "mean_s": null,
      "lag_min_s": null, "lag_max_s": null, "lag_mean_s": null})"));
  EXPECT_EQ(j["scenario"], "synthetic");
  EXPECT_EQ(j["seed"], 42);
  EXPECT_EQ(j["mode"], "lockstep");
  EXPECT_EQ(j["simulated_s"], 39.9);
  EXPECT_EQ(j["wall_s"], 0.01);
  EXPECT_EQ(j["rise"], json::parse(R"({"count": 1, "min_s": 2.7, "max_s": 2.7, "mean_s": 2.7})"));
  EXPECT_EQ(j["fall"], json::parse(R"({"count": 0, "min_s": null, "max_s": null, "mean_s": null})"));
  ASSERT_EQ(j["events"].size(), 3u);
  EXPECT_EQ(j["events"][0], json::parse(R"({"kind": "rise", "t_s": 5.0, "from_mps": 20.0, "to_mps": 24.4704,
      "duration_s": 2.7, "constrained": false, "complete": true, "end": "reached", "gantry": 60,
      "reached_before_gantry": null, "t_gantry_s": null, "t_feed_s": null, "trigger": null,
      "duration_from_gantry_s": null, "duration_from_feed_s": null})"));
  EXPECT_EQ(j["events"][1]["kind"], "fall");
  EXPECT_EQ(j["events"][1]["constrained"], true);
  EXPECT_EQ(j["events"][1]["duration_s"], 1.2);  // v within 0.5 after 12 of 15 ramp samples
  EXPECT_EQ(j["events"][2]["end"], "run_ended");
  EXPECT_EQ(j["events"][2]["duration_s"], nullptr);
  ASSERT_EQ(j["variability"].size(), 3u);
  std::vector<std::string> row_keys;
  for (const auto& [k, v] : j["variability"][0].items()) row_keys.push_back(k);
  EXPECT_EQ(row_keys, (std::vector<std::string>{"ego_mean_mps", "ego_std_mps", "pilot_mean_mps", "pilot_std_mps",
                                                "reduction_pct", "samples", "segment"}));
  // 40 m behind the lead at 24.4704 m/s where the CBF's gap is 2 x 24.4704 + 15 = 63.94 m,
  // on every engaged sample (400 x 0.1 s); no scripted hazard, so no "hazard" object.
  EXPECT_EQ(j["safety"], json::parse(R"({"collisions": 0, "min_gap_m": 40.0, "min_time_gap_s": 1.6346,
      "cbf_active_fraction": 0.0025, "cbf_violation_max_m": 23.9408, "cbf_violation_max_fraction": 0.374421,
      "cbf_violation_s": 40.0})"));
  // 399 unconstrained active samples (the CBF one excluded); off by more than 1 m/s: the
  // rise's first 24 samples after the step (until v >= 23.4704), the fall's first 9, the
  // open rise's 100. 40 / 24.4704 is the smallest time gap.
  EXPECT_EQ(j["compliance"], std::round((399.0 - 24 - 9 - 100) / 399.0 * 1e6) / 1e6);
}

// The tolerance is part of what a duration means: the report says which one it used.
TEST(BenchReportJson, RecordsTheSettleToleranceItMeasuredTo) {
  AnalysisConfig tight;
  tight.tolerance_mps = 0.25;
  const json j = make_report_json(run_info(0.01), analyse(three_event_series(), tight));
  EXPECT_EQ(j["settle_tolerance_mps"], 0.25);
  // The 3 s ramp of 4.4704 m/s comes within 0.25 m/s after 28.3 samples: the 29th, 2.9 s
  // (0.5 m/s: the 27th, 2.7 s).
  EXPECT_EQ(j["rise"], json::parse(R"({"count": 1, "min_s": 2.9, "max_s": 2.9, "mean_s": 2.9})"));
}

TEST(BenchReportJson, ANonPositiveOrNonFiniteToleranceIsRefused) {
  for (const double bad : {0.0, -0.5, std::nan(""), double(INFINITY)}) {
    AnalysisConfig cfg;
    cfg.tolerance_mps = bad;
    try {
      analyse(three_event_series(), cfg);
      ADD_FAILURE() << "tolerance " << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      char expected[128];
      std::snprintf(expected, sizeof expected, "analysis: tolerance_mps: must be a speed above 0 m/s, got %g", bad);
      EXPECT_STREQ(e.what(), expected);
    }
  }
}

TEST(BenchReportJson, FiguresAreRoundedAndNaNIsNull) {
  Analysis a;
  a.rise = DurationStats{2, 6.123456789, 7.00004999, 6.5617};
  a.safety.min_gap_m = 12.345678;
  a.safety.cbf_active_fraction = 1.0 / 3.0;
  a.variability.push_back(VariabilityRow{"mm 70.50-64.67", 10, 25.0, 2.5, 25.1, 2.0, 100.0 * (1 - 0.8 / 1.004) });
  const json j = make_report_json(run_info(1.23456789), a);
  EXPECT_EQ(j["rise"]["min_s"], 6.1235);
  EXPECT_EQ(j["rise"]["max_s"], 7.0);
  EXPECT_EQ(j["safety"]["min_gap_m"], 12.3457);
  EXPECT_EQ(j["safety"]["min_time_gap_s"], nullptr);
  EXPECT_EQ(j["safety"]["cbf_active_fraction"], 0.333333);
  EXPECT_EQ(j["variability"][0]["reduction_pct"], 20.32);
  EXPECT_EQ(j["wall_s"], 1.2346);
  EXPECT_EQ(j["compliance"], nullptr);
  EXPECT_EQ(report_json_text(j).find("6.1235"), report_json_text(j).find("\"min_s\": 6.1235") + 9);
}

TEST(BenchReportJson, SameInputGivesTheSameBytesButWallTime) {
  const std::vector<Sample> s = three_event_series();
  const std::string a = report_json_text(make_report_json(run_info(0.5), analyse(s)));
  const std::string b = report_json_text(make_report_json(run_info(0.5), analyse(three_event_series())));
  EXPECT_EQ(a, b);
  const std::string c = report_json_text(make_report_json(run_info(7.25), analyse(s)));
  ASSERT_NE(a, c);
  // Only the wall_s line differs.
  std::istringstream la(a), lc(c);
  std::string x, y;
  int differing = 0;
  while (std::getline(la, x) && std::getline(lc, y)) {
    if (x != y) {
      ++differing;
      EXPECT_EQ(x, "  \"wall_s\": 0.5");
      EXPECT_EQ(y, "  \"wall_s\": 7.25");
    }
  }
  EXPECT_EQ(differing, 1);
  EXPECT_EQ(a.back(), '\n');
  EXPECT_EQ(a.rfind("{\n  \"compliance\": ", 0), 0u);  // sorted keys, two-space indent
}

TEST(BenchReportJson, GantryTable) {
  const auto m = gantry_mile_markers({{.id = 41, .mile_marker = 53.19}, {.id = 74, .mile_marker = 70.33}});
  EXPECT_EQ(m.size(), 2u);
  EXPECT_EQ(m.at(74), 70.33);
}

TEST(BenchReportJson, FiguresLostNamesEveryNumberTheRebuildNoLongerHas) {
  const nlohmann::json old = nlohmann::json::parse(R"({"scenario": "x", "wall_s": 1.5, "compliance": 0.9,
    "safety": {"collisions": 0, "min_gap_m": 12.5, "hazard": {"t_s": 20, "avoidable": true}},
    "variability": [{"segment": "a", "pilot_mean_mps": 20.1}, {"segment": "b", "pilot_mean_mps": 19.0}],
    "events": [{"t_s": 3}]})");
  const nlohmann::json same = old;
  EXPECT_TRUE(figures_lost(old, same).empty());
  const nlohmann::json rebuilt = nlohmann::json::parse(R"({"scenario": "y", "wall_s": 2, "compliance": 0.8,
    "safety": {"collisions": null, "min_gap_m": null},
    "variability": [{"segment": "a", "pilot_mean_mps": null}, {"segment": "b", "pilot_mean_mps": 19.0}],
    "events": []})");
  // Changed numbers and strings are not lost; null, missing and emptied ones are.
  EXPECT_EQ(figures_lost(old, rebuilt), (std::vector<std::string>{"events", "safety.collisions", "safety.hazard.t_s",
                                                                  "safety.min_gap_m", "variability[0].pilot_mean_mps"}));
  // What the old report did not have is no loss.
  EXPECT_TRUE(figures_lost(rebuilt, old).empty());
}

}  // namespace
}  // namespace sail::bench
