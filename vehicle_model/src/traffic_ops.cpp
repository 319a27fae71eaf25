#include "sail/vehicle_model/traffic_ops.hpp"
#include "small_sort.hpp"
#include "error_text.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <stdexcept>
#include <string>

namespace sail::vehicle_model {

namespace {

constexpr double kMpsPerMph = 0.44704;  // exact: 1609.344 m / 3600 s

[[noreturn]] void bad(const std::string& key, const std::string& expected, const std::string& got) {
  throw std::invalid_argument(key + ": expected " + expected + ", got " + got);
}

void check_sites(const std::string& key, const std::vector<Site>& sites) {
  std::set<int> ids;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    const std::string k = key + "[" + std::to_string(i) + "]";
    if (!std::isfinite(sites[i].s)) bad(k + ".s", "a finite route position in m", error_number(sites[i].s));
    if (!ids.insert(sites[i].id).second) bad(k + ".id", "a unique id", "a second " + std::to_string(sites[i].id));
  }
}

}  // namespace

void TaperRule::validate() const {
  const std::string k = "vsl.rule.";
  if (!(std::isfinite(aggregation_s) && aggregation_s > 0)) bad(k + "aggregation_s", "a number > 0", error_number(aggregation_s));
  const double ratio = posting_interval_s / aggregation_s;
  if (!(std::isfinite(posting_interval_s) && posting_interval_s > 0 && ratio >= 1 &&
        std::abs(ratio - std::round(ratio)) < 1e-9))
    bad(k + "posting_interval_s", "a whole multiple of aggregation_s " + error_number(aggregation_s), error_number(posting_interval_s));
  if (step_mph <= 0) bad(k + "step_mph", "an integer > 0", std::to_string(step_mph));
  if (min_mph <= 0 || min_mph % step_mph != 0)
    bad(k + "min_mph", "a positive multiple of step_mph " + std::to_string(step_mph), std::to_string(min_mph));
  if (max_mph < min_mph || max_mph % step_mph != 0)
    bad(k + "max_mph", "a multiple of step_mph >= min_mph " + std::to_string(min_mph), std::to_string(max_mph));
  if (max_upstream_step_mph < step_mph || max_upstream_step_mph % step_mph != 0)
    bad(k + "max_upstream_step_mph", "a positive multiple of step_mph " + std::to_string(step_mph),
        std::to_string(max_upstream_step_mph));
  if (!std::isfinite(no_action_mph)) bad(k + "no_action_mph", "a finite speed in mph", error_number(no_action_mph));
  if (!(std::isfinite(lookahead_m) && lookahead_m >= 0)) bad(k + "lookahead_m", "a distance >= 0 m", error_number(lookahead_m));
  if (!(std::isfinite(background_sample_s) && background_sample_s > 0 && background_sample_s <= aggregation_s))
    bad(k + "background_sample_s", "a period in (0, aggregation_s]", error_number(background_sample_s));
}

void TrafficOpsConfig::validate() const {
  check_sites("vsl.detectors", detectors);
  check_sites("vsl.gantries", gantries);
  rule.validate();
  if (mode != Mode::schedule) return;
  std::set<int> ids;
  for (const auto& g : gantries) ids.insert(g.id);
  for (std::size_t i = 0; i < schedule.size(); ++i) {
    const auto& e = schedule[i];
    const std::string k = "vsl.schedule[" + std::to_string(i) + "]";
    if (!(std::isfinite(e.t) && e.t >= 0)) bad(k + ".t", "a time >= 0 s", error_number(e.t));
    if (!ids.count(e.gantry_id)) bad(k + ".gantry_id", "one of the route's gantries", std::to_string(e.gantry_id));
    if (e.mph < rule.min_mph || e.mph > rule.max_mph || e.mph % rule.step_mph != 0)
      bad(k + ".mph",
          "a multiple of " + std::to_string(rule.step_mph) + " in " + std::to_string(rule.min_mph) + ".." +
              std::to_string(rule.max_mph),
          std::to_string(e.mph));
  }
}

