// What `sail-can plot` draws (as `cantools plot` does): the signals chosen by glob
// patterns, their samples decimated per pixel column, one chart per unit, as one
// self-contained HTML page of inline SVG (no script, no URL, nothing fetched). Pure: the
// program reads the log and writes the page.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sail/can/codec.hpp"
#include "sail/can/frame.hpp"

namespace sail::can {

struct PlotSignal {
  std::size_t message = 0;  // index into Codec::messages()
  std::size_t signal = 0;   // index into that message's signals
  std::string name;         // "MESSAGE.SIGNAL"
  std::string unit;
};

// The signals the patterns choose, in the order of the patterns and, within one, of the
// database; each once. A pattern with a '.' is matched against "MESSAGE.SIGNAL", one
// without against the signal's name alone ("SPEED" is every signal named SPEED,
// "SPEED.*" every signal of SPEED). No patterns: every signal. Throws
// std::invalid_argument naming a pattern that matches no signal ("signal pattern 'X*'
// matches no signal name", "... matches no MESSAGE.SIGNAL").
std::vector<PlotSignal> select_signals(const Codec& codec, const std::vector<std::string>& patterns);

// The selection's units in order of first appearance, each with the positions (into
// `signals`) of its signals; signals without a unit share the chart of unit "".
struct UnitGroup {
  std::string unit;
  std::vector<std::size_t> members;
};
std::vector<UnitGroup> group_by_unit(const std::vector<PlotSignal>& signals);

struct PlotPoint {
  double t = 0, v = 0;
  friend bool operator==(const PlotPoint&, const PlotPoint&) = default;
};

// A series decimated while it is read, in memory bounded by `columns`: time from 0 is cut
// into buckets of equal width, each keeping its smallest and largest value with their
// times; when a sample lands past the last bucket the width doubles and
// neighbouring buckets merge, so whatever the log's length the series ends with between
// columns / 2 and `columns` buckets over its span: one or two per pixel column of a chart
// `columns` pixels wide. Every extreme survives (each bucket's min and max are samples),
// steps and spikes included.
class MinMaxSeries {
 public:
  explicit MinMaxSeries(std::size_t columns = 1000, double initial_width_s = 1e-3);
  // A sample at t seconds (t < 0 counts as 0); NaN and infinite values are skipped.
  void add(double t, double v);
  // Per bucket its minimum and maximum in time order (one point when they coincide).
  std::vector<PlotPoint> points() const;
  std::uint64_t samples() const { return samples_; }
  double bucket_width() const { return width_; }
  bool empty() const { return samples_ == 0; }
  double min() const { return min_; }
  double max() const { return max_; }

 private:
  struct Bucket {
    bool used = false;
    PlotPoint lo, hi;
  };
  std::size_t columns_;
  double width_;
  std::vector<Bucket> buckets_;
  std::uint64_t samples_ = 0;
  double min_ = 0, max_ = 0;
};

// The page: a title, a line saying what it shows, one chart per unit group.
struct PlotSeries {
  std::string label;  // "MESSAGE.SIGNAL"
  MinMaxSeries data;
};
struct PlotChart {
  std::string unit;
  std::vector<PlotSeries> series;
};
struct PlotPage {
  std::string title;    // the log's name
  std::string summary;  // "947 frames over 18.9 s; 3 signals"
  double duration_s = 0;  // the time axis runs 0..duration_s
  std::vector<PlotChart> charts;
};
// The chart's SVG coordinate width (its viewBox; the page scales it to its own width) and
// the plot area inside it: the columns a MinMaxSeries should keep.
inline constexpr int kPlotWidth = 1200;
inline constexpr int kPlotColumns = kPlotWidth - 70 - 20;

// Reads frames into the selected signals' series (time in seconds from the first frame).
class PlotBuilder {
 public:
  PlotBuilder(const Codec& codec, std::vector<PlotSignal> signals, std::size_t columns = kPlotColumns);
  void add(const Frame& f);
  std::uint64_t frames() const { return frames_; }
  const std::vector<PlotSignal>& signals() const { return signals_; }
  const MinMaxSeries& series(std::size_t i) const { return series_[i]; }
  // The page, one chart per unit of the signals that have samples (`keep_empty`: of all).
  PlotPage page(const std::string& title, bool keep_empty = false) const;

 private:
  const Codec* codec_;
  std::vector<PlotSignal> signals_;
  std::vector<MinMaxSeries> series_;
  std::vector<std::vector<std::size_t>> of_message_;  // per codec message: its selected signals
  std::vector<double> values_;
  std::vector<std::uint8_t> active_;
  std::uint64_t frames_ = 0;
  std::int64_t t0_ns_ = 0, last_ns_ = 0;
};

// The page as HTML: one <svg> per chart (viewBox kPlotWidth wide, drawn at 100% of the
// page's width), its signals' legend at the top, time in seconds along the bottom and the
// unit up the side.
std::string make_plot_html(const PlotPage& page);

}  // namespace sail::can
