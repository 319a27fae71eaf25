// sail-can plot's core: glob selection, unit grouping, min/max decimation and the page's
// SVG, in the style of the bench's report.html (bench/src/html.cpp): no script, no URL.
#include "sail/can/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "sail/text/number.hpp"
#include "sail/text/svg.hpp"

namespace sail::can {

namespace {

std::string plot_num(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f", x);
  return buf;
}

// Tick labels: up to 6 decimals, trailing zeros dropped.
std::string plot_tick(double x) { return text::trimmed_fixed(std::fabs(x) < 1e-12 ? 0.0 : x, 6); }

struct PlotScale {
  double lo = 0, hi = 1;
  std::vector<double> ticks;
};

PlotScale plot_scale(double lo, double hi, int target) {
  if (!(lo <= hi)) lo = 0, hi = 1;
  if (hi - lo < 1e-9 * std::max(1.0, std::fabs(hi))) lo -= 1, hi += 1;
  const double step = text::nice_step(hi - lo, target);
  PlotScale sc;
  sc.lo = std::floor(lo / step + 1e-9) * step;
  sc.hi = std::ceil(hi / step - 1e-9) * step;
  for (double t = sc.lo; t <= sc.hi + step * 1e-6; t += step) sc.ticks.push_back(std::fabs(t) < step * 1e-9 ? 0.0 : t);
  return sc;
}

// matplotlib's tab10, then the same colours dashed.
constexpr const char* kPlotColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                       "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
constexpr std::size_t kPlotColorCount = sizeof kPlotColors / sizeof kPlotColors[0];

std::string plot_stroke(std::size_t i) {
  std::string s = std::string("stroke=\"") + kPlotColors[i % kPlotColorCount] + "\"";
  if ((i / kPlotColorCount) % 2 == 1) s += " stroke-dasharray=\"6 3\"";
  return s;
}

std::string plot_chart_svg(const PlotChart& chart, double duration_s) {
  constexpr int ml = 70, mr = kPlotWidth - 70 - kPlotColumns, mb = 46, inner = 300;
  // The legend: rows of swatch + name, wrapped at the chart's width.
  struct Entry {
    double x;
    int row;
  };
  std::vector<Entry> entries;
  double x = ml;
  int row = 0;
  const auto legend_text = [](const PlotSeries& s) { return s.label + (s.data.empty() ? " (no samples)" : ""); };
  for (const auto& s : chart.series) {
    const double w = 44 + 8.0 * static_cast<double>(legend_text(s).size());  // capitals: about 8 px each at 12 px
    if (x > ml && x + w > kPlotWidth - mr) x = ml, ++row;
    entries.push_back({x, row});
    x += w;
  }
  const int mt = 16 + 18 * (row + 1);
  const int height = mt + inner + mb;
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& s : chart.series)
    if (!s.data.empty()) lo = std::min(lo, s.data.min()), hi = std::max(hi, s.data.max());
  const PlotScale sy = plot_scale(lo, hi, 6);
  // Time runs from the first frame to the last exactly (the decimation's columns are the
  // plot's pixels), with round ticks inside.
  PlotScale sx = plot_scale(0, duration_s > 0 ? duration_s : 1, 10);
  sx.lo = 0;
  sx.hi = duration_s > 0 ? duration_s : 1;
  std::erase_if(sx.ticks, [&](double t) { return t > sx.hi * (1 + 1e-9); });
  const auto px = [&](double t) { return ml + (t - sx.lo) / (sx.hi - sx.lo) * (kPlotWidth - ml - mr); };
  const auto py = [&](double v) { return mt + inner - (v - sy.lo) / (sy.hi - sy.lo) * inner; };
  const std::string unit = chart.unit.empty() ? "(no unit)" : chart.unit;

