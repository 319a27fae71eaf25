#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>
#include <nlohmann/json.hpp>

#include "sail/bench/bands.hpp"

namespace sail::bench {
namespace {

using nlohmann::json;

json event(const std::string& kind, double t, double from, double to, json duration, bool constrained = false,
           json reached_before_gantry = nullptr) {
  return json{{"kind", kind},
              {"t_s", t},
              {"from_mps", from},
              {"to_mps", to},
              {"duration_s", duration},
              {"constrained", constrained},
              {"complete", !duration.is_null()},
              {"end", duration.is_null() ? "superseded" : "reached"},
              {"gantry", 60},
              {"reached_before_gantry", reached_before_gantry}};
}

// A report shaped like make_report_json's, in the paper's figures.
json paper_like_report() {
  json events = json::array();
  const double rises[] = {3.97, 5.0, 6.0, 6.2, 11.5};
  for (int i = 0; i < 5; ++i) events.push_back(event("rise", 100.0 * i, 20.0, 24.4704, rises[i]));
  const double falls[] = {5.21, 6.5, 7.0, 8.08};
  for (int i = 0; i < 4; ++i) events.push_back(event("fall", 50.0 + 100.0 * i, 24.4704, 20.0, falls[i]));
  events.push_back(event("rise", 900, 20.0, 29.0, 30.0, true));  // constrained: ignored
  events.push_back(event("fall", 950, 29.0, 20.0, nullptr));      // incomplete: ignored
  return json{{"scenario", "i24_morning"},
              {"seed", 2020},
              {"mode", "lockstep"},
              {"simulated_s", 1500.0},
              {"wall_s", 0.1},
              {"events", events},
              {"rise", {{"count", 5}, {"min_s", 3.97}, {"max_s", 11.5}, {"mean_s", 6.534}}},
              {"fall", {{"count", 4}, {"min_s", 5.21}, {"max_s", 8.08}, {"mean_s", 6.6975}}},
              {"variability", json::array({json{{"segment", "mm 70.50-64.67"}, {"reduction_pct", 12.5}},
                                           json{{"segment", "mm 64.67-58.83"}, {"reduction_pct", 20.0}},
                                           json{{"segment", "mm 58.83-53.00"}, {"reduction_pct", 25.0}}})},
              {"safety", {{"collisions", 0}, {"min_gap_m", 18.2}, {"min_time_gap_s", 1.31}, {"cbf_active_fraction", 0.2}}},
              {"compliance", 0.8}};
}

json bands_file(const std::string& name) {
  std::ifstream in(std::string(SAIL_SOURCE_DIR) + "/bench/" + name);
  return json::parse(in);
}
json repo_bands() { return bands_file("bands.json"); }

// The repo's bands with i24_morning's rise and fall in the paper's bands (what
// bands_paper_deployment.json gates the rises on; the paper's falls too), so the
// machinery is tested on the paper's own figures.
json paper_bands() {
  json b = repo_bands();
  b["scenarios"]["i24_morning"]["rise"] = bands_file("bands_paper_deployment.json")["scenarios"]["i24_morning"]["rise"];
  b["scenarios"]["i24_morning"]["fall"] =
      json::parse(R"({"count_min": 4, "duration_s": [4.0, 9.5], "mean_s": {"target": 6.79, "tolerance_pct": 30}})");
  return b;
}

std::vector<std::string> messages(const std::vector<BandFailure>& fs) {
  std::vector<std::string> out;
  for (const auto& f : fs) out.push_back(f.message);
  return out;
}

TEST(BenchBands, PaperFiguresPassTheRepoBands) {
  EXPECT_EQ(messages(check_bands(paper_bands(), "i24_morning", paper_like_report())), std::vector<std::string>{});
}

TEST(BenchBands, EachFigureOutsideItsBandIsNamedWithValueAndBand) {
  json r = paper_like_report();
  r["rise"]["count"] = 3;
  r["events"][4]["duration_s"] = 12.6;
  r["events"][5]["duration_s"] = 3.9;
  r["fall"]["mean_s"] = 8.9;
  r["variability"][1]["reduction_pct"] = -4.25;
  r["variability"][2]["reduction_pct"] = nullptr;
  r["safety"]["collisions"] = 1;
  r["safety"]["min_time_gap_s"] = 0.95;
  const auto fs = check_bands(paper_bands(), "i24_morning", r);
  EXPECT_EQ(messages(fs), (std::vector<std::string>{
                              "i24_morning: rise.count = 3, band >= 5",
                              "i24_morning: rise at t_s 400 (20 -> 24.4704 m/s): duration_s = 12.6, band [3, 12.5]",
                              "i24_morning: fall at t_s 50 (24.4704 -> 20 m/s): duration_s = 3.9, band [4, 9.5]",
                              "i24_morning: fall.mean_s = 8.9, band 6.79 +- 30% = [4.753, 8.827]",
                              "i24_morning: variability[mm 64.67-58.83].reduction_pct = -4.25, band > 0 (ego speed "
                              "varies less than the pilot's)",
                              "i24_morning: variability[mm 58.83-53.00].reduction_pct = null, band > 0 (ego speed "
                              "varies less than the pilot's)",
                              "i24_morning: safety.collisions = 1, band <= 0",
                              "i24_morning: safety.min_time_gap_s = 0.95, band > 1",
                          }));
  EXPECT_EQ(fs[0].figure, "i24_morning rise.count");
  EXPECT_EQ(fs[1].figure, "i24_morning rise.duration_s");
  EXPECT_EQ(fs[4].figure, "i24_morning variability[mm 64.67-58.83].reduction_pct");
  EXPECT_EQ(fs[7].figure, "i24_morning safety.min_time_gap_s");
}

TEST(BenchBands, NoCountedEventsFailsTheMean) {
  json r = paper_like_report();
  r["rise"] = {{"count", 0}, {"min_s", nullptr}, {"max_s", nullptr}, {"mean_s", nullptr}};
  r["events"] = json::array();
  EXPECT_EQ(messages(check_bands(paper_bands(), "i24_morning", r)),
            (std::vector<std::string>{
                "i24_morning: rise.count = 0, band >= 5",
                "i24_morning: rise.mean_s = null (no counted rise), band 6.21 +- 30% = [4.347, 8.073]"}));
}

TEST(BenchBands, RealTimeModesAreLoosened) {
  json r = paper_like_report();
  r["events"][4]["duration_s"] = 15.0;  // > 12.5 but < 12.5 * 1.5
  r["rise"]["mean_s"] = 9.0;            // > 6.21 * 1.3 but < 6.21 * 1.45
  EXPECT_EQ(check_bands(paper_bands(), "i24_morning", r).size(), 2u);
  r["mode"] = "processes";
  EXPECT_EQ(messages(check_bands(paper_bands(), "i24_morning", r)), std::vector<std::string>{});
  r["events"][4]["duration_s"] = 19.0;
  EXPECT_EQ(messages(check_bands(paper_bands(), "i24_morning", r)),
            std::vector<std::string>{"i24_morning: rise at t_s 400 (20 -> 24.4704 m/s): duration_s = 19, band [2, 18.75]"});
}

json step_report(const std::string& scenario, const json& events) {
  return json{{"scenario", scenario},
              {"mode", "lockstep"},
              {"events", events},
              {"rise", {{"count", 3}}},
              {"fall", {{"count", 3}}},
              {"safety", {{"collisions", 0}, {"min_gap_m", nullptr}, {"min_time_gap_s", nullptr}}}};
}

TEST(BenchBands, StepsAreMatchedBySizeAndGantryMatters) {
  const double mph = 0.44704;
  json ok = json::array({event("rise", 61, 40 * mph, 45 * mph, 3.5, false, true),
                         event("rise", 151, 45 * mph, 55 * mph, 5.0, false, nullptr),
                         event("rise", 241, 55 * mph, 70 * mph, 7.0, false, true)});
  // No lead ever: the gaps are null, and the step scenarios have no gap band to judge them.
  EXPECT_EQ(messages(check_bands(repo_bands(), "step_up", step_report("step_up", ok))), std::vector<std::string>{});

  json bad = ok;
  bad[0]["duration_s"] = 1.3;                  // faster than the ramp allows
  bad[1]["reached_before_gantry"] = false;     // passed under the gantry first
  bad.erase(2);                                // the 15 mph step never completed
  json r = step_report("step_up", bad);
  r["rise"]["count"] = 2;
  EXPECT_EQ(messages(check_bands(repo_bands(), "step_up", r)),
            (std::vector<std::string>{
                "step_up: rise.count = 2, band >= 3",
                "step_up: rise at t_s 61 (17.8816 -> 20.1168 m/s): duration_s = 1.3, band [1.4, 7.5]",
                "step_up: rise of 6.7056 m/s.count = 0, band >= 1",
                "step_up: rise at t_s 151 (20.1168 -> 24.5872 m/s) at gantry 60: reached_before_gantry = false, band true",
            }));
}

TEST(BenchBands, MissingScenarioMalformedBandsAndMissingFieldsAreFailures) {
  EXPECT_EQ(messages(check_bands(repo_bands(), "nope", paper_like_report())),
            std::vector<std::string>{"nope: no bands for this scenario in the bands file"});
  EXPECT_EQ(messages(check_bands(json::array(), "i24_morning", paper_like_report())),
            std::vector<std::string>{"bands: expected an object with \"scenarios\""});
  const json bad_range = json::parse(R"({"scenarios": {"s": {"rise": {"duration_s": [5, 1]}}}})");
  json r = paper_like_report();
  r["scenario"] = "s";
  EXPECT_EQ(messages(check_bands(bad_range, "s", r)),
            std::vector<std::string>{"bands: scenarios.s.rise.duration_s: expected [lo, hi] with lo <= hi"});
  const json bad_loosened = json::parse(R"({"loosened": {"modes": ["vm"]}, "scenarios": {"s": {}}})");
  r["mode"] = "vm";
  EXPECT_EQ(messages(check_bands(bad_loosened, "s", r)),
            std::vector<std::string>{"bands: loosened.duration_factor: expected a number >= 1"});
  json no_safety = paper_like_report();
  no_safety.erase("safety");
  EXPECT_EQ(messages(check_bands(paper_bands(), "i24_morning", no_safety)),
            std::vector<std::string>{"i24_morning: report has no safety"});
  json null_speed = paper_like_report();
  null_speed["events"][0]["from_mps"] = nullptr;
  null_speed["events"][0]["duration_s"] = 20.0;
  const auto fs = check_bands(paper_bands(), "i24_morning", null_speed);
  ASSERT_EQ(fs.size(), 1u);
  EXPECT_EQ(fs[0].figure, "i24_morning report");
  EXPECT_EQ(fs[0].message.rfind("i24_morning: report does not have make_report_json's layout: [json.exception.type_error", 0), 0u);
  EXPECT_EQ(messages(check_bands(repo_bands(), "step_up", paper_like_report())).front(),
            "step_up: report is for scenario \"i24_morning\"");
}

// A band handed a figure it cannot judge fails, never passes: a null gap, a report that
// cannot show safety at all (rebuilt from a bus log without the plant's log), durations
// over no event with nothing saying how many there must be, a scenario with no band.
TEST(BenchBands, WhatABandCannotJudgeFails) {
  json r = step_report("lead_brake", json::array());
  r["safety"]["min_time_gap_s"] = nullptr;
  EXPECT_EQ(messages(check_bands(repo_bands(), "lead_brake", r)),
            std::vector<std::string>{"lead_brake: cannot judge safety.min_time_gap_s = null (no lead gap in the report), "
                                     "band > 1"});
  r["safety"]["min_time_gap_s"] = 1.6;
  EXPECT_EQ(messages(check_bands(repo_bands(), "lead_brake", r)), std::vector<std::string>{});
  BandsContext no_plant_log;
  no_plant_log.safety_not_observed = "no plant log";
  const auto fs = check_bands(repo_bands(), "lead_brake", r, no_plant_log);
  EXPECT_EQ(messages(fs), (std::vector<std::string>{"lead_brake: cannot judge safety.collisions: no plant log, band <= 0",
                                                    "lead_brake: cannot judge safety.min_time_gap_s: no plant log, band > 1"}));
  EXPECT_EQ(fs[0].figure, "lead_brake safety.collisions");

  const json durations = json::parse(R"({"scenarios": {"s": {"rise": {"duration_s": [1, 5]},
      "fall": {"steps": [{"step_mps": 2.2352, "duration_s": [1, 5]}]}}}})");
  json none = step_report("s", json::array());
  EXPECT_EQ(messages(check_bands(durations, "s", none)),
            (std::vector<std::string>{
                "s: cannot judge rise.duration_s: no counted rise, band [1, 5] (a count_min says how many there must be)",
                "s: cannot judge fall of 2.2352 m/s.duration_s: no counted fall of that step, band [1, 5] (a count_min "
                "says how many there must be)"}));
  // With a count_min the count is judged, and 0 allowed is a band too.
  json counted = durations;
  counted["scenarios"]["s"]["rise"]["count_min"] = 0;
  counted["scenarios"]["s"]["fall"]["steps"][0]["count_min"] = 0;
  EXPECT_EQ(messages(check_bands(counted, "s", none)), std::vector<std::string>{});

  const json empty = json::parse(R"({"scenarios": {"s": {}, "t": {"variability": {}, "target_before_gantry": false}}})");
  EXPECT_EQ(messages(check_bands(empty, "s", none)),
            std::vector<std::string>{"s: cannot judge anything: scenarios.s in the bands file has no band (nothing would "
                                     "be checked)"});
  none["scenario"] = "t";
  EXPECT_EQ(messages(check_bands(empty, "t", none)),
            std::vector<std::string>{"t: cannot judge anything: scenarios.t in the bands file has no band (nothing would "
                                     "be checked)"});
}