std::vector<int> taper_postings(const TaperRule& rule, std::span<const Site> gantries, std::span<const Site> detectors,
                                std::span<const std::optional<double>> detector_speed_mps) {
  if (detector_speed_mps.size() != detectors.size())
    throw std::invalid_argument("taper_postings: " + std::to_string(detectors.size()) + " detectors but " +
                                std::to_string(detector_speed_mps.size()) + " speeds");
  const std::size_t n = gantries.size();
  std::vector<int> raw(n, rule.max_mph);
  for (std::size_t g = 0; g < n; ++g) {
    double slowest = std::numeric_limits<double>::infinity();
    for (std::size_t d = 0; d < detectors.size(); ++d) {
      const double ds = detectors[d].s - gantries[g].s;
      if (ds >= 0 && ds <= rule.lookahead_m && detector_speed_mps[d]) slowest = std::min(slowest, *detector_speed_mps[d]);
    }
    if (!std::isfinite(slowest)) continue;  // no data: nothing known to be wrong
    const double mph = slowest / kMpsPerMph;
    if (mph >= rule.no_action_mph) continue;
    // floor to the step; the epsilon keeps an exact 45.0 mph at 45 despite rounding
    const int stepped = static_cast<int>(std::floor(mph / rule.step_mph + 1e-9)) * rule.step_mph;
    raw[g] = std::clamp(stepped, rule.min_mph, rule.max_mph);
  }
  // Taper, from the most downstream gantry upstream.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return gantries[a].s < gantries[b].s; });
  std::vector<int> out = raw;
  for (std::size_t k = n; k-- > 1;) {
    const std::size_t down = order[k], up = order[k - 1];
    out[up] = std::min(out[up], out[down] + rule.max_upstream_step_mph);
  }
  return out;
}

TrafficOps::TrafficOps(TrafficOpsConfig config, const SpeedField* background)
    : config_(std::move(config)), background_(background) {
  config_.validate();
  const std::size_t nd = config_.detectors.size();
  detector_order_.resize(nd);
  std::iota(detector_order_.begin(), detector_order_.end(), std::size_t{0});
  std::stable_sort(detector_order_.begin(), detector_order_.end(),
                   [&](std::size_t a, std::size_t b) { return config_.detectors[a].s < config_.detectors[b].s; });
  for (std::size_t i : detector_order_) detector_s_sorted_.push_back(config_.detectors[i].s);
  sum_v_.assign(nd, 0.0);
  count_.assign(nd, 0);
  speeds_.resize(nd);
  latest_.resize(nd);
  for (std::size_t i = 0; i < nd; ++i) latest_[i].detector_id = config_.detectors[i].id;
  posted_.assign(config_.gantries.size(), config_.rule.max_mph);
  windows_per_posting_ = std::llround(config_.rule.posting_interval_s / config_.rule.aggregation_s);
  schedule_order_.resize(config_.schedule.size());
  std::iota(schedule_order_.begin(), schedule_order_.end(), std::size_t{0});
  std::stable_sort(schedule_order_.begin(), schedule_order_.end(),
                   [&](std::size_t a, std::size_t b) { return config_.schedule[a].t < config_.schedule[b].t; });
}

int TrafficOps::posted_mph(int gantry_id) const {
  for (std::size_t g = 0; g < config_.gantries.size(); ++g)
    if (config_.gantries[g].id == gantry_id) return posted_[g];
  throw std::out_of_range("TrafficOps::posted_mph: unknown gantry " + std::to_string(gantry_id));
}

