#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "sail/firmware/firmware.hpp"
#include "sail/text/json_document.hpp"

namespace sail::firmware {

using nlohmann::json;

ControlChainConfig FirmwareConfig::default_chain() {
  ControlChainConfig c;
  // Stale after 10 cycle times of the project DBC's GenMsgCycleTime.
  c.engagement.speed_cycle_s = 0.02;   // SPEED
  c.engagement.lead_cycle_s = 0.2;     // DSU_CRUISE
  c.engagement.cruise_cycle_s = 0.03;  // PCM_CRUISE
  return c;
}

namespace {

[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw std::invalid_argument("firmware config: " + key + ": " + what);
}

std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

enum class Check { any, positive, non_negative };

// One JSON object of the config: reads known keys, refuses unknown ones.
class Section {
 public:
  Section(const json& root, const char* name) : name_(name) {
    auto it = root.find(name);
    if (it == root.end()) return;
    if (!it->is_object()) fail(name_, "expected an object, got " + shown(*it));
    obj_ = &*it;
  }
  ~Section() noexcept(false) {
    if (!obj_ || std::uncaught_exceptions()) return;
    for (auto it = obj_->begin(); it != obj_->end(); ++it)
      if (!seen_.count(it.key())) fail(name_ + "." + it.key(), "unknown key");
  }
  void number(const char* key, double& out, Check check = Check::any) {
    const json* v = find(key);
    if (!v) return;
    const char* expected = check == Check::positive ? "a number > 0" : check == Check::non_negative ? "a number >= 0" : "a number";
    if (!v->is_number()) fail(path(key), std::string("expected ") + expected + ", got " + shown(*v));
    const double x = v->get<double>();
    if (!std::isfinite(x) || (check == Check::positive && !(x > 0)) || (check == Check::non_negative && !(x >= 0)))
      fail(path(key), std::string("expected ") + expected + ", got " + shown(*v));
    out = x;
  }
  // A number, or null for `none` (an unbounded limit: +-infinity, which JSON cannot hold).
  void bound(const char* key, double& out, double none) {
    const json* v = find(key);
    if (!v) return;
    if (v->is_null()) {
      out = none;
      return;
    }
    if (!v->is_number() || !std::isfinite(v->get<double>())) fail(path(key), "expected a number or null, got " + shown(*v));
    out = v->get<double>();
  }
  void integer(const char* key, int& out, int min, int max) {
    const json* v = find(key);
    if (!v) return;
    if (!v->is_number_integer() || v->get<long long>() < min || v->get<long long>() > max)
      fail(path(key), "expected an integer " + std::to_string(min) + ".." + std::to_string(max) + ", got " + shown(*v));
    out = v->get<int>();
  }
  void boolean(const char* key, bool& out) {
    const json* v = find(key);
    if (!v) return;
    if (!v->is_boolean()) fail(path(key), "expected true or false, got " + shown(*v));
    out = v->get<bool>();
  }
  void string(const char* key, std::string& out) {
    const json* v = find(key);
    if (!v) return;
    if (!v->is_string()) fail(path(key), "expected a string, got " + shown(*v));
    out = v->get<std::string>();
  }
  const json* find(const char* key) {
    if (!obj_) return nullptr;
    auto it = obj_->find(key);
    if (it == obj_->end()) return nullptr;
    seen_.insert(key);
    return &*it;
  }
  std::string path(const char* key) const { return name_ + "." + key; }

