#include "sail/bench/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace sail::bench {

namespace {

// Below this the pilot's speed is constant up to rounding (a cruise-controlled or free-flow
// pilot): there is no variability to reduce, and dividing by it gives absurd percentages.
constexpr double kMinPilotCv = 1e-6;

bool is_active(const Sample& s) { return s.engaged && s.in_corridor && std::isfinite(s.v_gr); }

// +1 when mile markers grow along the run (eastbound), -1 when they fall (westbound, the
// paper's direction, also taken when the series does not move).
double travel_direction(const std::vector<Sample>& samples) {
  double first = kNaN, last = kNaN;
  for (const Sample& s : samples) {
    if (!std::isfinite(s.mile_marker)) continue;
    if (std::isnan(first)) first = s.mile_marker;
    last = s.mile_marker;
  }
  if (std::isnan(first) || last == first) return -1.0;
  return last > first ? 1.0 : -1.0;
}

std::string segment_name(double from_mm, double to_mm) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "mm %.2f-%.2f", from_mm, to_mm);
  return buf;
}

bool in_segment(double mm, const Segment& seg) {
  const double lo = std::min(seg.from_mm, seg.to_mm), hi = std::max(seg.from_mm, seg.to_mm);
  return mm >= lo && mm <= hi;
}

struct MeanStd {
  double mean = kNaN, std = kNaN;
};

// Population mean and standard deviation, two passes (no cancellation at highway speeds).
MeanStd mean_std(const std::vector<double>& xs) {
  MeanStd r;
  if (xs.empty()) return r;
  double sum = 0;
  for (double x : xs) sum += x;
  r.mean = sum / static_cast<double>(xs.size());
  double sq = 0;
  for (double x : xs) sq += (x - r.mean) * (x - r.mean);
  r.std = std::sqrt(sq / static_cast<double>(xs.size()));
  return r;
}

}  // namespace

std::string_view to_string(EventKind k) noexcept { return k == EventKind::rise ? "rise" : "fall"; }

std::string_view to_string(EventEnd e) noexcept {
  switch (e) {
    case EventEnd::reached: return "reached";
    case EventEnd::superseded: return "superseded";
    case EventEnd::interrupted: return "interrupted";
    case EventEnd::run_ended: return "run_ended";
    case EventEnd::already_within: return "already_within";
  }
  return "run_ended";
}

std::string_view to_string(EventTrigger t) noexcept {
  switch (t) {
    case EventTrigger::none: return "none";
    case EventTrigger::gantry: return "gantry";
    case EventTrigger::feed: return "feed";
  }
  return "none";
}

