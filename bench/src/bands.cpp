// CI bands: which figures of report.json must stay where, per scenario.
//
// Bands file (bench/bands.json):
//   "settle_tolerance_mps": X   the rise/fall tolerance the durations were written for
//       (default 0.5 m/s); a report measured to another one fails every scenario
//   "loosened":  {"modes": ["processes", "vm", "hil"], "duration_factor": F}
//       for reports whose "mode" is listed, duration ranges [lo, hi] become [lo/F, hi*F]
//       and mean tolerances are multiplied by F: real-time runs add scheduling noise.
//   "scenarios": {NAME: {...}}, each with any of
//     "rise" / "fall": {
//        "count_min": N, "count_max": N         over counted events (complete, unconstrained)
//        "duration_s": [lo, hi]                 every counted event of the kind
//        "mean_s": {"target": T, "tolerance_pct": P}   the kind's mean_s within T +- P%
//        "steps": [{"step_mps": D, "tolerance_mps": d (default 0.3), "count_min": N,
//                   "duration_s": [lo, hi]}]     counted events whose |to - from| is D +- d
//     }
//     "variability": {"ego_below_pilot_every_segment": true}   reduction_pct > 0 in every row
//     "safety": {"collisions_max": N, "min_time_gap_s_above": X, "min_gap_m_above": X}
//     "target_before_gantry": true   no counted event has reached_before_gantry false
// Anything else in the file is ignored (room for "about" notes).
//
// A band handed a figure it cannot judge fails with "cannot judge", never passes: a null
// minimum gap (no lead gap in the report: no lead seen, or no plant log), any safety band
// when the caller says the report cannot show safety (BandsContext), a duration range over
// zero counted events without a count_min to say whether none is fine, and a scenario
// entry with no band at all.
#include "sail/bench/bands.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "sail/bench/analysis.hpp"
#include "sail/text/number.hpp"

namespace sail::bench {

namespace {

using nlohmann::json;

// Short decimal for messages: up to four decimals, trailing zeros dropped (12.5, 3, 4.347).
std::string fmt(double x) { return text::trimmed_fixed(x, 4); }

std::string fmt(const json& v) {
  if (v.is_number()) return fmt(v.get<double>());
  return v.dump();
}

struct Checker {
  const std::string& scenario;
  const json& report;
  const BandsContext& context;
  double factor = 1.0;  // loosening of duration ranges and mean tolerances
  std::vector<BandFailure> failures;
  int bands = 0;  // bands looked at: none at all judges nothing

  void fail(const std::string& figure, const std::string& what) {
    failures.push_back(BandFailure{scenario + " " + figure, scenario + ": " + what});
  }
  void cannot_judge(const std::string& figure, const std::string& what) { fail(figure, "cannot judge " + what); }

  // A bands entry that is not what the format says: the file is wrong, say where.
  void bad_band(const std::string& where, const std::string& expected) {
    failures.push_back(BandFailure{"bands", "bands: scenarios." + scenario + "." + where + ": expected " + expected});
  }

  std::optional<double> number(const json& band, const std::string& key, const std::string& where) {
    if (!band.contains(key)) return std::nullopt;
    if (!band[key].is_number()) {
      bad_band(where + "." + key, "a number");
      return std::nullopt;
    }
    return band[key].get<double>();
  }

  std::optional<std::pair<double, double>> range(const json& band, const std::string& key, const std::string& where) {
    if (!band.contains(key)) return std::nullopt;
    const json& r = band[key];
    if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number() || r[0].get<double>() > r[1].get<double>()) {
      bad_band(where + "." + key, "[lo, hi] with lo <= hi");
      return std::nullopt;
    }
    return std::pair{r[0].get<double>() / factor, r[1].get<double>() * factor};
  }

  // The report's field, or a failure saying it is missing.
  const json* field(const json& parent, const std::string& key, const std::string& path) {
    if (!parent.is_object() || !parent.contains(key)) {
      fail(path, "report has no " + path);
      return nullptr;
    }
    return &parent[key];
  }

