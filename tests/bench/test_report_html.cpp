#include <gtest/gtest.h>

#include <string>

#include "html_fixture.hpp"
#include "sail/bench/report.hpp"

namespace sail::bench {
namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + what.size())) ++n;
  return n;
}

RunInfo morning_info() {
  RunInfo r;
  r.scenario = "i24_morning";
  r.seed = 2020;
  r.simulated_s = 1560;
  r.wall_s = 0.12;
  return r;
}

std::string morning_html() {
  const auto samples = test::morning_like_run();
  AnalysisConfig cfg;
  HtmlOptions opt;
  opt.gantries = test::half_mile_gantries();
  opt.gantries.push_back(Gantry{.id = 99, .mile_marker = 80.0});  // off the run: not drawn
  cfg.gantry_mile_markers = gantry_mile_markers(opt.gantries);
  return make_report_html(morning_info(), analyse(samples, cfg), samples, opt);
}

TEST(BenchReportHtml, HasTheFourFiguresAndNoNetworkReference) {
  const std::string h = morning_html();
  EXPECT_EQ(h.rfind("<!DOCTYPE html>\n<html lang=\"en\">", 0), 0u);
  EXPECT_EQ(h.substr(h.size() - 8), "</html>\n");
  EXPECT_EQ(count(h, "<svg "), 4u);
  EXPECT_EQ(count(h, "</svg>"), 4u);
  EXPECT_EQ(count(h, "<figure>"), 4u);
  EXPECT_EQ(count(h, "</figure>"), 4u);
  EXPECT_EQ(count(h, "<figcaption>(a)"), 1u);
  EXPECT_EQ(count(h, "<figcaption>(d)"), 1u);
  EXPECT_EQ(count(h, "http://"), 0u);
  EXPECT_EQ(count(h, "https://"), 0u);
  EXPECT_EQ(count(h, "<script"), 0u);
  EXPECT_EQ(count(h, "<link"), 0u);
  EXPECT_EQ(count(h, "<img"), 0u);
  EXPECT_EQ(count(h, "<table>"), count(h, "</table>"));
  EXPECT_EQ(count(h, "<tr>"), count(h, "</tr>"));
  EXPECT_EQ(count(h, "<g"), count(h, "</g>"));
}

TEST(BenchReportHtml, LongSeriesAreDecimatedButKeepTheirExtremes) {
  const std::string h = morning_html();
  // 15,600 samples; the ego line keeps about max_points points.
  // (No std::regex: GCC 12 warns inside it under the sanitizers.)
  std::size_t paths = 0;
  for (std::size_t p = h.find("<path d=\""); p != std::string::npos; p = h.find("<path d=\"", p + 1)) {
    const std::size_t d_begin = p + 9, d_end = h.find('"', d_begin), tag_end = h.find('>', d_end);
    if (h.substr(d_end, tag_end - d_end).find("stroke=\"#1f77b4\"") == std::string::npos) continue;
    const std::string d = h.substr(d_begin, d_end - d_begin);
    const std::size_t points = count(d, "L") + count(d, "M");
    EXPECT_GT(points, 600u);
    EXPECT_LE(points, 1300u);
    ++paths;
  }
  EXPECT_EQ(paths, 2u);  // figures (a) and (b)
  EXPECT_LT(h.size(), 400000u);
}

TEST(BenchReportHtml, GantriesThresholdsModesAndTables) {
  const std::string h = morning_html();
  // Figure (b) spans the run's mile markers (70.5 to about 53.3, axis 70.5-53): all 34
  // gantries and their thresholds, but not one outside the axis.
  EXPECT_NE(h.find("text-anchor=\"middle\">74</text>"), std::string::npos);
  EXPECT_NE(h.find("text-anchor=\"middle\">41</text>"), std::string::npos);
  EXPECT_EQ(count(h, "stroke=\"#9a9a9a\" stroke-width=\"1\"/>"), 34u);  // gantry lines
  EXPECT_EQ(count(h, "stroke-width=\"0.8\" stroke-dasharray=\"2 3\"/>"), 34u);  // their thresholds
  EXPECT_EQ(h.find(">99</text>"), std::string::npos);
  EXPECT_NE(h.find("0.15 mi threshold"), std::string::npos);
  EXPECT_NE(h.find(">CBF</text>"), std::string::npos);
  EXPECT_NE(h.find("fill=\"#d62728\">\n<rect"), std::string::npos);  // CBF lane has intervals
  EXPECT_NE(h.find("<th>reduction (%)</th>"), std::string::npos);
  EXPECT_NE(h.find("<td>rise</td>"), std::string::npos);
  EXPECT_NE(h.find("<td>collisions</td><td>0</td>"), std::string::npos);
  EXPECT_NE(h.find("mile marker (westbound, travel left to right)"), std::string::npos);
}