std::vector<Event> find_events(const std::vector<Sample>& samples, const AnalysisConfig& cfg) {
  std::vector<Event> events;
  const double dir = travel_direction(samples);
  bool have_reference = false;
  double reference = 0;
  bool open = false;  // events.back() is still running
  double start_mm = kNaN;

  const auto close = [&](EventEnd how, const Sample& s) {
    Event& e = events.back();
    e.end = how;
    e.t_end_s = s.t_s;
    if (how == EventEnd::reached) e.duration_s = s.t_s - e.t_s;
    const auto gantry_mm = cfg.gantry_mile_markers.find(e.gantry);
    if (gantry_mm != cfg.gantry_mile_markers.end() && std::isfinite(start_mm) &&
        (gantry_mm->second - start_mm) * dir > 0) {
      // Still ahead at the start: reached before it when, at the end, it is not behind.
      e.reached_before_gantry = (how == EventEnd::reached || how == EventEnd::already_within) &&
                                std::isfinite(s.mile_marker) &&
                                (gantry_mm->second - s.mile_marker) * dir >= 0;
    }
    open = false;
  };

  for (const Sample& s : samples) {
    if (!is_active(s)) {
      if (open) {
        if (s.cbf_active || s.driver_intervened) events.back().constrained = true;
        close(EventEnd::interrupted, s);
      }
      have_reference = false;
      continue;
    }
    if (!have_reference) {
      have_reference = true;
      reference = s.v_gr;
      continue;
    }
    bool started = false;
    if (std::fabs(s.v_gr - reference) >= cfg.change_epsilon_mps) {
      if (open) close(EventEnd::superseded, s);
      started = true;
      Event e;
      e.kind = s.v_gr > reference ? EventKind::rise : EventKind::fall;
      e.t_s = s.t_s;
      e.from_mps = reference;
      e.to_mps = s.v_gr;
      e.v_start_mps = s.v;
      e.gantry = s.gantry;
      events.push_back(e);
      start_mm = s.mile_marker;
      open = true;
      reference = s.v_gr;
    }
    if (open) {
      Event& e = events.back();
      if (s.cbf_active || s.driver_intervened) e.constrained = true;
      if (std::isfinite(s.v) && std::fabs(s.v - e.to_mps) <= cfg.tolerance_mps)
        close(started ? EventEnd::already_within : EventEnd::reached, s);
    }
  }
  // Events still open at the end keep EventEnd::run_ended; "ahead of the gantry" events
  // that never completed did not reach the speed before it.
  if (open) {
    Event& e = events.back();
    const auto gantry_mm = cfg.gantry_mile_markers.find(e.gantry);
    if (gantry_mm != cfg.gantry_mile_markers.end() && std::isfinite(start_mm) &&
        (gantry_mm->second - start_mm) * dir > 0)
      e.reached_before_gantry = false;
  }
  return events;
}

DurationStats duration_stats(const std::vector<Event>& events, EventKind kind) {
  DurationStats st;
  double sum = 0;
  for (const Event& e : events) {
    if (e.kind != kind || !e.counted()) continue;
    if (st.count == 0) {
      st.min_s = st.max_s = e.duration_s;
    } else {
      st.min_s = std::min(st.min_s, e.duration_s);
      st.max_s = std::max(st.max_s, e.duration_s);
    }
    sum += e.duration_s;
    ++st.count;
  }
  if (st.count > 0) st.mean_s = sum / st.count;
  return st;
}

namespace {

// Min, max and mean of a list (count 0: NaN).
DurationStats stats_of(const std::vector<double>& xs) {
  DurationStats st;
  double sum = 0;
  for (double x : xs) {
    st.min_s = st.count == 0 ? x : std::min(st.min_s, x);
    st.max_s = st.count == 0 ? x : std::max(st.max_s, x);
    sum += x;
    ++st.count;
  }
  if (st.count > 0) st.mean_s = sum / st.count;
  return st;
}

// When the ego's mile marker first passes `mm` in the travel direction, interpolated
// between the two samples around it; NaN when it never does or was past it at the start.
double crossing_time(const std::vector<Sample>& samples, double mm, double dir) {
  const Sample* prev = nullptr;
  for (const Sample& s : samples) {
    if (!std::isfinite(s.mile_marker)) continue;
    if ((s.mile_marker - mm) * dir >= 0) {
      if (!prev) return kNaN;
      const double span = s.mile_marker - prev->mile_marker;
      const double f = span != 0 ? (mm - prev->mile_marker) / span : 1.0;
      return prev->t_s + std::clamp(f, 0.0, 1.0) * (s.t_s - prev->t_s);
    }
    prev = &s;
  }
  return kNaN;
}

constexpr double kMpsPerMph = 1609.344 / 3600.0;

}  // namespace