  std::string s;
  s += "<svg viewBox=\"0 0 " + std::to_string(kPlotWidth) + " " + std::to_string(height) +
       "\" preserveAspectRatio=\"xMinYMin meet\" role=\"img\" aria-label=\"" + text::html_escape(unit) +
       "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect x=\"0\" y=\"0\" width=\"" + std::to_string(kPlotWidth) + "\" height=\"" + std::to_string(height) +
       "\" fill=\"#ffffff\"/>\n";
  const double left = ml, right = kPlotWidth - mr, top = mt, bottom = mt + inner;
  s += "<g stroke=\"#dddddd\" stroke-width=\"1\">\n";
  for (double y : sy.ticks)
    s += "<line x1=\"" + plot_num(left) + "\" y1=\"" + plot_num(py(y)) + "\" x2=\"" + plot_num(right) + "\" y2=\"" +
         plot_num(py(y)) + "\"/>\n";
  s += "</g>\n<g stroke=\"#333333\" stroke-width=\"1\" fill=\"none\">\n";
  s += "<rect x=\"" + plot_num(left) + "\" y=\"" + plot_num(top) + "\" width=\"" + plot_num(right - left) +
       "\" height=\"" + plot_num(bottom - top) + "\"/>\n";
  for (double t : sx.ticks)
    s += "<line x1=\"" + plot_num(px(t)) + "\" y1=\"" + plot_num(bottom) + "\" x2=\"" + plot_num(px(t)) + "\" y2=\"" +
         plot_num(bottom + 5) + "\"/>\n";
  s += "</g>\n<g fill=\"#333333\">\n";
  for (double t : sx.ticks)
    s += "<text x=\"" + plot_num(px(t)) + "\" y=\"" + plot_num(bottom + 18) + "\" text-anchor=\"middle\">" +
         plot_tick(t) + "</text>\n";
  for (double y : sy.ticks)
    s += "<text x=\"" + plot_num(left - 8) + "\" y=\"" + plot_num(py(y) + 4) + "\" text-anchor=\"end\">" +
         plot_tick(y) + "</text>\n";
  s += "<text x=\"" + plot_num((left + right) / 2) + "\" y=\"" + std::to_string(height - 8) +
       "\" text-anchor=\"middle\">time (s) from the log's first frame</text>\n";
  const std::string mid = plot_num((top + bottom) / 2);
  s += "<text x=\"16\" y=\"" + mid + "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " + mid + ")\">" +
       text::html_escape(unit) + "</text>\n</g>\n";
  // The series, clipped to the plot area.
  for (std::size_t i = 0; i < chart.series.size(); ++i) {
    const auto points = chart.series[i].data.points();
    if (points.empty()) continue;
    std::string d;
    d.reserve(points.size() * 14);
    for (std::size_t k = 0; k < points.size(); ++k) {
      d += k == 0 ? 'M' : 'L';
      d += plot_num(px(points[k].t));
      d += ',';
      d += plot_num(py(points[k].v));
    }
    if (points.size() == 1) d += "h0.5";  // a lone sample still shows
    s += "<path d=\"" + d + "\" fill=\"none\" " + plot_stroke(i) + " stroke-width=\"1.5\" stroke-linejoin=\"round\">" +
         "<title>" + text::html_escape(chart.series[i].label) + "</title></path>\n";
  }
  for (std::size_t i = 0; i < chart.series.size(); ++i) {
    const double ly = 16 + 18 * entries[i].row;
    s += "<line x1=\"" + plot_num(entries[i].x) + "\" y1=\"" + plot_num(ly - 4) + "\" x2=\"" +
         plot_num(entries[i].x + 24) + "\" y2=\"" + plot_num(ly - 4) + "\" " + plot_stroke(i) +
         " stroke-width=\"3\"/>\n";
    s += "<text x=\"" + plot_num(entries[i].x + 30) + "\" y=\"" + plot_num(ly) + "\" fill=\"#333333\">" +
         text::html_escape(legend_text(chart.series[i])) + "</text>\n";
  }
  return s + "</svg>\n";
}

}  // namespace

std::vector<PlotSignal> select_signals(const Codec& codec, const std::vector<std::string>& patterns) {
  std::vector<PlotSignal> out;
  std::set<std::pair<std::size_t, std::size_t>> taken;
  const auto& messages = codec.messages();
  const auto each = [&](auto&& f) {
    for (std::size_t m = 0; m < messages.size(); ++m)
      for (std::size_t s = 0; s < messages[m].size(); ++s) f(m, s);
  };
  const auto take = [&](std::size_t m, std::size_t s) {
    if (!taken.insert({m, s}).second) return;
    const Signal& sig = messages[m].signal(s);
    out.push_back({m, s, messages[m].message->name + "." + sig.name, sig.unit});
  };
  if (patterns.empty()) each(take);
  for (const auto& pattern : patterns) {
    const bool qualified = pattern.find('.') != std::string::npos;
    bool matched = false;
    each([&](std::size_t m, std::size_t s) {
      const std::string& sig = messages[m].signal(s).name;
      if (!signal_pattern_matches(pattern, messages[m].message->name, sig)) return;
      matched = true;
      take(m, s);
    });
    if (!matched)
      throw std::invalid_argument("signal pattern '" + pattern + "' matches no " +
                                  (qualified ? "MESSAGE.SIGNAL" : "signal name"));
  }
  return out;
}

std::vector<UnitGroup> group_by_unit(const std::vector<PlotSignal>& signals) {
  std::vector<UnitGroup> groups;
  for (std::size_t i = 0; i < signals.size(); ++i) {
    auto g = std::find_if(groups.begin(), groups.end(), [&](const UnitGroup& u) { return u.unit == signals[i].unit; });
    if (g == groups.end()) g = groups.insert(groups.end(), UnitGroup{signals[i].unit, {}});
    g->members.push_back(i);
  }
  return groups;
}

MinMaxSeries::MinMaxSeries(std::size_t columns, double initial_width_s)
    : columns_(std::max<std::size_t>(columns, 2) & ~std::size_t{1}), width_(initial_width_s > 0 ? initial_width_s : 1e-3) {}

