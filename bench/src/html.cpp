// report.html: the paper's figures as inline SVG in one self-contained page. Pure text
// generation: no scripts, no external fonts, styles or images, so it renders offline and
// the same run gives the same page (but the wall time it states).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "sail/bench/report.hpp"
#include "sail/text/number.hpp"
#include "sail/text/svg.hpp"

namespace sail::bench {

namespace {

std::string num(double x, const char* format = "%.1f") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

// Tick and table figures: up to `decimals` decimals, trailing zeros dropped.
std::string figure(double x, int decimals = 2) {
  if (!std::isfinite(x)) return "&#8211;";  // en dash: no value
  return text::trimmed_fixed(x, decimals);
}

struct Span {
  double lo = INFINITY, hi = -INFINITY;
  void add(double x) {
    if (!std::isfinite(x)) return;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  [[nodiscard]] bool empty() const { return lo > hi; }
};

// The span widened to whole ticks, with the ticks.
struct Scale {
  double lo = 0, hi = 1;
  std::vector<double> ticks;
};

Scale nice_scale(Span s, int target = 6) {
  if (s.empty()) s = Span{0, 1};
  if (s.hi - s.lo < 1e-9) s = Span{s.lo - 1, s.hi + 1};
  const double step = text::nice_step(s.hi - s.lo, target);
  Scale sc;
  sc.lo = std::floor(s.lo / step + 1e-9) * step;
  sc.hi = std::ceil(s.hi / step - 1e-9) * step;
  for (double t = sc.lo; t <= sc.hi + step * 1e-6; t += step) sc.ticks.push_back(std::fabs(t) < step * 1e-9 ? 0.0 : t);
  return sc;
}

// The figures' own coordinates: drawn at the page's width (width 100%, the viewBox scaled),
// so a 1,500 s trace gets the whole window, not a fixed box.
constexpr int kWidth = 1200;
constexpr double kMps_per_mph = 0.44704;  // the postings are whole mph

// A plot area: data ranges mapped to pixels (x_left may exceed x_right: reversed axis).
struct Axes {
  double x_left = 0, x_right = 1, y_bottom = 0, y_top = 1;
  int width = kWidth, height = 320;
  int ml = 64, mr = 64, mt = 34, mb = 50;
  [[nodiscard]] double px(double x) const { return ml + (x - x_left) / (x_right - x_left) * (width - ml - mr); }
  [[nodiscard]] double py(double y) const { return height - mb - (y - y_bottom) / (y_top - y_bottom) * (height - mt - mb); }
  [[nodiscard]] double left() const { return ml; }
  [[nodiscard]] double right() const { return width - mr; }
  [[nodiscard]] double top() const { return mt; }
  [[nodiscard]] double bottom() const { return height - mb; }
};

std::string svg_open(const Axes& a, const std::string& label) {
  // No xmlns: inline SVG in HTML needs none, and the page names no URL at all.
  return "<svg width=\"100%\" style=\"height: auto; display: block\" viewBox=\"0 0 " + std::to_string(a.width) + " " + std::to_string(a.height) +
         "\" role=\"img\" aria-label=\"" + text::html_escape(label) + "\" font-family=\"sans-serif\" font-size=\"12\">\n"
         "<rect x=\"0\" y=\"0\" width=\"" + std::to_string(a.width) + "\" height=\"" + std::to_string(a.height) +
         "\" fill=\"#ffffff\"/>\n";
}

void draw_axes(std::string& s, const Axes& a, const std::vector<double>& xticks, const std::vector<double>& yticks,
               const std::string& xlabel, const std::string& ylabel, int decimals = 2) {
  s += "<g stroke=\"#dddddd\" stroke-width=\"1\">\n";
  for (double y : yticks) s += "<line x1=\"" + num(a.left()) + "\" y1=\"" + num(a.py(y)) + "\" x2=\"" + num(a.right()) + "\" y2=\"" + num(a.py(y)) + "\"/>\n";
  s += "</g>\n<g stroke=\"#333333\" stroke-width=\"1\" fill=\"none\">\n";
  s += "<rect x=\"" + num(a.left()) + "\" y=\"" + num(a.top()) + "\" width=\"" + num(a.right() - a.left()) + "\" height=\"" +
       num(a.bottom() - a.top()) + "\"/>\n";
  for (double x : xticks) s += "<line x1=\"" + num(a.px(x)) + "\" y1=\"" + num(a.bottom()) + "\" x2=\"" + num(a.px(x)) + "\" y2=\"" + num(a.bottom() + 5) + "\"/>\n";
  for (double y : yticks) s += "<line x1=\"" + num(a.left() - 5) + "\" y1=\"" + num(a.py(y)) + "\" x2=\"" + num(a.left()) + "\" y2=\"" + num(a.py(y)) + "\"/>\n";
  s += "</g>\n<g fill=\"#333333\">\n";
  for (double x : xticks)
    s += "<text x=\"" + num(a.px(x)) + "\" y=\"" + num(a.bottom() + 18) + "\" text-anchor=\"middle\">" + figure(x, decimals) + "</text>\n";
  for (double y : yticks)
    s += "<text x=\"" + num(a.left() - 8) + "\" y=\"" + num(a.py(y) + 4) + "\" text-anchor=\"end\">" + figure(y, decimals) + "</text>\n";
  s += "<text x=\"" + num((a.left() + a.right()) / 2) + "\" y=\"" + num(a.height - 10.0) + "\" text-anchor=\"middle\">" + text::html_escape(xlabel) + "</text>\n";
  s += "<text x=\"16\" y=\"" + num((a.top() + a.bottom()) / 2) + "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " +
       num((a.top() + a.bottom()) / 2) + ")\">" + text::html_escape(ylabel) + "</text>\n";
  s += "</g>\n";
}

// A second y axis on the right in mph, for a speed axis in m/s: the postings are mph.
void draw_mph_axis(std::string& s, const Axes& a) {
  const Scale mph = nice_scale(Span{a.y_bottom / kMps_per_mph, a.y_top / kMps_per_mph});
  s += "<g stroke=\"#333333\" stroke-width=\"1\">\n";
  std::string labels = "<g fill=\"#333333\">\n";
  for (double m : mph.ticks) {
    const double mps = m * kMps_per_mph;
    if (mps < a.y_bottom - 1e-9 || mps > a.y_top + 1e-9) continue;
    s += "<line x1=\"" + num(a.right()) + "\" y1=\"" + num(a.py(mps)) + "\" x2=\"" + num(a.right() + 5) + "\" y2=\"" +
         num(a.py(mps)) + "\"/>\n";
    labels += "<text x=\"" + num(a.right() + 8) + "\" y=\"" + num(a.py(mps) + 4) + "\" text-anchor=\"start\">" +
              figure(m, 1) + "</text>\n";
  }
  const double mid = (a.top() + a.bottom()) / 2, x = a.width - 12.0;
  labels += "<text x=\"" + num(x) + "\" y=\"" + num(mid) + "\" text-anchor=\"middle\" transform=\"rotate(90 " + num(x) +
            " " + num(mid) + ")\">speed (mph)</text>\n";
  s += "</g>\n" + labels + "</g>\n";
}

struct Line {
  std::string label, color;
  double width = 1.5;
  std::string dash;  // stroke-dasharray, empty for solid
};

// Decimates to about max_points points: the finite stretches are cut into chunks and
// each chunk keeps its smallest and largest value in their order, so peaks and steps
// survive (a 26-minute run at 10 Hz is 15,600 samples, far more than the plot's pixels).
void draw_series(std::string& s, const Axes& a, const std::vector<double>& xs, const std::vector<double>& ys,
                 const Line& line, int max_points) {
  std::vector<std::pair<std::size_t, std::size_t>> runs;  // [begin, end) of finite points
  std::size_t finite = 0;
  for (std::size_t i = 0; i < xs.size();) {
    while (i < xs.size() && !(std::isfinite(xs[i]) && std::isfinite(ys[i]))) ++i;
    const std::size_t b = i;
    while (i < xs.size() && std::isfinite(xs[i]) && std::isfinite(ys[i])) ++i;
    if (i > b) runs.emplace_back(b, i), finite += i - b;
  }
  if (finite == 0) return;
  const std::size_t chunk =
      finite <= static_cast<std::size_t>(std::max(max_points, 2)) ? 1 : (2 * finite + max_points - 1) / max_points;
  std::string d;
  for (const auto& [b, e] : runs) {
    bool first = true;
    const auto point = [&](std::size_t i) {
      d += first ? "M" : "L";
      d += num(a.px(xs[i])) + "," + num(a.py(ys[i]));
      first = false;
    };
    for (std::size_t c = b; c < e; c += chunk) {
      const std::size_t ce = std::min(e, c + chunk);
      if (chunk == 1) {
        point(c);
        continue;
      }
      std::size_t lo = c, hi = c;
      for (std::size_t i = c; i < ce; ++i) {
        if (ys[i] < ys[lo]) lo = i;
        if (ys[i] > ys[hi]) hi = i;
      }
      point(std::min(lo, hi));
      if (lo != hi) point(std::max(lo, hi));
    }
    if (e - b == 1) d += "h0.5";  // a lone point still shows
  }
  s += "<path d=\"" + d + "\" fill=\"none\" stroke=\"" + line.color + "\" stroke-width=\"" + num(line.width) + "\"" +
       (line.dash.empty() ? "" : " stroke-dasharray=\"" + line.dash + "\"") + " stroke-linejoin=\"round\"/>\n";
}

void draw_legend(std::string& s, const Axes& a, const std::vector<Line>& lines) {
  double x = a.left();
  for (const Line& l : lines) {
    s += "<line x1=\"" + num(x) + "\" y1=\"14\" x2=\"" + num(x + 24) + "\" y2=\"14\" stroke=\"" + l.color +
         "\" stroke-width=\"3\"" + (l.dash.empty() ? "" : " stroke-dasharray=\"" + l.dash + "\"") + "/>\n";
    s += "<text x=\"" + num(x + 30) + "\" y=\"18\" fill=\"#333333\">" + text::html_escape(l.label) + "</text>\n";
    x += 44 + 7.0 * static_cast<double>(l.label.size());
  }
}

std::vector<double> column(const std::vector<Sample>& samples, double Sample::*field) {
  std::vector<double> out;
  out.reserve(samples.size());
  for (const Sample& s : samples) out.push_back(s.*field);
  return out;
}

const Line kEgo{"ego speed v", "#1f77b4", 1.6, ""};
const Line kRamp{"ramp output", "#ff7f0e", 1.4, "6 3"};
const Line kPosted{"posted speed v_gr", "#2ca02c", 1.8, ""};
const Line kPilot{"pilot speed", "#9467bd", 1.2, ""};

std::string figure_speed_time(const std::vector<Sample>& samples, int max_points) {
  const auto t = column(samples, &Sample::t_s), v = column(samples, &Sample::v), ramp = column(samples, &Sample::ramp),
             vgr = column(samples, &Sample::v_gr);
  Span xs, ys;
  for (double x : t) xs.add(x);
  for (const auto* c : {&v, &ramp, &vgr})
    for (double y : *c) ys.add(y);
  const Scale sx = nice_scale(xs, 10), sy = nice_scale(ys);
  Axes a;
  a.x_left = sx.lo, a.x_right = sx.hi, a.y_bottom = sy.lo, a.y_top = sy.hi;
  std::string s = svg_open(a, "speed, ramp output and posted speed over time");
  draw_axes(s, a, sx.ticks, sy.ticks, "time (s)", "speed (m/s)");
  draw_mph_axis(s, a);
  draw_series(s, a, t, vgr, kPosted, max_points);
  draw_series(s, a, t, ramp, kRamp, max_points);
  draw_series(s, a, t, v, kEgo, max_points);
  draw_legend(s, a, {kEgo, kRamp, kPosted});
  return s + "</svg>\n";
}

std::string figure_speed_mile_marker(const std::vector<Sample>& samples, const HtmlOptions& opt, int max_points) {
  const auto mm = column(samples, &Sample::mile_marker), v = column(samples, &Sample::v),
             vgr = column(samples, &Sample::v_gr), pilot = column(samples, &Sample::pilot_v);
  Span xs, ys;
  double first = NAN, last = NAN;
  for (double x : mm) {
    xs.add(x);
    if (std::isfinite(x)) {
      if (std::isnan(first)) first = x;
      last = x;
    }
  }
  for (const auto* c : {&v, &vgr, &pilot})
    for (double y : *c) ys.add(y);
  const bool westbound = !(last > first);  // mile markers fall westbound: plot them falling left to right
  const Scale sx = nice_scale(xs, 10), sy = nice_scale(ys);
  Axes a;
  a.mt = 44;  // room for the legend above the gantry ids
  a.x_left = westbound ? sx.hi : sx.lo, a.x_right = westbound ? sx.lo : sx.hi;
  a.y_bottom = sy.lo, a.y_top = sy.hi;
  std::string s = svg_open(a, "speed over mile marker with gantries and their thresholds");
  draw_axes(s, a, sx.ticks, sy.ticks, westbound ? "mile marker (westbound, travel left to right)" : "mile marker", "speed (m/s)");
  draw_mph_axis(s, a);
  // Gantries: solid grey at the gantry, dotted where gps2vsl selects it (the threshold
  // lies before the gantry in travel direction).
  const double before = westbound ? opt.gantry_threshold_mi : -opt.gantry_threshold_mi;
  std::set<int> selected;
  if (opt.only_selected_gantries)
    for (const Sample& x : samples)
      if (x.gantry != kNoGantry) selected.insert(x.gantry);
  std::vector<Gantry> shown;
  for (const Gantry& gy : opt.gantries)
    if (gy.mile_marker >= sx.lo && gy.mile_marker <= sx.hi && (selected.empty() || selected.count(gy.id)))
      shown.push_back(gy);
  // In travel order, so labels can be thinned where gantries stand close together.
  std::sort(shown.begin(), shown.end(), [&a](const Gantry& l, const Gantry& r) { return a.px(l.mile_marker) < a.px(r.mile_marker); });
  double last_label = -1e9;
  std::string g = "<g font-size=\"9\" fill=\"#666666\">\n";
  for (const Gantry& gy : shown) {
    const double x = a.px(gy.mile_marker), xt = a.px(gy.mile_marker + before);
    g += "<line x1=\"" + num(x) + "\" y1=\"" + num(a.top()) + "\" x2=\"" + num(x) + "\" y2=\"" + num(a.bottom()) +
         "\" stroke=\"#9a9a9a\" stroke-width=\"1\"/>\n";
    if (xt >= a.left() && xt <= a.right())
      g += "<line x1=\"" + num(xt) + "\" y1=\"" + num(a.top()) + "\" x2=\"" + num(xt) + "\" y2=\"" + num(a.bottom()) +
           "\" stroke=\"#d62728\" stroke-width=\"0.8\" stroke-dasharray=\"2 3\"/>\n";
    if (x - last_label >= 16) {  // two-digit ids at 9 px need about 12 px
      g += "<text x=\"" + num(x) + "\" y=\"" + num(a.top() - 3) + "\" text-anchor=\"middle\">" + std::to_string(gy.id) + "</text>\n";
      last_label = x;
    }
  }
  s += g + "</g>\n";
  draw_series(s, a, mm, pilot, kPilot, max_points);
  draw_series(s, a, mm, vgr, kPosted, max_points);
  draw_series(s, a, mm, v, kEgo, max_points);
  draw_legend(s, a, {kEgo, kPosted, kPilot, Line{"gantry", "#9a9a9a", 1, ""},
                     Line{num(opt.gantry_threshold_mi, "%.2f") + " mi threshold", "#d62728", 1, "2 3"}});
  return s + "</svg>\n";
}

std::string figure_mode(const std::vector<Sample>& samples) {
  Span xs;
  for (const Sample& x : samples) xs.add(x.t_s);
  const Scale sx = nice_scale(xs, 10);
  Axes a;
  a.height = 190;
  a.ml = 80;
  a.x_left = sx.lo, a.x_right = sx.hi, a.y_bottom = 0, a.y_top = 3;
  std::string s = svg_open(a, "control mode over time");
  draw_axes(s, a, sx.ticks, {}, "time (s)", "");
  const char* names[] = {"off", "nominal", "CBF"};
  const char* colors[] = {"#bbbbbb", "#1f77b4", "#d62728"};
  // One lane per mode; each pixel column is filled in every lane whose mode occurs in it,
  // so a brief CBF intervention stays visible however long the run.
  const int columns = static_cast<int>(a.right() - a.left());
  std::vector<std::array<bool, 3>> present(static_cast<std::size_t>(columns), {false, false, false});
  for (const Sample& x : samples) {
    if (!std::isfinite(x.t_s)) continue;
    const int c = std::clamp(static_cast<int>(a.px(x.t_s) - a.left()), 0, columns - 1);
    present[static_cast<std::size_t>(c)][static_cast<std::size_t>(x.mode)] = true;
  }
  for (int m = 0; m < 3; ++m) {
    const double y0 = a.py(m + 0.8), y1 = a.py(m + 0.2);
    s += "<g fill=\"" + std::string(colors[m]) + "\">\n";
    for (int c = 0; c < columns;) {
      if (!present[static_cast<std::size_t>(c)][static_cast<std::size_t>(m)]) {
        ++c;
        continue;
      }
      const int b = c;
      while (c < columns && present[static_cast<std::size_t>(c)][static_cast<std::size_t>(m)]) ++c;
      s += "<rect x=\"" + num(a.left() + b) + "\" y=\"" + num(y0) + "\" width=\"" + std::to_string(c - b) +
           "\" height=\"" + num(y1 - y0) + "\"/>\n";
    }
    s += "</g>\n<text x=\"" + num(a.left() - 8) + "\" y=\"" + num(a.py(m + 0.5) + 4) + "\" text-anchor=\"end\" fill=\"#333333\">" +
         names[m] + "</text>\n";
  }
  draw_legend(s, a, {Line{"off (controls not allowed)", colors[0], 1, ""}, Line{"nominal: u_cmd = u_nom", colors[1], 1, ""},
                     Line{"CBF: u_cmd = u_safe < u_nom", colors[2], 1, ""}});
  return s + "</svg>\n";
}

std::string figure_variability(const std::vector<VariabilityRow>& rows) {
  Axes a;
  a.height = 300;
  Span ys{0, 0};
  for (const auto& r : rows) {
    ys.add(100 * r.pilot_std_mps / r.pilot_mean_mps);
    ys.add(100 * r.ego_std_mps / r.ego_mean_mps);
  }
  const Scale sy = nice_scale(ys);
  const double n = std::max<double>(1, static_cast<double>(rows.size()));
  a.x_left = 0, a.x_right = n, a.y_bottom = sy.lo, a.y_top = sy.hi;
  std::string s = svg_open(a, "pilot versus ego speed variability per segment");
  draw_axes(s, a, {}, sy.ticks, "segment", "std / mean speed (%)");
  const Line pilot{"pilot (human)", kPilot.color, 1, ""}, ego{"ego (SAIL)", "#1f77b4", 1, ""};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& r = rows[k];
    const double cv[] = {100 * r.pilot_std_mps / r.pilot_mean_mps, 100 * r.ego_std_mps / r.ego_mean_mps};
    const double center = static_cast<double>(k) + 0.5, bar = 0.3 * (a.px(1) - a.px(0));
    for (int b = 0; b < 2; ++b) {
      const double x = a.px(center) + (b == 0 ? -bar : 0.0);
      if (std::isfinite(cv[b]) && cv[b] > 0)
        s += "<rect x=\"" + num(x) + "\" y=\"" + num(a.py(cv[b])) + "\" width=\"" + num(bar) + "\" height=\"" +
             num(a.py(0) - a.py(cv[b])) + "\" fill=\"" + (b == 0 ? pilot.color : ego.color) + "\"/>\n";
      s += "<text x=\"" + num(x + bar / 2) + "\" y=\"" + num((std::isfinite(cv[b]) ? a.py(cv[b]) : a.bottom()) - 4) +
           "\" text-anchor=\"middle\" font-size=\"11\" fill=\"#333333\">" + figure(cv[b], 1) + "</text>\n";
    }
    s += "<text x=\"" + num(a.px(center)) + "\" y=\"" + num(a.bottom() + 18) + "\" text-anchor=\"middle\" fill=\"#333333\">" +
         text::html_escape(r.segment) + " (" + (std::isfinite(r.reduction_pct) ? figure(r.reduction_pct, 1) + "% lower" : "n/a") + ")</text>\n";
  }
  draw_legend(s, a, {pilot, ego});
  return s + "</svg>\n";
}

// "17.88 (40)": m/s and, in brackets, mph (what the gantries post).
std::string with_mph(double mps) {
  if (!std::isfinite(mps)) return figure(mps);
  return figure(mps) + " (" + figure(mps / kMps_per_mph, 1) + ")";
}

std::string row(const std::vector<std::string>& cells, const char* tag = "td") {
  std::string s = "<tr>";
  for (const auto& c : cells) s += std::string("<") + tag + ">" + c + "</" + tag + ">";
  return s + "</tr>\n";
}

}  // namespace

std::string make_report_html(const RunInfo& run, const Analysis& an, const std::vector<Sample>& samples,
                             const HtmlOptions& opt) {
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>SAIL bench: " + text::html_escape(run.scenario) +
       "</title>\n<style>\n"
       "body { font-family: sans-serif; margin: 24px; color: #222222; background: #ffffff; max-width: 1400px; }\n"
       "h1 { font-size: 22px; } h2 { font-size: 17px; margin-top: 28px; }\n"
       "figure { margin: 12px 0 24px 0; } figcaption { font-size: 13px; color: #444444; margin-top: 4px; }\n"
       "table { border-collapse: collapse; font-size: 13px; margin: 8px 0 16px 0; }\n"
       "th, td { border: 1px solid #cccccc; padding: 3px 8px; text-align: right; }\n"
       "th { background: #f2f2f2; } td:first-child, th:first-child { text-align: left; }\n"
       "</style>\n</head>\n<body>\n";
  h += "<h1>SAIL bench report: " + text::html_escape(run.scenario) + "</h1>\n<table>\n";
  h += row({"scenario", text::html_escape(run.scenario)}) + row({"seed", std::to_string(run.seed)}) + row({"mode", text::html_escape(run.mode)}) +
       row({"simulated time (s)", figure(run.simulated_s, 1)}) + row({"wall time (s)", figure(run.wall_s, 3)}) +
       row({"samples (10 Hz)", std::to_string(samples.size())}) + "</table>\n";

  h += "<h2>Speed</h2>\n<figure>\n" + figure_speed_time(samples, opt.max_points) +
       "<figcaption>(a) Ego speed, the ramp's output and the posted speed v_gr the firmware ingested, over time "
       "(left axis m/s, right axis mph).</figcaption>\n</figure>\n";
  h += "<figure>\n" + figure_speed_mile_marker(samples, opt, opt.max_points) +
       "<figcaption>(b) Speed over mile marker; grey lines are the VSL gantries (ids above), red dotted lines the " +
       figure(opt.gantry_threshold_mi) + "-mile thresholds where gps2vsl selects each gantry.</figcaption>\n</figure>\n";
  h += "<h2>Control mode</h2>\n<figure>\n" + figure_mode(samples) +
       "<figcaption>(c) Control mode over time: nominal P controller or the CBF safety filter binding (u_safe &lt; u_nom).</figcaption>\n</figure>\n";

  h += "<h2>Speed variability, pilot versus ego</h2>\n";
  const bool have_pilot = std::any_of(an.variability.begin(), an.variability.end(),
                                      [](const VariabilityRow& r) { return std::isfinite(r.pilot_mean_mps); });
  if (!have_pilot) {
    // No chart of empty bars: say why there is nothing to compare.
    h += "<p>No pilot car in this scenario (or no plant log to take its speed from): no variability to "
         "compare.</p>\n";
  } else {
    h += "<figure>\n" + figure_variability(an.variability) +
         "<figcaption>(d) Standard deviation of speed relative to mean speed per segment; the reduction is "
         "100 (1 &#8722; CV<sub>ego</sub> / CV<sub>pilot</sub>) (the paper: 10-25% lower).</figcaption>\n</figure>\n";
    h += "<table>\n" + row({"segment", "samples", "pilot mean (m/s)", "pilot std (m/s)", "ego mean (m/s)", "ego std (m/s)", "reduction (%)"}, "th");
    for (const auto& r : an.variability)
      h += row({text::html_escape(r.segment), std::to_string(r.samples), figure(r.pilot_mean_mps), figure(r.pilot_std_mps),
                figure(r.ego_mean_mps), figure(r.ego_std_mps), figure(r.reduction_pct, 1)});
    h += "</table>\n";
  }

  h += "<h2>Rise and fall times</h2>\n<p>From ingesting a new v_gr to the speed first within " +
       figure(an.tolerance_mps, 2) +
       " m/s of it; "
       "complete, unconstrained events only. The paper: rise 8 events, 3.97-11.50 s, mean 6.21 s; fall 6 events, "
       "5.21-8.08 s, mean 6.79 s.</p>\n<table>\n" +
       row({"", "count", "min (s)", "max (s)", "mean (s)", "paper"}, "th");
  for (const auto& [name, st, paper] : {std::tuple{"rise", an.rise, "8 events, 3.97-11.50 s, mean 6.21 s"},
                                        std::tuple{"fall", an.fall, "6 events, 5.21-8.08 s, mean 6.79 s"}})
    h += row({name, std::to_string(st.count), figure(st.min_s), figure(st.max_s), figure(st.mean_s), paper});
  h += "</table>\n";
  h += "<p>Where the bench and the paper differ (README, \"Rise and fall: the bench against the paper\"): the "
       "bench's car is the RAV4 fitted to a recorded stock-ACC drive, which does what ACCEL_CMD asks after about "
       "0.35 s and brakes as soon as a deceleration asks for more than the road load gives (the recording's "
       "PCM_CRUISE ACC_BRAKING agrees on 89% of its samples), so under the "
       "P controller (0.8 1/s) a 5 mph fall takes 2.5-3 s. The paper's falls average 0.3-0.6 m/s^2, like a car "
       "that coasts on mild requests: a car, or a deployment, that the one public recording does not show. CI "
       "gates i24_morning's rises against the paper's band with the deployed timing (paper_deployment.json) and "
       "its falls, and the default firmware's rises, against a regression band around the bench's own figures "
       "(bench/bands.json).</p>\n";

  h += "<h3>From three starts: how much of a duration is pipeline</h3>\n<p>Each event measured from the "
       "firmware's ingestion of the new v_gr (above), and from what made the new limit apply: the ego crossing "
       "the " + figure(opt.gantry_threshold_mi) + "-mile threshold of the gantry g<sub>r</sub> (when its posting was "
       "already in the feed), or the feed's new posting at a gantry already reached. Lag: from that start to the "
       "ingestion (gantry detection, fetch period, snapshot age).</p>\n<table>\n" +
       row({"", "start", "count", "min (s)", "max (s)", "mean (s)", "lag min (s)", "lag max (s)", "lag mean (s)"}, "th");
  const auto start_rows = [&](const char* kind, const DurationStats& ingest, const StartStats& gantry,
                              const StartStats& feed) {
    h += row({kind, "ingestion of v_gr", std::to_string(ingest.count), figure(ingest.min_s), figure(ingest.max_s),
              figure(ingest.mean_s), "0", "0", "0"});
    for (const auto& [start, st] : {std::pair{"gantry threshold crossing", gantry}, std::pair{"feed change", feed}})
      h += row({kind, start, std::to_string(st.duration.count), figure(st.duration.min_s), figure(st.duration.max_s),
                figure(st.duration.mean_s), figure(st.lag.min_s), figure(st.lag.max_s), figure(st.lag.mean_s)});
  };
  start_rows("rise", an.rise, an.rise_from_gantry, an.rise_from_feed);
  start_rows("fall", an.fall, an.fall_from_gantry, an.fall_from_feed);
  h += "</table>\n<table>\n" +
       row({"t (s)", "kind", "from m/s (mph)", "to m/s (mph)", "duration (s)", "end", "constrained", "gantry", "before gantry",
            "crossing t (s)", "feed t (s)", "trigger", "from trigger (s)"},
           "th");
  for (const Event& e : an.events)
    h += row({figure(e.t_s, 1), std::string(to_string(e.kind)), with_mph(e.from_mps), with_mph(e.to_mps), figure(e.duration_s),
              std::string(to_string(e.end)), e.constrained ? "yes" : "no",
              e.gantry == kNoGantry ? "&#8211;" : std::to_string(e.gantry),
              e.reached_before_gantry ? (*e.reached_before_gantry ? "yes" : "no") : "&#8211;", figure(e.t_gantry_s, 1),
              figure(e.t_feed_s, 1), e.trigger == EventTrigger::none ? "&#8211;" : std::string(to_string(e.trigger)),
              figure(e.trigger == EventTrigger::gantry ? e.duration_from_gantry_s : e.duration_from_feed_s)});
  h += "</table>\n";
  h += "<p><b>before gantry</b>: whether the ego reached the new speed (within " + figure(an.tolerance_mps, 2) +
       " m/s) before it passed under the gantry g<sub>r</sub> whose posting it ingested: yes when the event ended "
       "reached with that gantry not yet behind, no when it was passed first or the event never completed; "
       "&#8211; when the gantry was already behind at the ingestion (an update of the gantry just passed) or its "
       "mile marker is unknown. <b>crossing t</b>: when the ego crossed that gantry's " +
       figure(opt.gantry_threshold_mi) + "-mile threshold; <b>feed t</b>: when the feed posted the new speed; "
       "<b>trigger</b>: the later of the two, what made the limit apply; <b>from trigger</b>: the duration measured "
       "from it.</p>\n";

  if (!opt.postings.empty()) {
    h += "<h3>Postings</h3>\n<p>What traffic operations posted to the feed, in the gantries' mph and the m/s the "
         "figures use (1 mph = 0.44704 m/s).</p>\n<table>\n" +
         row({"t (s)", "gantry", "mph", "m/s"}, "th");
    for (const FeedPosting& p : opt.postings)
      h += row({figure(p.t_s, 1), std::to_string(p.gantry), figure(p.mph, 1), figure(p.mph * kMps_per_mph)});
    h += "</table>\n";
  }

  h += "<h2>Safety and compliance</h2>\n<table>\n" + row({"collisions", an.safety.collisions_observed ? std::to_string(an.safety.collisions) : std::string("&#8211; (no plant log)")}) +
       row({"minimum gap (m)", figure(an.safety.min_gap_m)}) + row({"minimum time gap (s)", figure(an.safety.min_time_gap_s)}) +
       row({"CBF active, fraction of engaged time", figure(an.safety.cbf_active_fraction, 4)}) +
       row({"compliance: within 1 m/s of v_gr, fraction of unconstrained engaged in-corridor time", figure(an.compliance, 4)}) +
       "</table>\n</body>\n</html>\n";
  return h;
}

}  // namespace sail::bench
