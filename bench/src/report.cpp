#include "sail/bench/report.hpp"

#include <cmath>

namespace sail::bench {

namespace {

using nlohmann::json;

// Rounds for reading and makes NaN/inf null; the same double always gives the same text.
// `per_unit` is a power of ten held exactly, so the division gives the double nearest the
// decimal (6.2, not 6.2000000000000002).
json rounded(double x, double per_unit) {
  if (!std::isfinite(x)) return nullptr;
  const double r = std::round(x * per_unit) / per_unit;
  return r == 0 ? 0.0 : r;  // no "-0.0"
}

constexpr double kFigure = 1e4;    // s, m/s, m: to 0.0001
constexpr double kPercent = 1e2;   // %: to 0.01
constexpr double kFraction = 1e6;  // 0..1: to 0.000001

json stats_json(const DurationStats& st) {
  return json{{"count", st.count},
              {"min_s", rounded(st.min_s, kFigure)},
              {"max_s", rounded(st.max_s, kFigure)},
              {"mean_s", rounded(st.mean_s, kFigure)}};
}

// A start's figures: the durations from it and its lag to the ingestion.
json start_json(const StartStats& st) {
  json j = stats_json(st.duration);
  j["lag_min_s"] = rounded(st.lag.min_s, kFigure);
  j["lag_max_s"] = rounded(st.lag.max_s, kFigure);
  j["lag_mean_s"] = rounded(st.lag.mean_s, kFigure);
  return j;
}

json safety_json(const Safety& sf) {
  json j{{"collisions", sf.collisions_observed ? json(sf.collisions) : json(nullptr)},
         {"min_gap_m", rounded(sf.min_gap_m, kFigure)},
         {"min_time_gap_s", rounded(sf.min_time_gap_s, kFigure)},
         {"cbf_active_fraction", rounded(sf.cbf_active_fraction, kFraction)},
         {"cbf_violation_max_m", rounded(sf.cbf_violation_max_m, kFigure)},
         {"cbf_violation_max_fraction", rounded(sf.cbf_violation_max_fraction, kFraction)},
         {"cbf_violation_s", rounded(sf.cbf_violation_s, kFigure)}};
  if (sf.hazards > 0)
    j["hazard"] = json{{"count", sf.hazards},
                       {"t_s", rounded(sf.hazard_t_s, kFigure)},
                       {"gap_m", rounded(sf.hazard_gap_m, kFigure)},
                       {"v_mps", rounded(sf.hazard_v_mps, kFigure)},
                       {"lead_v_mps", rounded(sf.hazard_lead_v_mps, kFigure)},
                       {"avoid_min_gap_m", rounded(sf.avoid_min_gap_m, kFigure)},
                       {"avoidable", sf.avoidable()}};
  return j;
}

}  // namespace

std::map<int, double> gantry_mile_markers(const std::vector<Gantry>& gantries) {
  std::map<int, double> m;
  for (const Gantry& g : gantries) m[g.id] = g.mile_marker;
  return m;
}

json make_report_json(const RunInfo& run, const Analysis& a) {
  json events = json::array();
  for (const Event& e : a.events) {
    events.push_back(json{
        {"kind", std::string(to_string(e.kind))},
        {"t_s", rounded(e.t_s, kFigure)},
        {"from_mps", rounded(e.from_mps, kFigure)},
        {"to_mps", rounded(e.to_mps, kFigure)},
        {"duration_s", e.complete() ? rounded(e.duration_s, kFigure) : json(nullptr)},
        {"constrained", e.constrained},
        {"complete", e.complete()},
        {"end", std::string(to_string(e.end))},
        {"gantry", e.gantry == kNoGantry ? json(nullptr) : json(e.gantry)},
        {"reached_before_gantry", e.reached_before_gantry ? json(*e.reached_before_gantry) : json(nullptr)},
        {"t_gantry_s", rounded(e.t_gantry_s, kFigure)},
        {"t_feed_s", rounded(e.t_feed_s, kFigure)},
        {"trigger", e.trigger == EventTrigger::none ? json(nullptr) : json(std::string(to_string(e.trigger)))},
        {"duration_from_gantry_s", rounded(e.duration_from_gantry_s, kFigure)},
        {"duration_from_feed_s", rounded(e.duration_from_feed_s, kFigure)},
    });
  }
  json variability = json::array();
  for (const VariabilityRow& r : a.variability) {
    variability.push_back(json{
        {"segment", r.segment},
        {"samples", r.samples},
        {"pilot_mean_mps", rounded(r.pilot_mean_mps, kFigure)},
        {"pilot_std_mps", rounded(r.pilot_std_mps, kFigure)},
        {"ego_mean_mps", rounded(r.ego_mean_mps, kFigure)},
        {"ego_std_mps", rounded(r.ego_std_mps, kFigure)},
        {"reduction_pct", rounded(r.reduction_pct, kPercent)},
    });
  }
  return json{
      {"scenario", run.scenario},
      {"seed", run.seed},
      {"mode", run.mode},
      {"simulated_s", rounded(run.simulated_s, kFigure)},
      {"wall_s", rounded(run.wall_s, kFigure)},
      {"events", events},
      {"rise", stats_json(a.rise)},
      {"fall", stats_json(a.fall)},
      {"rise_from_gantry", start_json(a.rise_from_gantry)},
      {"fall_from_gantry", start_json(a.fall_from_gantry)},
      {"rise_from_feed", start_json(a.rise_from_feed)},
      {"fall_from_feed", start_json(a.fall_from_feed)},
      {"variability", variability},
      {"safety", safety_json(a.safety)},
      {"compliance", rounded(a.compliance, kFraction)},
      {"settle_tolerance_mps", rounded(a.tolerance_mps, kFigure)},
  };
}

namespace {

void lost_under(const json& a, const json& b, const std::string& path, std::vector<std::string>& out) {
  const bool gone = b.is_null();
  if (a.is_number()) {
    if (!b.is_number()) out.push_back(path);
  } else if (a.is_object()) {
    for (const auto& [key, value] : a.items())
      lost_under(value, b.is_object() && b.contains(key) ? b[key] : json(nullptr), path.empty() ? key : path + "." + key, out);
  } else if (a.is_array() && !a.empty()) {
    if (gone || !b.is_array() || b.empty()) {
      out.push_back(path);
      return;
    }
    for (std::size_t i = 0; i < a.size(); ++i)
      lost_under(a[i], i < b.size() ? b[i] : json(nullptr), path + "[" + std::to_string(i) + "]", out);
  }
}

}  // namespace

std::vector<std::string> figures_lost(const nlohmann::json& old_report, const nlohmann::json& rebuilt) {
  std::vector<std::string> out;
  lost_under(old_report, rebuilt, "", out);
  return out;
}

std::string report_json_text(const nlohmann::json& report) {
  // nlohmann::json objects are std::map: keys come out sorted, so equal JSON, equal bytes.
  return report.dump(2) + "\n";
}

}  // namespace sail::bench