  static std::string describe(const json& e) {
    const double from = e.value("from_mps", 0.0), to = e.value("to_mps", 0.0);
    return e.value("kind", std::string("event")) + " at t_s " + fmt(e.value("t_s", 0.0)) + " (" + fmt(from) + " -> " +
           fmt(to) + " m/s)";
  }

  static bool counted(const json& e) {
    return e.value("complete", false) && !e.value("constrained", true) && e.contains("duration_s") &&
           e["duration_s"].is_number();
  }

  std::vector<json> counted_events(const std::string& kind) {
    std::vector<json> out;
    const json* events = field(report, "events", "events");
    if (!events) return out;
    for (const json& e : *events)
      if (e.value("kind", std::string()) == kind && counted(e)) out.push_back(e);
    return out;
  }

  // Every event in [lo, hi]. Over no event at all that says nothing, unless the band also
  // says how many there must be (a count_min of 0 allows none).
  void check_durations(const std::vector<json>& events, const std::pair<double, double>& r, const std::string& figure,
                       bool counted_elsewhere, const std::string& what) {
    ++bands;
    if (events.empty() && !counted_elsewhere)
      return cannot_judge(figure, figure + ": no counted " + what + ", band [" + fmt(r.first) + ", " + fmt(r.second) +
                                      "] (a count_min says how many there must be)");
    for (const json& e : events) {
      const double d = e["duration_s"].get<double>();
      if (d < r.first || d > r.second)
        fail(figure, describe(e) + ": duration_s = " + fmt(d) + ", band [" + fmt(r.first) + ", " + fmt(r.second) + "]");
    }
  }

  void check_kind(const std::string& kind, const json& band) {
    if (!band.is_object()) return bad_band(kind, "an object");
    const json* stats = field(report, kind, kind);
    if (!stats) return;
    const std::vector<json> events = counted_events(kind);
    if (const auto min = number(band, "count_min", kind)) {
      ++bands;
      if (const json* count = field(*stats, "count", kind + ".count"); count && !(count->is_number() && count->get<double>() >= *min))
        fail(kind + ".count", kind + ".count = " + fmt(*count) + ", band >= " + fmt(*min));
    }
    if (const auto max = number(band, "count_max", kind)) {
      ++bands;
      if (const json* count = field(*stats, "count", kind + ".count"); count && !(count->is_number() && count->get<double>() <= *max))
        fail(kind + ".count", kind + ".count = " + fmt(*count) + ", band <= " + fmt(*max));
    }
    if (const auto r = range(band, "duration_s", kind))
      check_durations(events, *r, kind + ".duration_s", band.contains("count_min"), kind);
    if (band.contains("mean_s")) {
      ++bands;
      const json& m = band["mean_s"];
      if (!m.is_object() || !m.contains("target") || !m["target"].is_number() || !m.contains("tolerance_pct") ||
          !m["tolerance_pct"].is_number()) {
        bad_band(kind + ".mean_s", "{\"target\": seconds, \"tolerance_pct\": percent}");
      } else if (const json* mean = field(*stats, "mean_s", kind + ".mean_s")) {
        const double target = m["target"].get<double>(), pct = m["tolerance_pct"].get<double>() * factor;
        const double lo = target * (1 - pct / 100), hi = target * (1 + pct / 100);
        const std::string band_text = "band " + fmt(target) + " +- " + fmt(pct) + "% = [" + fmt(lo) + ", " + fmt(hi) + "]";
        if (!mean->is_number())
          fail(kind + ".mean_s", kind + ".mean_s = null (no counted " + kind + "), " + band_text);
        else if (mean->get<double>() < lo || mean->get<double>() > hi)
          fail(kind + ".mean_s", kind + ".mean_s = " + fmt(*mean) + ", " + band_text);
      }
    }
    if (band.contains("steps")) {
      if (!band["steps"].is_array()) return bad_band(kind + ".steps", "a list");
      for (std::size_t i = 0; i < band["steps"].size(); ++i) {
        const json& st = band["steps"][i];
        const std::string where = kind + ".steps[" + std::to_string(i) + "]";
        const auto step = st.is_object() ? number(st, "step_mps", where) : std::nullopt;
        if (!step) {
          bad_band(where + ".step_mps", "a step size in m/s");
          continue;
        }
        const double tol = number(st, "tolerance_mps", where).value_or(0.3);
        std::vector<json> matching;
        for (const json& e : events)
          if (std::fabs(std::fabs(e.value("to_mps", 0.0) - e.value("from_mps", 0.0)) - *step) <= tol) matching.push_back(e);
        const std::string figure = kind + " of " + fmt(*step) + " m/s";
        const auto min = number(st, "count_min", where);
        if (min) ++bands;
        if (min && static_cast<double>(matching.size()) < *min)
          fail(figure + ".count", figure + ".count = " + std::to_string(matching.size()) + ", band >= " + fmt(*min));
        if (const auto r = range(st, "duration_s", where))
          check_durations(matching, *r, figure + ".duration_s", min.has_value(), kind + " of that step");
      }
    }
  }