// Durations measured to another tolerance are other figures: the check refuses to compare
// them, whatever they are, and says how to rerun.
TEST(BenchBands, AReportMeasuredToAnotherSettleToleranceFails) {
  const json bands = json::parse(R"({"scenarios": {"i24_morning": {"safety": {"collisions_max": 0}}}})");
  json report = paper_like_report();
  EXPECT_TRUE(check_bands(bands, "i24_morning", report).empty());  // no key: measured to 0.5
  report["settle_tolerance_mps"] = 0.5;
  EXPECT_TRUE(check_bands(bands, "i24_morning", report).empty());
  report["settle_tolerance_mps"] = 0.25;
  const auto fails = check_bands(bands, "i24_morning", report);
  ASSERT_EQ(fails.size(), 1u);
  EXPECT_EQ(fails[0].figure, "i24_morning settle_tolerance_mps");
  EXPECT_EQ(fails[0].message,
            "i24_morning: report measured rise/fall to within 0.25 m/s of v_gr, the bands to 0.5 m/s "
            "(rerun with --settle-tolerance 0.5)");

  json tight = bands;
  tight["settle_tolerance_mps"] = 0.25;  // bands written for 0.25 m/s
  EXPECT_TRUE(check_bands(tight, "i24_morning", report).empty());
  EXPECT_EQ(bands_settle_tolerance(tight, "mine.json"), 0.25);
  EXPECT_EQ(bands_settle_tolerance(bands, "mine.json"), kDefaultSettleTolerance);
  report.erase("settle_tolerance_mps");
  ASSERT_EQ(check_bands(tight, "i24_morning", report).size(), 1u);
}