void find_event_starts(std::vector<Event>& events, const std::vector<Sample>& samples, const AnalysisConfig& cfg) {
  const double dir = travel_direction(samples);
  std::map<int, double> crossings;  // gantry -> time, computed once each
  for (Event& e : events) {
    e.t_gantry_s = e.t_feed_s = e.duration_from_gantry_s = e.duration_from_feed_s = kNaN;
    e.trigger = EventTrigger::none;
    if (e.gantry == kNoGantry) continue;
    const auto g = cfg.gantry_mile_markers.find(e.gantry);
    if (g != cfg.gantry_mile_markers.end()) {
      auto c = crossings.find(e.gantry);
      if (c == crossings.end())
        c = crossings.emplace(e.gantry, crossing_time(samples, g->second - dir * cfg.gantry_threshold_mi, dir)).first;
      e.t_gantry_s = c->second;
    }
    // The gantry's postings up to the ingestion; the last one of the new speed, then back
    // over the ones before it that posted the same speed (a repeat changes nothing).
    std::vector<const FeedPosting*> mine;
    for (const FeedPosting& p : cfg.postings)
      if (p.gantry == e.gantry && p.t_s <= e.t_s + 1e-9) mine.push_back(&p);
    bool matched = false;
    for (std::size_t k = mine.size(); k-- > 0;) {
      if (std::fabs(mine[k]->mph * kMpsPerMph - e.to_mps) > 0.01) continue;
      std::size_t first = k;
      while (first > 0 && mine[first - 1]->mph == mine[k]->mph) --first;
      e.t_feed_s = mine[first]->t_s;
      matched = true;
      break;
    }
    // The default limit (no posting yet) was in the feed before the run: the crossing
    // decides. A posting of another speed: the new v_gr is not the feed's (driver fallback).
    if (matched && (!std::isfinite(e.t_gantry_s) || e.t_feed_s > e.t_gantry_s)) e.trigger = EventTrigger::feed;
    else if (std::isfinite(e.t_gantry_s) && (matched || mine.empty())) e.trigger = EventTrigger::gantry;
    if (!e.complete()) continue;
    if (e.trigger == EventTrigger::gantry) e.duration_from_gantry_s = e.t_end_s - e.t_gantry_s;
    if (e.trigger == EventTrigger::feed) e.duration_from_feed_s = e.t_end_s - e.t_feed_s;
  }
}

StartStats start_stats(const std::vector<Event>& events, EventKind kind, EventTrigger trigger) {
  std::vector<double> durations, lags;
  for (const Event& e : events) {
    if (e.kind != kind || !e.counted() || e.trigger != trigger) continue;
    const double start = trigger == EventTrigger::gantry ? e.t_gantry_s : e.t_feed_s;
    durations.push_back(e.t_end_s - start);
    lags.push_back(e.t_s - start);
  }
  return StartStats{stats_of(durations), stats_of(lags)};
}

std::vector<Segment> default_segments(const std::vector<Sample>& samples) {
  double lo = kNaN, hi = kNaN;
  for (const Sample& s : samples) {
    if (!std::isfinite(s.mile_marker)) continue;
    lo = std::isnan(lo) ? s.mile_marker : std::min(lo, s.mile_marker);
    hi = std::isnan(hi) ? s.mile_marker : std::max(hi, s.mile_marker);
  }
  if (std::isnan(lo)) return {};
  const double dir = travel_direction(samples);
  const double from = dir < 0 ? hi : lo;
  const double step = (dir < 0 ? lo - hi : hi - lo) / 3.0;
  std::vector<Segment> segs;
  for (int k = 0; k < 3; ++k) {
    Segment seg;
    seg.from_mm = from + step * k;
    // The last end is the span's end exactly, so rounding leaves no sample out.
    seg.to_mm = k == 2 ? (dir < 0 ? lo : hi) : from + step * (k + 1);
    seg.name = segment_name(seg.from_mm, seg.to_mm);
    segs.push_back(seg);
  }
  return segs;
}