  void check_variability(const json& band) {
    if (!band.is_object()) return bad_band("variability", "an object");
    if (!band.value("ego_below_pilot_every_segment", false)) return;
    ++bands;
    const json* rows = field(report, "variability", "variability");
    if (!rows) return;
    if (!rows->is_array() || rows->empty()) return fail("variability", "variability has no segment, band: ego below pilot in every segment");
    for (const json& row : *rows) {
      const std::string seg = row.value("segment", std::string("?"));
      const json r = row.contains("reduction_pct") ? row["reduction_pct"] : json(nullptr);
      if (!r.is_number() || r.get<double>() <= 0)
        fail("variability[" + seg + "].reduction_pct",
             "variability[" + seg + "].reduction_pct = " + fmt(r) + ", band > 0 (ego speed varies less than the pilot's)");
    }
  }

  void check_safety(const json& band) {
    if (!band.is_object()) return bad_band("safety", "an object");
    const json* sf = field(report, "safety", "safety");
    if (!sf) return;
    const std::string& unseen = context.safety_not_observed;
    if (const auto max = number(band, "collisions_max", "safety")) {
      ++bands;
      if (!unseen.empty())
        cannot_judge("safety.collisions", "safety.collisions: " + unseen + ", band <= " + fmt(*max));
      else if (const json* c = field(*sf, "collisions", "safety.collisions"); c && !(c->is_number() && c->get<double>() <= *max))
        fail("safety.collisions", "safety.collisions = " + fmt(*c) + ", band <= " + fmt(*max));
    }
    for (const auto& [key, name] : {std::pair{"min_time_gap_s_above", "min_time_gap_s"}, std::pair{"min_gap_m_above", "min_gap_m"}}) {
      const auto above = number(band, key, "safety");
      if (!above) continue;
      ++bands;
      const std::string figure = std::string("safety.") + name;
      if (!unseen.empty()) {
        cannot_judge(figure, figure + ": " + unseen + ", band > " + fmt(*above));
        continue;
      }
      const json* v = field(*sf, name, figure);
      if (!v) continue;
      if (!v->is_number())
        cannot_judge(figure, figure + " = " + fmt(*v) + " (no lead gap in the report), band > " + fmt(*above));
      else if (v->get<double>() <= *above)
        fail(figure, figure + " = " + fmt(*v) + ", band > " + fmt(*above));
    }
  }

  void check_gantry() {
    ++bands;
    const json* events = field(report, "events", "events");
    if (!events) return;
    for (const json& e : *events) {
      if (!counted(e) || !e.contains("reached_before_gantry") || !e["reached_before_gantry"].is_boolean()) continue;
      if (!e["reached_before_gantry"].get<bool>())
        fail("target_before_gantry", describe(e) + " at gantry " + fmt(e.value("gantry", json(nullptr))) +
                                         ": reached_before_gantry = false, band true");
    }
  }
};

}  // namespace