TEST(BenchBands, ABadSettleToleranceInTheBandsFileIsNamed) {
  json bands = json::parse(R"({"settle_tolerance_mps": "half", "scenarios": {"i24_morning": {}}})");
  try {
    bands_settle_tolerance(bands, "mine.json");
    ADD_FAILURE() << "a string tolerance was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "mine.json: settle_tolerance_mps: must be a speed above 0 m/s, got \"half\"");
  }
  const auto fails = check_bands(bands, "i24_morning", paper_like_report());
  ASSERT_EQ(fails.size(), 1u);
  EXPECT_EQ(fails[0].figure, "bands");
  EXPECT_EQ(fails[0].message, "bands: settle_tolerance_mps: must be a speed above 0 m/s, got \"half\"");
  bands["settle_tolerance_mps"] = -1;
  const auto neg = check_bands(bands, "i24_morning", paper_like_report());
  ASSERT_EQ(neg.size(), 1u);
  EXPECT_EQ(neg[0].message, "bands: settle_tolerance_mps: must be a speed above 0 m/s, got -1");
}

TEST(BenchBands, RepoBandsCoverTheStandardScenarios) {
  const json b = repo_bands();
  for (const char* s : {"i24_morning", "lead_brake", "cut_in", "fault_acc_timeout"}) {
    ASSERT_TRUE(b["scenarios"].contains(s)) << s;
    EXPECT_EQ(b["scenarios"][s]["safety"], json::parse(R"({"collisions_max": 0, "min_time_gap_s_above": 1.0})")) << s;
  }
  // No lead ever comes within range on the step scenarios: a gap band there could not be judged.
  for (const char* s : {"step_up", "step_down"}) {
    ASSERT_TRUE(b["scenarios"].contains(s)) << s;
    EXPECT_EQ(b["scenarios"][s]["safety"], json::parse(R"({"collisions_max": 0})")) << s;
  }
  // i24_morning's rise and fall: regression bands around the bench's own figures; with the
  // deployed timing the rise is the paper's band.
  EXPECT_EQ(b["scenarios"]["i24_morning"]["rise"]["count_min"], 10);
  EXPECT_EQ(b["scenarios"]["i24_morning"]["fall"]["count_min"], 12);
  const json d = bands_file("bands_paper_deployment.json");
  EXPECT_EQ(d["scenarios"]["i24_morning"]["rise"],
            json::parse(R"({"count_min": 5, "duration_s": [3.0, 12.5], "mean_s": {"target": 6.21, "tolerance_pct": 30}})"));
  EXPECT_EQ(d["scenarios"]["i24_morning"]["safety"], b["scenarios"]["i24_morning"]["safety"]);
  EXPECT_EQ(b["scenarios"]["step_up"]["target_before_gantry"], true);
  EXPECT_EQ(b["scenarios"]["step_down"]["target_before_gantry"], true);
  // The floors are the ramp's own time: a 10 mph rise takes at least 4.4704 / 1.5 s.
  EXPECT_LE(b["scenarios"]["step_up"]["rise"]["steps"][1]["duration_s"][0].get<double>(), 4.4704 / 1.5);
  EXPECT_GE(b["scenarios"]["step_up"]["rise"]["steps"][1]["duration_s"][0].get<double>(), 4.4704 / 1.5 - 0.1);
}

}  // namespace
}  // namespace sail::bench
