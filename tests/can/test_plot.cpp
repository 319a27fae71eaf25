// sail-can plot's pure part: which signals a glob selects, the charts by unit, the min/max
// decimation, and the page (one SVG per unit, the legend, no URL).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "sail/can/plot.hpp"

using namespace sail::can;

namespace {

const char* kPlotDbc = R"(VERSION ""
BO_ 180 SPEED: 8 CGW
 SG_ ENCODER : 39|8@0+ (1,0) [0|255] "" PI
 SG_ SPEED : 47|16@0+ (0.01,0) [0|250] "km/h" PI
BO_ 170 WHEEL_SPEEDS: 8 CGW
 SG_ WHEEL_SPEED_FR : 6|15@0+ (0.01,-67.67) [0|250] "km/h" PI
 SG_ WHEEL_SPEED_FL : 22|15@0+ (0.01,-67.67) [0|250] "km/h" PI
BO_ 835 ACC_CONTROL: 8 PI
 SG_ ACCEL_CMD : 7|16@0- (0.001,0) [-3.5|2] "m/s^2" PCM
 SG_ SPEED : 16|8@1+ (1,0) [0|255] "km/h" PCM
 SG_ WHEEL_LOCK : 24|1@1+ (1,0) [0|1] "" PCM
)";

std::vector<std::string> names(const std::vector<PlotSignal>& s) {
  std::vector<std::string> out;
  for (const auto& p : s) out.push_back(p.name);
  return out;
}