std::vector<VariabilityRow> variability(const std::vector<Sample>& samples, const std::vector<Segment>& segments) {
  std::vector<std::vector<double>> pilot(segments.size()), ego(segments.size());
  for (const Sample& s : samples) {
    if (!std::isfinite(s.mile_marker) || !std::isfinite(s.v) || !std::isfinite(s.pilot_v)) continue;
    for (std::size_t k = 0; k < segments.size(); ++k) {
      if (in_segment(s.mile_marker, segments[k])) {
        pilot[k].push_back(s.pilot_v);
        ego[k].push_back(s.v);
        break;
      }
    }
  }
  std::vector<VariabilityRow> rows;
  for (std::size_t k = 0; k < segments.size(); ++k) {
    VariabilityRow row;
    row.segment = segments[k].name;
    row.samples = static_cast<int>(ego[k].size());
    const MeanStd p = mean_std(pilot[k]), e = mean_std(ego[k]);
    row.pilot_mean_mps = p.mean;
    row.pilot_std_mps = p.std;
    row.ego_mean_mps = e.mean;
    row.ego_std_mps = e.std;
    if (row.samples > 0 && p.mean > 0 && e.mean > 0 && p.std / p.mean >= kMinPilotCv) {
      const double cv_pilot = p.std / p.mean, cv_ego = e.std / e.mean;
      row.reduction_pct = 100.0 * (1.0 - cv_ego / cv_pilot);
    }
    rows.push_back(row);
  }
  return rows;
}

Safety safety(const std::vector<Sample>& samples, const AnalysisConfig& cfg) {
  constexpr double kMovingMps = 0.1;
  Safety sf;
  bool previous_collision = false;
  sf.collisions_observed = cfg.collisions_observed;
  int engaged = 0, cbf = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    if (s.collision && !previous_collision) ++sf.collisions;
    previous_collision = s.collision;
    if (std::isfinite(s.lead_gap_m)) sf.min_gap_m = std::isnan(sf.min_gap_m) ? s.lead_gap_m : std::min(sf.min_gap_m, s.lead_gap_m);
    if (std::isfinite(s.time_gap_s))
      sf.min_time_gap_s = std::isnan(sf.min_time_gap_s) ? s.time_gap_s : std::min(sf.min_time_gap_s, s.time_gap_s);
    if (s.engaged) {
      ++engaged;
      if (s.cbf_active) ++cbf;
      if (std::isfinite(s.lead_gap_m) && std::isfinite(s.v)) {
        const double need = cfg.cbf_t_min_s * std::max(s.v, 0.0) + cfg.cbf_s_min_m;
        const double depth = need - s.lead_gap_m;
        if (depth > 0) {
          if (depth > sf.cbf_violation_max_m) {
            sf.cbf_violation_max_m = depth;
            sf.cbf_violation_max_fraction = need > 0 ? depth / need : 1.0;
          }
          // Standing behind a stopped lead inside s_min would count to the end of the run.
          const double dt = i + 1 < samples.size() ? samples[i + 1].t_s - s.t_s : i > 0 ? s.t_s - samples[i - 1].t_s : 0.0;
          if (s.v >= kMovingMps) sf.cbf_violation_s += std::max(dt, 0.0);
        }
      }
    }
  }
  sf.cbf_active_fraction = engaged > 0 ? static_cast<double>(cbf) / engaged : 0.0;
  for (const Hazard& h : cfg.hazards) {
    ++sf.hazards;
    // The state at the hazard: the first sample at or after it with a lead.
    auto it = std::find_if(samples.begin(), samples.end(),
                           [&](const Sample& s) { return s.t_s >= h.t_s - 1e-9 && std::isfinite(s.lead_gap_m); });
    if (it == samples.end()) continue;  // the run ended first: nothing to judge
    AvoidanceCase c;
    c.gap_m = it->lead_gap_m;
    c.v_mps = std::max(it->v, 0.0);
    c.lead_v_mps = std::max(it->lead_speed_mps, 0.0);
    if (h.kind == Hazard::Kind::lead_brake) {
      c.lead_decel_mps2 = h.lead_decel_mps2;
      c.lead_to_speed_mps = std::min(h.lead_to_speed_mps, c.lead_v_mps);
    }
    c.lag_s = cfg.avoid_lag_s;
    c.brake_mps2 = cfg.avoid_brake_mps2;
    const double m = avoidance_min_gap_m(c);
    if (std::isnan(sf.avoid_min_gap_m) || m < sf.avoid_min_gap_m) {
      sf.avoid_min_gap_m = m;
      sf.hazard_t_s = it->t_s;
      sf.hazard_gap_m = c.gap_m;
      sf.hazard_v_mps = c.v_mps;
      sf.hazard_lead_v_mps = c.lead_v_mps;
    }
  }
  return sf;
}