void TrafficOps::step(double t, std::span<const Vehicle> vehicles, PostingSink& sink) {
  if (!std::isfinite(t) || (started_ && t < t_prev_))
    throw std::invalid_argument("TrafficOps::step: expected a time >= the previous " + error_number(t_prev_) + " s, got " + error_number(t));
  crossings_.clear();
  for (const Vehicle& veh : vehicles) {
    if (veh.id < 0) continue;  // untracked
    const auto id = static_cast<std::size_t>(veh.id);
    if (id >= prev_.size()) prev_.resize(id + 1);
    Prev& p = prev_[id];
    const std::size_t n_det = detector_s_sorted_.size();
    std::size_t k = p.next_detector;
    if (!(p.seen && veh.s >= p.s)) {
      // First sight (or a move back): search; afterwards k is the first detector beyond p.s.
      k = static_cast<std::size_t>(std::upper_bound(detector_s_sorted_.begin(), detector_s_sorted_.end(), veh.s) -
                                   detector_s_sorted_.begin());
    } else {
      if (started_ && veh.s > p.s) {
        for (; k < n_det && detector_s_sorted_[k] <= veh.s; ++k) {
          const double f = (detector_s_sorted_[k] - p.s) / (veh.s - p.s);
          crossings_.push_back({t_prev_ + f * (t - t_prev_), detector_order_[k], p.v + f * (veh.v - p.v)});
        }
      } else {
        for (; k < n_det && detector_s_sorted_[k] <= veh.s; ++k) {}
      }
    }
    p = {veh.s, veh.v, true, k};
  }
  small_stable_sort(crossings_.begin(), crossings_.end(), [](const Crossing& a, const Crossing& b) { return a.t < b.t; });

  const double agg = config_.rule.aggregation_s;
  std::size_t ci = 0;
  auto add_until = [&](double t_end) {
    for (; ci < crossings_.size() && crossings_[ci].t < t_end; ++ci) {
      sum_v_[crossings_[ci].detector] += crossings_[ci].v;
      ++count_[crossings_[ci].detector];
    }
  };
  while (t >= static_cast<double>(window_ + 1) * agg) {
    add_until(static_cast<double>(window_ + 1) * agg);
    close_window(window_, sink);
    ++window_;
  }
  add_until(std::numeric_limits<double>::infinity());

  if (config_.mode == TrafficOpsConfig::Mode::schedule) {
    for (; schedule_next_ < schedule_order_.size(); ++schedule_next_) {
      const auto& e = config_.schedule[schedule_order_[schedule_next_]];
      if (e.t > t) break;
      for (std::size_t g = 0; g < config_.gantries.size(); ++g)
        if (config_.gantries[g].id == e.gantry_id) posted_[g] = e.mph;
      sink.post({e.t, e.gantry_id, e.mph});
    }
  }
  t_prev_ = t;
  started_ = true;
}

void TrafficOps::close_window(std::int64_t window, PostingSink& sink) {
  const auto& rule = config_.rule;
  const double t_begin = static_cast<double>(window) * rule.aggregation_s;
  const double t_end = static_cast<double>(window + 1) * rule.aggregation_s;
  const auto samples = std::max<std::int64_t>(1, std::llround(rule.aggregation_s / rule.background_sample_s));
  for (std::size_t i = 0; i < config_.detectors.size(); ++i) {
    DetectorReading& r = latest_[i];
    r.t_end = t_end;
    r.count = count_[i];
    r.from_background = false;
    r.mean_speed_mps.reset();
    if (count_[i] > 0) {
      r.mean_speed_mps = sum_v_[i] / count_[i];
    } else if (background_) {
      double sum = 0;
      for (std::int64_t j = 0; j < samples; ++j)
        sum += background_->speed_mps(config_.detectors[i].s,
                                      t_begin + (static_cast<double>(j) + 0.5) * rule.aggregation_s / static_cast<double>(samples));
      r.mean_speed_mps = sum / static_cast<double>(samples);
      r.from_background = true;
    }
    sum_v_[i] = 0;
    count_[i] = 0;
    speeds_[i] = r.mean_speed_mps;
  }
  if (config_.mode != TrafficOpsConfig::Mode::rule || (window + 1) % windows_per_posting_ != 0) return;
  const auto limits = taper_postings(rule, config_.gantries, config_.detectors, speeds_);
  for (std::size_t g = 0; g < limits.size(); ++g) {
    if (limits[g] == posted_[g]) continue;
    posted_[g] = limits[g];
    sink.post({t_end, config_.gantries[g].id, limits[g]});
  }
}

}  // namespace sail::vehicle_model