std::string plot_error(const Codec& codec, const std::vector<std::string>& patterns) {
  try {
    select_signals(codec, patterns);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

std::size_t occurrences(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(PlotGlob, StarQuestionMarkAndLiterals) {
  EXPECT_TRUE(glob_match("SPEED.*", "SPEED.ENCODER"));
  EXPECT_TRUE(glob_match("*WHEEL*", "WHEEL_SPEED_FR"));
  EXPECT_TRUE(glob_match("*", ""));
  EXPECT_TRUE(glob_match("WHEEL_SPEED_F?", "WHEEL_SPEED_FL"));
  EXPECT_TRUE(glob_match("a*b*c", "aXXbYYbc"));
  EXPECT_FALSE(glob_match("WHEEL_SPEED_F?", "WHEEL_SPEED_F"));
  EXPECT_FALSE(glob_match("SPEED", "SPEED.SPEED"));
  EXPECT_FALSE(glob_match("speed.*", "SPEED.SPEED"));  // case-sensitive, as DBC names
  EXPECT_FALSE(glob_match("a*b*c", "aXXbYYbcd"));
}

TEST(PlotSelect, PatternsChooseSignalsInOrderOnce) {
  Codec codec(parse_dbc_text(kPlotDbc, "plot.dbc"));
  EXPECT_EQ(names(select_signals(codec, {"SPEED.*"})), (std::vector<std::string>{"SPEED.ENCODER", "SPEED.SPEED"}));
  // Without a dot a pattern names signals in any message.
  EXPECT_EQ(names(select_signals(codec, {"SPEED"})), (std::vector<std::string>{"SPEED.SPEED", "ACC_CONTROL.SPEED"}));
  EXPECT_EQ(names(select_signals(codec, {"*WHEEL*", "WHEEL_SPEEDS.*", "SPEED.SPEED"})),
            (std::vector<std::string>{"WHEEL_SPEEDS.WHEEL_SPEED_FR", "WHEEL_SPEEDS.WHEEL_SPEED_FL",
                                      "ACC_CONTROL.WHEEL_LOCK", "SPEED.SPEED"}));
  EXPECT_EQ(select_signals(codec, {}).size(), 7u);
  EXPECT_EQ(plot_error(codec, {"SPEED.*", "BRAKE*"}), "signal pattern 'BRAKE*' matches no signal name");
  EXPECT_EQ(plot_error(codec, {"SPEED.SPEED?"}), "signal pattern 'SPEED.SPEED?' matches no MESSAGE.SIGNAL");
}

TEST(PlotSelect, OneGroupPerUnitInOrderOfFirstAppearance) {
  Codec codec(parse_dbc_text(kPlotDbc, "plot.dbc"));
  const auto chosen = select_signals(codec, {"SPEED.*", "ACC_CONTROL.*", "*WHEEL_SPEED_FL"});
  ASSERT_EQ(names(chosen), (std::vector<std::string>{"SPEED.ENCODER", "SPEED.SPEED", "ACC_CONTROL.ACCEL_CMD",
                                                     "ACC_CONTROL.SPEED", "ACC_CONTROL.WHEEL_LOCK",
                                                     "WHEEL_SPEEDS.WHEEL_SPEED_FL"}));
  const auto groups = group_by_unit(chosen);
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(groups[0].unit, "");
  EXPECT_EQ(groups[0].members, (std::vector<std::size_t>{0, 4}));
  EXPECT_EQ(groups[1].unit, "km/h");
  EXPECT_EQ(groups[1].members, (std::vector<std::size_t>{1, 3, 5}));
  EXPECT_EQ(groups[2].unit, "m/s^2");
  EXPECT_EQ(groups[2].members, (std::vector<std::size_t>{2}));
}

TEST(PlotDecimation, KeepsEachColumnsMinimumAndMaximum) {
  // 100 s at 1 kHz with a spike and a dip: at most two points a column, and each bucket's
  // points are exactly the smallest and largest sample that fell into it.
  MinMaxSeries s(1000);
  std::vector<PlotPoint> all;
  for (int i = 0; i < 100000; ++i) {
    const double t = i * 1e-3;
    double v = std::sin(t);
    if (i == 37234) v = 1000;
    if (i == 80001) v = -1000;
    all.push_back({t, v});
    s.add(t, v);
  }
  EXPECT_EQ(s.samples(), 100000u);
  EXPECT_DOUBLE_EQ(s.bucket_width(), 0.128);  // 1 ms doubled until 100 s fits 1000 buckets
  const auto points = s.points();
  EXPECT_LE(points.size(), 2000u);
  EXPECT_GE(points.size(), 2u * 500u);
  EXPECT_NE(std::find(points.begin(), points.end(), PlotPoint{37.234, 1000}), points.end());
  EXPECT_NE(std::find(points.begin(), points.end(), PlotPoint{80.001, -1000}), points.end());
  EXPECT_EQ(s.max(), 1000);
  EXPECT_EQ(s.min(), -1000);
  std::map<long, std::pair<PlotPoint, PlotPoint>> truth;  // bucket -> (min, max), first of equals
  for (const auto& p : all) {
    const long k = static_cast<long>(std::floor(p.t / s.bucket_width()));
    auto [it, fresh] = truth.try_emplace(k, p, p);
    if (!fresh && p.v < it->second.first.v) it->second.first = p;
    if (!fresh && p.v > it->second.second.v) it->second.second = p;
  }
  std::vector<PlotPoint> expected;
  for (const auto& [k, mm] : truth) {
    const auto& [lo, hi] = mm;
    expected.push_back(lo.t <= hi.t ? lo : hi);
    if (!(lo == hi)) expected.push_back(lo.t <= hi.t ? hi : lo);
  }
  EXPECT_EQ(points, expected);
}

TEST(PlotDecimation, ShortSeriesKeepEverySampleAndSkipNonFiniteValues) {
  MinMaxSeries s(1000);
  s.add(0.0, 1);
  s.add(0.5, NAN);
  s.add(0.5, INFINITY);
  s.add(0.75, 3);
  s.add(-1.0, 2);  // before the first frame: counted at 0
  EXPECT_EQ(s.samples(), 3u);
  EXPECT_EQ(s.points(), (std::vector<PlotPoint>{{0.0, 1}, {0.0, 2}, {0.75, 3}}));
}

TEST(PlotPage, OneSvgPerUnitWithItsLegendAndNoUrl) {
  Codec codec(parse_dbc_text(kPlotDbc, "plot.dbc"));
  PlotBuilder b(codec, select_signals(codec, {"SPEED.*", "ACC_CONTROL.ACCEL_CMD", "WHEEL_SPEEDS.WHEEL_SPEED_FR"}));
  Frame speed = make_frame(180, "00000000DD057E1C");  // ENCODER 221, SPEED 14.06
  Frame acc = make_frame(835, "FE0C000000000000");    // ACCEL_CMD -0.5
  for (int k = 0; k < 100; ++k) {
    speed.t_ns = 1'436'509'052'000'000'000 + k * 20'000'000LL;
    acc.t_ns = speed.t_ns + 1'000'000;
    b.add(speed);
    b.add(acc);
  }
  EXPECT_EQ(b.frames(), 200u);
  EXPECT_EQ(b.series(1).max(), 14.06);
  EXPECT_EQ(b.series(2).min(), -0.5);
  EXPECT_TRUE(b.series(3).empty());  // no WHEEL_SPEEDS frame

  const PlotPage shown = b.page("drive.log");
  EXPECT_EQ(shown.summary, "200 frames over 1.981 s; 3 signals");
  ASSERT_EQ(shown.charts.size(), 3u);
  EXPECT_EQ(shown.charts[1].unit, "km/h");
  ASSERT_EQ(shown.charts[1].series.size(), 1u);  // the empty WHEEL_SPEED_FR left out

  const PlotPage all = b.page("drive.log", true);
  ASSERT_EQ(all.charts[1].series.size(), 2u);
  const std::string html = make_plot_html(all);
  EXPECT_EQ(occurrences(html, "<svg "), 3u);
  EXPECT_EQ(occurrences(html, "viewBox=\"0 0 1200 "), 3u);
  EXPECT_NE(html.find("svg { width: 100%; height: auto; display: block; }"), std::string::npos);
  EXPECT_EQ(occurrences(html, "<path d=\"M"), 3u);  // the empty series draws no line
  for (const char* legend : {">SPEED.ENCODER</text>", ">SPEED.SPEED</text>", ">ACC_CONTROL.ACCEL_CMD</text>",
                             ">WHEEL_SPEEDS.WHEEL_SPEED_FR (no samples)</text>", ">m/s^2</text>", ">(no unit)</text>"})
    EXPECT_EQ(occurrences(html, legend), 1u) << legend;
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<h1>sail-can plot: drive.log</h1>"), html.find("<h1>"));
}