void MinMaxSeries::add(double t, double v) {
  if (!std::isfinite(v) || std::isnan(t)) return;
  if (!(t > 0)) t = 0;
  if (buckets_.empty()) buckets_.resize(columns_);
  double k = std::floor(t / width_);
  while (k >= static_cast<double>(columns_)) {
    // Twice as wide: bucket i takes 2i and 2i + 1.
    for (std::size_t i = 0; i < columns_ / 2; ++i) {
      Bucket a = buckets_[2 * i], b = buckets_[2 * i + 1];
      Bucket m = a.used ? a : b;
      if (a.used && b.used) {
        m.lo = b.lo.v < a.lo.v ? b.lo : a.lo;
        m.hi = b.hi.v > a.hi.v ? b.hi : a.hi;
      }
      buckets_[i] = m;
    }
    std::fill(buckets_.begin() + static_cast<std::ptrdiff_t>(columns_ / 2), buckets_.end(), Bucket{});
    width_ *= 2;
    k = std::floor(t / width_);
  }
  Bucket& b = buckets_[static_cast<std::size_t>(k)];
  const PlotPoint p{t, v};
  if (!b.used) {
    b = Bucket{true, p, p};
  } else {
    if (v < b.lo.v) b.lo = p;
    if (v > b.hi.v) b.hi = p;
  }
  min_ = samples_ == 0 ? v : std::min(min_, v);
  max_ = samples_ == 0 ? v : std::max(max_, v);
  ++samples_;
}

std::vector<PlotPoint> MinMaxSeries::points() const {
  std::vector<PlotPoint> out;
  for (const Bucket& b : buckets_) {
    if (!b.used) continue;
    const bool lo_first = b.lo.t <= b.hi.t;
    out.push_back(lo_first ? b.lo : b.hi);
    if (!(b.lo == b.hi)) out.push_back(lo_first ? b.hi : b.lo);
  }
  return out;
}

PlotBuilder::PlotBuilder(const Codec& codec, std::vector<PlotSignal> signals, std::size_t columns)
    : codec_(&codec), signals_(std::move(signals)), of_message_(codec.messages().size()) {
  series_.assign(signals_.size(), MinMaxSeries(columns));
  for (std::size_t i = 0; i < signals_.size(); ++i) of_message_.at(signals_[i].message).push_back(i);
}

void PlotBuilder::add(const Frame& f) {
  if (frames_++ == 0) t0_ns_ = last_ns_ = f.t_ns;
  last_ns_ = std::max(last_ns_, f.t_ns);
  if (f.error || f.rtr) return;
  const CompiledMessage* m = codec_->find(f);
  if (!m) return;
  const auto index = static_cast<std::size_t>(m - codec_->messages().data());
  const auto& wanted = of_message_[index];
  if (wanted.empty()) return;
  if (values_.size() < m->size()) values_.resize(m->size()), active_.resize(m->size());
  if (codec_->decode(*m, f, values_.data(), active_.data()) != DecodeStatus::ok) return;
  const double t = static_cast<double>(f.t_ns - t0_ns_) * 1e-9;
  for (std::size_t i : wanted)
    if (active_[signals_[i].signal]) series_[i].add(t, values_[signals_[i].signal]);
}

PlotPage PlotBuilder::page(const std::string& title, bool keep_empty) const {
  PlotPage page;
  page.title = title;
  page.duration_s = frames_ ? static_cast<double>(last_ns_ - t0_ns_) * 1e-9 : 0.0;
  std::vector<PlotSignal> shown;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < signals_.size(); ++i)
    if (keep_empty || !series_[i].empty()) shown.push_back(signals_[i]), index.push_back(i);
  for (const UnitGroup& g : group_by_unit(shown)) {
    PlotChart chart{g.unit, {}};
    for (std::size_t k : g.members) chart.series.push_back({shown[k].name, series_[index[k]]});
    page.charts.push_back(std::move(chart));
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "%llu frames over %s s; %zu signal%s", static_cast<unsigned long long>(frames_),
                plot_tick(std::round(page.duration_s * 1000) / 1000).c_str(), shown.size(), shown.size() == 1 ? "" : "s");
  page.summary = buf;
  return page;
}

std::string make_plot_html(const PlotPage& page) {
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>sail-can plot: " +
       text::html_escape(page.title) +
       "</title>\n<style>\n"
       "body { font-family: sans-serif; margin: 16px 24px; color: #222222; background: #ffffff; }\n"
       "h1 { font-size: 20px; } h2 { font-size: 16px; margin: 20px 0 4px 0; }\n"
       "p { font-size: 13px; color: #444444; }\n"
       "svg { width: 100%; height: auto; display: block; }\n"
       "</style>\n</head>\n<body>\n";
  h += "<h1>sail-can plot: " + text::html_escape(page.title) + "</h1>\n<p>" + text::html_escape(page.summary) + "</p>\n";
  if (page.charts.empty()) h += "<p>No samples of the chosen signals in the log.</p>\n";
  for (const PlotChart& c : page.charts) {
    h += "<h2>" + text::html_escape(c.unit.empty() ? "(no unit)" : c.unit) + "</h2>\n";
    h += plot_chart_svg(c, page.duration_s);
  }
  return h + "</body>\n</html>\n";
}

}  // namespace sail::can