double bands_settle_tolerance(const json& bands, const std::string& where) {
  if (!bands.is_object() || !bands.contains("settle_tolerance_mps")) return kDefaultSettleTolerance;
  const json& t = bands["settle_tolerance_mps"];
  if (!t.is_number()) throw std::invalid_argument(where + ": settle_tolerance_mps: must be a speed above 0 m/s, got " + t.dump());
  check_settle_tolerance(t.get<double>(), where + ": settle_tolerance_mps");
  return t.get<double>();
}

std::vector<BandFailure> check_bands(const json& bands, const std::string& scenario, const json& report,
                                     const BandsContext& context) {
  Checker c{scenario, report, context, 1.0, {}};
  if (!bands.is_object() || !bands.contains("scenarios") || !bands["scenarios"].is_object())
    return {BandFailure{"bands", "bands: expected an object with \"scenarios\""}};
  if (!bands["scenarios"].contains(scenario))
    return {BandFailure{scenario + " scenario", scenario + ": no bands for this scenario in the bands file"}};
  const json& sb = bands["scenarios"][scenario];
  if (!sb.is_object()) return {BandFailure{"bands", "bands: scenarios." + scenario + ": expected an object"}};

  const std::string mode = report.is_object() ? report.value("mode", std::string()) : std::string();
  if (bands.contains("loosened")) {
    const json& l = bands["loosened"];
    const bool listed = l.is_object() && l.contains("modes") && l["modes"].is_array() &&
                        std::find(l["modes"].begin(), l["modes"].end(), json(mode)) != l["modes"].end();
    if (listed) {
      if (!l.contains("duration_factor") || !l["duration_factor"].is_number() || l["duration_factor"].get<double>() < 1)
        return {BandFailure{"bands", "bands: loosened.duration_factor: expected a number >= 1"}};
      c.factor = l["duration_factor"].get<double>();
    }
  }
  if (report.is_object() && report.contains("scenario") && report["scenario"] != scenario)
    c.fail("scenario", "report is for scenario " + fmt(report["scenario"]));
  // Durations to another tolerance are other figures: never compare them with these bands.
  // (A report without the key predates it and was measured to the fixed 0.5 m/s.)
  double want = kDefaultSettleTolerance;
  try {
    want = bands_settle_tolerance(bands, "bands");
  } catch (const std::invalid_argument& e) {
    return {BandFailure{"bands", e.what()}};
  }
  const json got = report.is_object() ? report.value("settle_tolerance_mps", json(kDefaultSettleTolerance)) : json();
  if (got.is_number() && std::fabs(got.get<double>() - want) > 1e-9)
    c.fail("settle_tolerance_mps", "report measured rise/fall to within " + fmt(got) + " m/s of v_gr, the bands to " +
                                       fmt(want) + " m/s (rerun with --settle-tolerance " + fmt(want) + ")");
  try {
    for (const char* kind : {"rise", "fall"})
      if (sb.contains(kind)) c.check_kind(kind, sb[kind]);
    if (sb.contains("variability")) c.check_variability(sb["variability"]);
    if (sb.contains("safety")) c.check_safety(sb["safety"]);
    if (sb.value("target_before_gantry", false)) c.check_gantry();
  } catch (const nlohmann::json::exception& e) {
    // A field of the wrong type (say a null from_mps): the report is not make_report_json's.
    c.fail("report", std::string("report does not have make_report_json's layout: ") + e.what());
  }
  if (c.bands == 0 && c.failures.empty())
    c.cannot_judge("bands", "anything: scenarios." + scenario + " in the bands file has no band (nothing would be checked)");
  return c.failures;
}

}  // namespace sail::bench