double avoidance_min_gap_m(const AvoidanceCase& c) {
  constexpr double dt = 1e-3;
  double gap = c.gap_m, v = std::max(c.v_mps, 0.0), vl = std::max(c.lead_v_mps, 0.0);
  const double to = std::clamp(c.lead_to_speed_mps, 0.0, vl);
  double min_gap = gap;
  // Advances a speed by dt at acceleration a (<= 0) not below `floor`; returns the distance.
  auto move = [](double& speed, double a, double floor) {
    const double next = std::max(speed + a * dt, floor);
    const double d = a < 0 && next == floor && speed + a * dt < floor ? (speed * speed - floor * floor) / (-2.0 * a)
                                                                        : 0.5 * (speed + next) * dt;
    speed = next;
    return d;
  };
  for (double t = 0; t < 600.0; t += dt) {
    const bool lead_braking = c.lead_decel_mps2 < 0 && vl > to;
    const bool ego_braking = t >= c.lag_s;
    // Past the lag, slower than a lead that no longer brakes: the gap only grows now.
    if (ego_braking && v <= vl && !lead_braking) break;
    if (ego_braking && v <= 0) break;
    const double dl = move(vl, lead_braking ? c.lead_decel_mps2 : 0.0, lead_braking ? to : vl);
    const double de = move(v, ego_braking ? -c.brake_mps2 : 0.0, 0.0);
    gap += dl - de;
    min_gap = std::min(min_gap, gap);
  }
  return min_gap;
}

double compliance(const std::vector<Sample>& samples, double band_mps) {
  int considered = 0, compliant = 0;
  for (const Sample& s : samples) {
    if (!is_active(s) || s.cbf_active || s.driver_intervened || !std::isfinite(s.v)) continue;
    ++considered;
    if (std::fabs(s.v - s.v_gr) <= band_mps) ++compliant;
  }
  return considered > 0 ? static_cast<double>(compliant) / considered : kNaN;
}

void check_settle_tolerance(double tol, std::string_view what) {
  if (std::isfinite(tol) && tol > 0) return;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", tol);
  std::string msg(what);
  msg += ": must be a speed above 0 m/s, got ";
  msg += buf;
  throw std::invalid_argument(msg);
}

Analysis analyse(const std::vector<Sample>& samples, const AnalysisConfig& cfg) {
  check_settle_tolerance(cfg.tolerance_mps, "analysis: tolerance_mps");
  Analysis a;
  a.tolerance_mps = cfg.tolerance_mps;
  a.events = find_events(samples, cfg);
  a.rise = duration_stats(a.events, EventKind::rise);
  a.fall = duration_stats(a.events, EventKind::fall);
  find_event_starts(a.events, samples, cfg);
  a.rise_from_gantry = start_stats(a.events, EventKind::rise, EventTrigger::gantry);
  a.fall_from_gantry = start_stats(a.events, EventKind::fall, EventTrigger::gantry);
  a.rise_from_feed = start_stats(a.events, EventKind::rise, EventTrigger::feed);
  a.fall_from_feed = start_stats(a.events, EventKind::fall, EventTrigger::feed);
  a.variability = variability(samples, cfg.segments.empty() ? default_segments(samples) : cfg.segments);
  a.safety = safety(samples, cfg);
  a.compliance = compliance(samples, cfg.compliance_band_mps);
  return a;
}

}  // namespace sail::bench