 private:
  std::string name_;
  const json* obj_ = nullptr;
  std::set<std::string> seen_;
};

const std::set<std::string> kSections = {"gps2vsl", "posted_speed", "mux", "ramp", "nominal", "cbf", "aeb",
                                         "limits", "engagement", "lead", "timing", "acc_control", "telemetry", "shell"};

}  // namespace

FirmwareConfig FirmwareConfig::from_json(const json& j) {
  if (!j.is_object()) fail("(top level)", "expected an object, got " + shown(j));
  for (auto it = j.begin(); it != j.end(); ++it) {
    // Documentation a shipped config carries (firmware/configs/): read, not used.
    if (it.key() == "description") {
      if (!it->is_string()) fail(it.key(), "expected a string, got " + shown(*it));
      continue;
    }
    if (it.key() == "sources") {
      if (!it->is_object()) fail(it.key(), "expected an object of strings (\"section.key\": \"where the value comes from\"), got " + shown(*it));
      for (auto s = it->begin(); s != it->end(); ++s)
        if (!s->is_string()) fail("sources." + s.key(), "expected a string, got " + shown(*s));
      continue;
    }
    if (!kSections.count(it.key())) fail(it.key(), "unknown key (sections: gps2vsl, posted_speed, mux, ramp, nominal, cbf, aeb, limits, engagement, lead, timing, acc_control, telemetry, shell; and description, sources)");
  }
  FirmwareConfig c;
  {
    Section s(j, "gps2vsl");
    s.number("threshold_mi", c.gps2vsl.threshold_mi, Check::positive);
    if (const json* d = s.find("directions")) {
      if (!d->is_array() || d->empty()) fail(s.path("directions"), "expected a non-empty array of \"w\" and \"e\", got " + shown(*d));
      c.gps2vsl.westbound = c.gps2vsl.eastbound = false;
      for (const auto& x : *d) {
        if (x == "w") c.gps2vsl.westbound = true;
        else if (x == "e") c.gps2vsl.eastbound = true;
        else fail(s.path("directions"), "expected \"w\" or \"e\", got " + shown(x));
      }
    }
    s.number("heading_min_move_m", c.gps2vsl.heading_min_move_m, Check::positive);
    s.number("gps_timeout_s", c.gps2vsl.gps_timeout_s, Check::positive);
    s.number("detection_period_s", c.gps2vsl.detection_period_s, Check::non_negative);
  }
  {
    Section s(j, "posted_speed");
    s.number("lookup_period_s", c.posted_speed.lookup_period_s, Check::positive);
    s.number("stale_after_s", c.posted_speed.stale_after_s, Check::positive);
    s.integer("failed_fetch_streak", c.posted_speed.failed_fetch_streak, 1, 1000);
    s.number("fetch_timeout_s", c.posted_speed.fetch_timeout_s, Check::positive);
    if (const json* m = s.find("fetch_mode")) {
      if (*m == "on_gantry_change") c.posted_speed.fetch_mode = FetchMode::on_gantry_change;
      else if (*m == "poll") c.posted_speed.fetch_mode = FetchMode::poll;
      else fail(s.path("fetch_mode"), "expected \"on_gantry_change\" or \"poll\", got " + shown(*m));
    }
    s.number("min_mph", c.vsl_limits.min_mph, Check::positive);
    s.number("max_mph", c.vsl_limits.max_mph, Check::positive);
    if (c.vsl_limits.min_mph > c.vsl_limits.max_mph) fail(s.path("min_mph"), "expected min_mph <= max_mph");
  }
  {
    Section s(j, "mux");
    s.boolean("cap_vsl_at_set_speed", c.chain.mux.cap_vsl_at_set_speed);
  }
  {
    Section s(j, "ramp");
    s.number("up_rate_mps2", c.chain.ramp.up_rate_mps2, Check::positive);
    s.number("down_rate_mps2", c.chain.ramp.down_rate_mps2, Check::positive);
    s.number("output_period_s", c.chain.ramp.output_period_s, Check::non_negative);
  }
  {
    Section s(j, "nominal");
    s.number("k_p_per_s", c.chain.nominal.k_p_per_s, Check::non_negative);
    s.bound("u_min_mps2", c.chain.nominal.u_min_mps2, -INFINITY);
    s.bound("u_max_mps2", c.chain.nominal.u_max_mps2, INFINITY);
    if (!(c.chain.nominal.u_min_mps2 <= 0.0 && 0.0 <= c.chain.nominal.u_max_mps2))
      fail(s.path("u_min_mps2"), "expected u_min_mps2 <= 0 <= u_max_mps2");
  }
  {
    Section s(j, "cbf");
    s.number("k_cbf", c.chain.cbf.k_cbf, Check::positive);
    s.number("t_min_s", c.chain.cbf.t_min_s, Check::positive);
    s.number("s_min_m", c.chain.cbf.s_min_m, Check::non_negative);
    s.boolean("second_barrier", c.chain.cbf.second_barrier);
    s.number("k1_per_s", c.chain.cbf.k1_per_s, Check::positive);
    s.number("k2_per_s", c.chain.cbf.k2_per_s, Check::positive);
    s.number("d_min_m", c.chain.cbf.d_min_m, Check::non_negative);
  }
  {
    Section s(j, "aeb");
    EmergencyBrakeConfig& a = c.chain.aeb;
    s.boolean("enabled", a.enabled);
    s.number("brake_mps2", a.brake_mps2, Check::positive);
    s.number("lag_s", a.lag_s, Check::non_negative);
    s.number("trigger_margin_m", a.trigger_margin_m);
    s.number("release_margin_m", a.release_margin_m);
    if (!(a.trigger_margin_m <= a.release_margin_m))
      fail(s.path("release_margin_m"), "expected trigger_margin_m <= release_margin_m");
    s.number("release_hold_s", a.release_hold_s, Check::non_negative);
    s.number("decel_window_s", a.decel_window_s, Check::positive);
    s.number("fast_window_s", a.fast_window_s, Check::non_negative);
    s.number("fast_confirm_mps2", a.fast_confirm_mps2, Check::positive);
    s.number("decel_max_mps2", a.decel_max_mps2, Check::positive);
    s.number("reset_jump_m", a.reset_jump_m, Check::positive);
    s.number("standstill_mps", a.standstill_mps, Check::non_negative);
    s.number("reserve_lead_decel_mps2", a.reserve_lead_decel_mps2, Check::non_negative);
    s.number("reserve_detect_s", a.reserve_detect_s, Check::non_negative);
    s.number("reserve_k_per_s", a.reserve_k_per_s, Check::positive);
    s.number("reserve_max_brake_mps2", a.reserve_max_brake_mps2, Check::positive);
  }
  {
    Section s(j, "limits");
    s.number("u_min_mps2", c.chain.limits.u_min_mps2);
    s.number("u_max_mps2", c.chain.limits.u_max_mps2);
    s.number("jerk_max_mps3", c.chain.limits.jerk_max_mps3, Check::positive);
    if (!(c.chain.limits.u_min_mps2 <= 0.0 && 0.0 <= c.chain.limits.u_max_mps2))
      fail(s.path("u_min_mps2"), "expected u_min_mps2 <= 0 <= u_max_mps2");
  }
  {
    Section s(j, "engagement");
    s.integer("cruise_state_engaged", c.chain.engagement.cruise_state_engaged, 0, 15);
    s.number("engage_hold_s", c.chain.engagement.engage_hold_s, Check::non_negative);
    s.number("cancel_hold_s", c.chain.engagement.cancel_hold_s, Check::non_negative);
    s.number("stale_cycles", c.chain.engagement.stale_cycles, Check::positive);
    s.number("speed_cycle_s", c.chain.engagement.speed_cycle_s, Check::positive);
    s.number("lead_cycle_s", c.chain.engagement.lead_cycle_s, Check::positive);
    s.number("cruise_cycle_s", c.chain.engagement.cruise_cycle_s, Check::positive);
  }
  {
    Section s(j, "lead");
    s.number("no_lead_distance_m", c.lead.no_lead_distance_m, Check::positive);
    s.number("match_tolerance_m", c.lead.match_tolerance_m, Check::non_negative);
    s.number("max_lateral_m", c.lead.max_lateral_m, Check::non_negative);
    s.number("track_stale_s", c.lead.track_stale_s, Check::positive);
  }
  {
    Section s(j, "timing");
    s.number("control_period_s", c.control_period_s, Check::positive);
    s.number("acc_period_s", c.acc_period_s, Check::positive);
    s.number("telemetry_period_s", c.telemetry_period_s, Check::positive);
  }
  {
    Section s(j, "acc_control");
    s.boolean("permit_braking", c.permit_braking);
    s.boolean("release_standstill", c.release_standstill);
    s.integer("acc_type", c.acc_type, 0, 3);
    s.boolean("mini_car", c.mini_car);
    if (const json* m = s.find("accel_cmd_alt")) {
      if (*m == "zero") c.accel_cmd_alt = FirmwareConfig::AccelCmdAlt::zero;
      else if (*m == "accel_cmd") c.accel_cmd_alt = FirmwareConfig::AccelCmdAlt::accel_cmd;
      else fail(s.path("accel_cmd_alt"), "expected \"zero\" or \"accel_cmd\", got " + shown(*m));
    }
  }
  {
    Section s(j, "telemetry");
    s.boolean("can", c.telemetry_can);
  }
  {
    Section s(j, "shell");
    s.string("corridor_file", c.corridor_file);
    s.number("vsl_connect_timeout_s", c.vsl_connect_timeout_s, Check::positive);
    s.number("vsl_total_timeout_s", c.vsl_total_timeout_s, Check::positive);
    s.integer("gps_baud", c.gps_baud, 1200, 4000000);
    s.number("shutdown_cancel_s", c.shutdown_cancel_s, Check::non_negative);
    s.integer("realtime_priority", c.realtime_priority, 0, 99);
  }
  return c;
}

FirmwareConfig FirmwareConfig::from_text(std::string_view json_text) {
  json j;
  try {
    j = sail::text::parse_json_document(json_text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("firmware config: ") + e.what());
  }
  return from_json(j);
}

namespace {
json bound_json(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
}  // namespace

json FirmwareConfig::to_json() const {
  json dirs = json::array();
  if (gps2vsl.westbound) dirs.push_back("w");
  if (gps2vsl.eastbound) dirs.push_back("e");
  const auto& ch = chain;
  return json{
      {"gps2vsl",
       {{"threshold_mi", gps2vsl.threshold_mi},
        {"directions", dirs},
        {"heading_min_move_m", gps2vsl.heading_min_move_m},
        {"gps_timeout_s", gps2vsl.gps_timeout_s},
        {"detection_period_s", gps2vsl.detection_period_s}}},
      {"posted_speed",
       {{"lookup_period_s", posted_speed.lookup_period_s},
        {"stale_after_s", posted_speed.stale_after_s},
        {"failed_fetch_streak", posted_speed.failed_fetch_streak},
        {"fetch_timeout_s", posted_speed.fetch_timeout_s},
        {"fetch_mode", std::string(to_string(posted_speed.fetch_mode))},
        {"min_mph", vsl_limits.min_mph},
        {"max_mph", vsl_limits.max_mph}}},
      {"mux", {{"cap_vsl_at_set_speed", ch.mux.cap_vsl_at_set_speed}}},
      {"ramp",
       {{"up_rate_mps2", ch.ramp.up_rate_mps2},
        {"down_rate_mps2", ch.ramp.down_rate_mps2},
        {"output_period_s", ch.ramp.output_period_s}}},
      {"nominal",
       {{"k_p_per_s", ch.nominal.k_p_per_s},
        {"u_min_mps2", bound_json(ch.nominal.u_min_mps2)},
        {"u_max_mps2", bound_json(ch.nominal.u_max_mps2)}}},
      {"cbf",
       {{"k_cbf", ch.cbf.k_cbf},
        {"t_min_s", ch.cbf.t_min_s},
        {"s_min_m", ch.cbf.s_min_m},
        {"second_barrier", ch.cbf.second_barrier},
        {"k1_per_s", ch.cbf.k1_per_s},
        {"k2_per_s", ch.cbf.k2_per_s},
        {"d_min_m", ch.cbf.d_min_m}}},
      {"aeb",
       {{"enabled", ch.aeb.enabled},
        {"brake_mps2", ch.aeb.brake_mps2},
        {"lag_s", ch.aeb.lag_s},
        {"trigger_margin_m", ch.aeb.trigger_margin_m},
        {"release_margin_m", ch.aeb.release_margin_m},
        {"release_hold_s", ch.aeb.release_hold_s},
        {"decel_window_s", ch.aeb.decel_window_s},
        {"fast_window_s", ch.aeb.fast_window_s},
        {"fast_confirm_mps2", ch.aeb.fast_confirm_mps2},
        {"decel_max_mps2", ch.aeb.decel_max_mps2},
        {"reset_jump_m", ch.aeb.reset_jump_m},
        {"standstill_mps", ch.aeb.standstill_mps},
        {"reserve_lead_decel_mps2", ch.aeb.reserve_lead_decel_mps2},
        {"reserve_detect_s", ch.aeb.reserve_detect_s},
        {"reserve_k_per_s", ch.aeb.reserve_k_per_s},
        {"reserve_max_brake_mps2", ch.aeb.reserve_max_brake_mps2}}},
      {"limits",
       {{"u_min_mps2", ch.limits.u_min_mps2}, {"u_max_mps2", ch.limits.u_max_mps2}, {"jerk_max_mps3", ch.limits.jerk_max_mps3}}},
      {"engagement",
       {{"cruise_state_engaged", ch.engagement.cruise_state_engaged},
        {"engage_hold_s", ch.engagement.engage_hold_s},
        {"cancel_hold_s", ch.engagement.cancel_hold_s},
        {"stale_cycles", ch.engagement.stale_cycles},
        {"speed_cycle_s", ch.engagement.speed_cycle_s},
        {"lead_cycle_s", ch.engagement.lead_cycle_s},
        {"cruise_cycle_s", ch.engagement.cruise_cycle_s}}},
      {"lead",
       {{"no_lead_distance_m", lead.no_lead_distance_m},
        {"match_tolerance_m", lead.match_tolerance_m},
        {"max_lateral_m", lead.max_lateral_m},
        {"track_stale_s", lead.track_stale_s}}},
      {"timing",
       {{"control_period_s", control_period_s}, {"acc_period_s", acc_period_s}, {"telemetry_period_s", telemetry_period_s}}},
      {"acc_control",
       {{"permit_braking", permit_braking},
        {"release_standstill", release_standstill},
        {"acc_type", acc_type},
        {"mini_car", mini_car},
        {"accel_cmd_alt", accel_cmd_alt == AccelCmdAlt::accel_cmd ? "accel_cmd" : "zero"}}},
      {"telemetry", {{"can", telemetry_can}}},
      {"shell",
       {{"corridor_file", corridor_file},
        {"vsl_connect_timeout_s", vsl_connect_timeout_s},
        {"vsl_total_timeout_s", vsl_total_timeout_s},
        {"gps_baud", gps_baud},
        {"shutdown_cancel_s", shutdown_cancel_s},
        {"realtime_priority", realtime_priority}}},
  };
}

}  // namespace sail::firmware