TEST(BenchReportHtml, OnlyTheSelectedGantriesAndLabelsThatFit) {
  // 100 s westbound from mm 70 to mm 69.9, the firmware on gantry 60 then 59.
  std::vector<Sample> s;
  for (int k = 0; k < 1000; ++k) {
    Sample x = test::active_sample(k, 25.0, 25.0);
    x.mile_marker = 70.0 - k * 0.0001;
    x.gantry = k < 500 ? 60 : 59;
    s.push_back(x);
  }
  // Gantry ids stand above the plot (y 41); time ticks like 60 stand below it.
  const std::string label = "y=\"41.0\" text-anchor=\"middle\">";
  HtmlOptions opt;
  // 59 and 60 westbound; 20 an eastbound gantry at the same place; 58 close to 59.
  opt.gantries = {{.id = 60, .mile_marker = 69.97}, {.id = 59, .mile_marker = 69.93}, {.id = 58, .mile_marker = 69.929}, {.id = 20, .mile_marker = 69.95}};
  const std::string h = make_report_html(RunInfo{}, analyse(s), s, opt);
  EXPECT_EQ(count(h, "stroke=\"#9a9a9a\" stroke-width=\"1\"/>"), 2u);
  EXPECT_NE(h.find(label + "60</text>"), std::string::npos);
  EXPECT_NE(h.find(label + "59</text>"), std::string::npos);
  EXPECT_EQ(h.find(label + "20</text>"), std::string::npos);

  opt.only_selected_gantries = false;
  const std::string all = make_report_html(RunInfo{}, analyse(s), s, opt);
  EXPECT_EQ(count(all, "stroke=\"#9a9a9a\" stroke-width=\"1\"/>"), 4u);
  EXPECT_NE(all.find(label + "20</text>"), std::string::npos);
  // 58 stands 0.001 mi (a pixel) from 59: its line is drawn, its label would overlap.
  EXPECT_EQ(count(all, label + "59</text>") + count(all, label + "58</text>"), 1u);
}

TEST(BenchReportHtml, EmptyRunRendersThreeFiguresSaysWhyNotTheFourthAndEscapesText) {
  RunInfo r;
  r.scenario = "<odd & \"name\">";
  const std::string h = make_report_html(r, analyse({}), {});
  // No pilot car: no chart of empty bars, and the page says why.
  EXPECT_EQ(count(h, "<svg "), 3u);
  EXPECT_EQ(count(h, "<figcaption>(d)"), 0u);
  EXPECT_NE(h.find("<h2>Speed variability, pilot versus ego</h2>\n<p>No pilot car in this scenario (or no plant log "
                   "to take its speed from): no variability to compare.</p>\n"),
            std::string::npos);
  EXPECT_NE(h.find("SAIL bench report: &lt;odd &amp; &quot;name&quot;&gt;</h1>"), std::string::npos);
  EXPECT_EQ(h.find("<odd"), std::string::npos);
  EXPECT_EQ(h.find("nan"), std::string::npos);
  EXPECT_EQ(h.find("inf"), std::string::npos);
}

TEST(BenchReportHtml, FiguresTakeThePageWidthAndSpeedsShowMph) {
  const std::string h = morning_html();
  // Scaled to the page (viewBox, width 100%), no fixed pixel size.
  EXPECT_EQ(count(h, "<svg width=\"100%\" style=\"height: auto; display: block\" viewBox=\"0 0 1200 "), 4u);
  EXPECT_EQ(count(h, "<svg width=\"5"), 0u);
  EXPECT_EQ(count(h, "<svg width=\"9"), 0u);
  // Both speed figures: m/s on the left, mph on the right.
  EXPECT_EQ(count(h, ">speed (mph)</text>"), 2u);
  EXPECT_EQ(count(h, ">speed (m/s)</text>"), 2u);
  EXPECT_NE(h.find("text-anchor=\"start\">40</text>"), std::string::npos);  // a mph tick (40 mph = 17.88 m/s)
  // The events table: m/s and the posting's mph.
  EXPECT_NE(h.find("<th>from m/s (mph)</th><th>to m/s (mph)</th>"), std::string::npos);
  EXPECT_NE(h.find("<td>17.88 (40)</td>"), std::string::npos);
  EXPECT_NE(h.find("<td>20.12 (45)</td>"), std::string::npos);
  // What "before gantry" means, on the page.
  EXPECT_NE(h.find("<p><b>before gantry</b>: whether the ego reached the new speed (within 0.5 m/s) before it passed "
                   "under the gantry g<sub>r</sub> whose posting it ingested: "),
            std::string::npos);
  // No postings given: no postings table.
  EXPECT_EQ(h.find("<h3>Postings</h3>"), std::string::npos);
  // The pilot car's variability is there: its chart and table.
  EXPECT_EQ(count(h, "<figcaption>(d)"), 1u);
  EXPECT_EQ(h.find("No pilot car in this scenario"), std::string::npos);
}

TEST(BenchReportHtml, PostingsTableInMphAndMps) {
  HtmlOptions opt;
  opt.postings = {{.gantry = 65, .mph = 45, .t_s = 0}, {.gantry = 64, .mph = 55, .t_s = 120.26}};
  const std::string h = make_report_html(RunInfo{}, analyse({}), {}, opt);
  EXPECT_NE(h.find("<table>\n<tr><th>t (s)</th><th>gantry</th><th>mph</th><th>m/s</th></tr>\n"
                   "<tr><td>0</td><td>65</td><td>45</td><td>20.12</td></tr>\n"
                   "<tr><td>120.3</td><td>64</td><td>55</td><td>24.59</td></tr>\n</table>\n"),
            std::string::npos)
      << h;
}

TEST(BenchReportHtml, SameInputSamePage) {
  EXPECT_EQ(morning_html(), morning_html());
}

}  // namespace
}  // namespace sail::bench
