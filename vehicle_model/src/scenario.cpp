#include "sail/vehicle_model/scenario.hpp"
#include "sail/text/json_document.hpp"

#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

namespace sail::vehicle_model {

namespace {

using nlohmann::json;
constexpr double kMphToMps = 0.44704;

// Reads one JSON object's fields, remembering which were used, so unknown keys (typos)
// are reported instead of silently ignored.
class Fields {
 public:
  Fields(const json& j, std::string path, const std::string& source) : j_(j), path_(std::move(path)), source_(source) {
    if (!j_.is_object()) fail("", "expected an object, got " + describe(j_));
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    std::string where = path_.empty() ? key : key.empty() ? path_ : path_ + "." + key;
    throw ScenarioError(source_ + ": " + (where.empty() ? "" : where + ": ") + what);
  }

  bool has(const std::string& key) const { return j_.contains(key); }

  double number(const std::string& key, double def, double lo, double hi) {
    if (!take(key)) return def;
    const json& v = j_.at(key);
    if (!v.is_number()) fail(key, "expected a number " + range(lo, hi) + ", got " + describe(v));
    double d = v.get<double>();
    if (!(d >= lo && d <= hi)) fail(key, "expected a number " + range(lo, hi) + ", got " + v.dump());
    return d;
  }
  double required_number(const std::string& key, double lo, double hi) {
    if (!has(key)) fail(key, "missing (a number " + range(lo, hi) + ")");
    return number(key, 0, lo, hi);
  }
  std::int64_t integer(const std::string& key, std::int64_t def, std::int64_t lo, std::int64_t hi) {
    if (!take(key)) return def;
    const json& v = j_.at(key);
    if (!v.is_number_integer()) fail(key, "expected a whole number " + range(lo, hi) + ", got " + describe(v));
    auto i = v.get<std::int64_t>();
    if (i < lo || i > hi) fail(key, "expected a whole number " + range(lo, hi) + ", got " + v.dump());
    return i;
  }
  std::string string(const std::string& key, const std::string& def) {
    if (!take(key)) return def;
    const json& v = j_.at(key);
    if (!v.is_string()) fail(key, "expected a string, got " + describe(v));
    return v.get<std::string>();
  }
  std::string choice(const std::string& key, const std::string& def, const std::vector<std::string>& allowed) {
    std::string s = string(key, def);
    for (const auto& a : allowed)
      if (a == s) return s;
    fail(key, "expected one of " + join(allowed) + ", got \"" + s + "\"");
  }
  bool boolean(const std::string& key, bool def) {
    if (!take(key)) return def;
    const json& v = j_.at(key);
    if (!v.is_boolean()) fail(key, "expected true or false, got " + describe(v));
    return v.get<bool>();
  }
  Fields object(const std::string& key) {
    take(key);
    return Fields(j_.at(key), path_.empty() ? key : path_ + "." + key, source_);
  }
  const json& array(const std::string& key) {
    take(key);
    const json& v = j_.at(key);
    if (!v.is_array()) fail(key, "expected a list, got " + describe(v));
    return v;
  }
  std::string child_path(const std::string& key, std::size_t i) const {
    return (path_.empty() ? key : path_ + "." + key) + "[" + std::to_string(i) + "]";
  }
  const std::string& source() const { return source_; }

  // Every key must have been read.
  void done() const {
    for (const auto& [k, _] : j_.items())
      if (!used_.count(k)) {
        std::vector<std::string> known(seen_.begin(), seen_.end());
        fail(k, "unknown key (known here: " + join(known) + ")");
      }
  }
  // Declares keys this object may have, for the unknown-key message, before done().
  void allow(std::initializer_list<const char*> keys) {
    for (auto k : keys) seen_.insert(k);
  }

 private:
  bool take(const std::string& key) {
    seen_.insert(key);
    if (!j_.contains(key)) return false;
    used_.insert(key);
    return true;
  }
  static std::string describe(const json& v) {
    if (v.is_string()) return "the string " + v.dump();
    if (v.is_array()) return "a list";
    if (v.is_object()) return "an object";
    return v.dump();
  }
  static std::string range(double lo, double hi) {
    std::ostringstream o;
    o << lo << ".." << hi;
    return o.str();
  }
  static std::string join(const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
    return out;
  }

  const json& j_;
  std::string path_;
  const std::string& source_;
  std::set<std::string> used_, seen_;
};

HeadProfile read_head(Fields f) {
  f.allow({"kind", "free_speed_mph", "amplitude_mph", "wave_speed_mps", "wavelength_m", "file"});
  HeadProfile h;
  std::string kind = f.choice("kind", "waves", {"constant", "waves", "trace", "file"});
  h.kind = kind == "constant" ? HeadProfile::Kind::constant
           : kind == "waves"  ? HeadProfile::Kind::waves
           : kind == "trace"  ? HeadProfile::Kind::trace
                              : HeadProfile::Kind::file;
  h.free_speed_mps = f.number("free_speed_mph", 65, 0, 90) * kMphToMps;
  h.amplitude_mps = f.number("amplitude_mph", 18, 0, 90) * kMphToMps;
  h.wave_speed_mps = f.number("wave_speed_mps", 5, 0, 30);
  h.wavelength_m = f.number("wavelength_m", 2000, 50, 50000);
  h.file = f.string("file", "");
  if ((h.kind == HeadProfile::Kind::trace || h.kind == HeadProfile::Kind::file) && h.file.empty())
    f.fail("file", "missing: a " + kind + " head profile needs a file");
  if (h.amplitude_mps > h.free_speed_mps) f.fail("amplitude_mph", "must not exceed free_speed_mph (speeds would go negative)");
  f.done();
  return h;
}

// Sets one value over the file's JSON (ScenarioSet).
void apply_set(json& root, const ScenarioSet& set, const std::string& source) {
  auto fail = [&](const std::string& what) { throw ScenarioError(source + ": set " + set.key + ": " + what); };
  if (set.key.empty()) fail("expected a key path such as traffic.lead.decel_mps2");
  json* at = &root;
  std::size_t pos = 0;
  while (pos <= set.key.size()) {
    const std::size_t end = std::min(set.key.find('.', pos), set.key.size());
    std::string part = set.key.substr(pos, end - pos);
    std::optional<std::size_t> index;
    if (const auto open = part.find('['); open != std::string::npos) {
      const std::string digits = part.substr(open + 1, part.size() - open - 2);
      if (part.back() != ']' || digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 6)
        fail("expected NAME[N] with a whole number N, got \"" + part + "\"");
      index = std::stoul(digits);
      part.resize(open);
    }
    if (part.empty()) fail("empty key between dots");
    if (at->is_null()) *at = json::object();  // a missing object on the way
    if (!at->is_object()) fail("\"" + part + "\" is inside a value that is not an object");
    at = &(*at)[part];
    if (index) {
      if (!at->is_array() || *index >= at->size())
        fail(part + " has no element [" + std::to_string(*index) + "] (" +
             (at->is_array() ? std::to_string(at->size()) + " elements" : std::string("not a list")) + ")");
      at = &(*at)[*index];
    }
    pos = end + 1;
  }
  std::visit([&](const auto& v) { *at = v; }, set.value);
}

LeadSpec read_lead(Fields l, double start_speed_mps, double duration_s) {
  l.allow({"speed_mps", "gap_m", "gap_s", "brake"});
  LeadSpec lead;
  lead.speed_mps = l.number("speed_mps", start_speed_mps, 0, 45);
  lead.gap_m = l.number("gap_m", 0, 0, 1000);
  lead.gap_s = l.number("gap_s", 0, 0, 10);
  if (lead.gap_m + lead.gap_s > 0 && lead.gap_m + lead.gap_s * start_speed_mps < 1)
    l.fail("gap_m", "the start gap gap_m + gap_s * start speed must be at least 1 m");
  if (l.has("brake")) {
    Fields b = l.object("brake");
    b.allow({"t_s", "decel_mps2", "to_speed_mps"});
    lead.brake = true;
    lead.brake_t_s = b.required_number("t_s", 0, duration_s);
    lead.decel_mps2 = b.required_number("decel_mps2", -12, -0.1);
    lead.to_speed_mps = b.number("to_speed_mps", 0, 0, 45);
    if (lead.to_speed_mps >= lead.speed_mps)
      b.fail("to_speed_mps", "must be below the lead's speed_mps (it brakes down to it)");
    b.done();
  }
  l.done();
  return lead;
}

Event::Kind event_kind(Fields& f) {
  std::string k = f.choice("kind", "", {"main_on", "main_off", "set", "resume", "cancel", "brake_tap", "gas_override"});
  if (k == "main_on") return Event::Kind::main_on;
  if (k == "main_off") return Event::Kind::main_off;
  if (k == "set") return Event::Kind::set;
  if (k == "resume") return Event::Kind::resume;
  if (k == "cancel") return Event::Kind::cancel;
  if (k == "brake_tap") return Event::Kind::brake_tap;
  return Event::Kind::gas_override;
}

const std::vector<std::string>& fault_kind_names() {
  static const std::vector<std::string> names = {"frame_drop", "frame_delay", "frame_corrupt", "frame_duplicate",
                                                 "radar_outage", "radar_ghost", "gps_outage", "gps_jump",
                                                 "vsl_down", "vsl_slow", "vsl_error", "vsl_malformed",
                                                 "process_restart"};
  return names;
}

Fault::Kind fault_kind(Fields& f) {
  const std::vector<std::string>& names = fault_kind_names();
  const std::string k = f.choice("kind", "", names);
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == k) return static_cast<Fault::Kind>(i);  // the enum's order is the names'
  return Fault::Kind::frame_drop;
}

std::string fault_kind_list() {
  std::string out;
  for (const auto& n : fault_kind_names()) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// One entry of "faults": the keys each kind takes, validated, with clear errors.
Fault read_fault(Fields& x) {
  x.allow({"kind", "message", "start_s", "end_s", "probability", "delay_s", "jump_north_m", "jump_east_m",
           "ghost_distance_m", "ghost_rel_speed_mps", "http_status", "process"});
  if (!x.has("kind")) x.fail("kind", "missing (" + fault_kind_list() + ")");
  Fault fl;
  fl.kind = fault_kind(x);
  using K = Fault::Kind;
  const bool frame = is_frame_fault(fl.kind);
  const std::string kind = fault_kind_names()[static_cast<std::size_t>(fl.kind)];
  auto only = [&](const char* key, const char* who, bool allowed) {
    if (!allowed && x.has(key)) x.fail(key, std::string("only ") + who + " take it (this fault is " + kind + ")");
  };
  fl.message = x.string("message", "");
  if (frame && fl.message.empty()) x.fail("message", "missing: a frame fault names a DBC message (e.g. ACC_CONTROL)");
  if (!frame && !fl.message.empty()) x.fail("message", "only frame faults name a message");
  fl.start_s = x.required_number("start_s", 0, 86400);
  fl.end_s = x.required_number("end_s", 0, 86400);
  if (fl.end_s <= fl.start_s) x.fail("end_s", "must be after start_s");
  only("probability", "frame_drop, frame_corrupt and frame_duplicate",
       fl.kind == K::frame_drop || fl.kind == K::frame_corrupt || fl.kind == K::frame_duplicate);
  fl.probability = x.number("probability", 1, 0, 1);
  only("delay_s", "frame_delay and vsl_slow", fl.kind == K::frame_delay || fl.kind == K::vsl_slow);
  fl.delay_s = x.number("delay_s", fl.kind == K::frame_delay ? 0.1 : fl.kind == K::vsl_slow ? 5.0 : 0, 0, 60);
  only("jump_north_m", "gps_jump faults", fl.kind == K::gps_jump);
  only("jump_east_m", "gps_jump faults", fl.kind == K::gps_jump);
  fl.jump_north_m = x.number("jump_north_m", 0, -100000, 100000);
  fl.jump_east_m = x.number("jump_east_m", 0, -100000, 100000);
  if (fl.kind == K::gps_jump && fl.jump_north_m == 0 && fl.jump_east_m == 0)
    x.fail("jump_north_m", "missing: a gps_jump moves the position (jump_north_m and/or jump_east_m, m, not both 0)");
  only("ghost_distance_m", "radar_ghost faults", fl.kind == K::radar_ghost);
  only("ghost_rel_speed_mps", "radar_ghost faults", fl.kind == K::radar_ghost);
  if (fl.kind == K::radar_ghost && !x.has("ghost_distance_m")) x.fail("ghost_distance_m", "missing (a number 1..200, m)");
  fl.ghost_distance_m = x.number("ghost_distance_m", 0, 1, 200);
  fl.ghost_rel_speed_mps = x.number("ghost_rel_speed_mps", 0, -50, 50);
  only("http_status", "vsl_error faults", fl.kind == K::vsl_error);
  fl.http_status = static_cast<int>(x.integer("http_status", 500, 100, 599));
  if (fl.kind == K::vsl_error && (fl.http_status == 200 || fl.http_status == 304))
    x.fail("http_status", "expected an error status (not 200 or 304), got " + std::to_string(fl.http_status));
  only("process", "process_restart faults", fl.kind == K::process_restart);
  if (fl.kind == K::process_restart) {
    if (!x.has("process")) x.fail("process", "missing (firmware or vsl: the program to kill and start again)");
    fl.process = x.choice("process", "", {"firmware", "vsl"});
  }
  x.done();
  return fl;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& source, const std::vector<ScenarioSet>& sets) {
  json j;
  try {
    j = sail::text::parse_json_document(text);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(source + ": " + e.what());
  }
  if (!sets.empty() && !j.is_object()) throw ScenarioError(source + ": expected an object, got " + j.dump().substr(0, 40));
  for (const auto& set : sets) apply_set(j, set, source);
  Scenario s;
  s.source = source;
  Fields f(j, "", source);
  f.allow({"name", "description", "seed", "duration_s", "start", "params", "traffic", "vsl", "events", "faults", "sensors"});
  s.name = f.string("name", std::filesystem::path(source).stem().string());
  s.description = f.string("description", "");
  s.seed = static_cast<std::uint64_t>(f.integer("seed", 1, 0, INT64_MAX));
  s.duration_s = f.required_number("duration_s", 1, 86400);
  s.params = f.string("params", "");
  if (f.has("start")) {
    Fields st = f.object("start");
    st.allow({"mile_marker", "speed_mph", "speed_mps"});
    s.start_mile_marker = st.number("mile_marker", 70.5, 53.0, 70.5);
    s.start_speed_mps = st.number("speed_mph", 0, 0, 90) * kMphToMps;
    if (st.has("speed_mps")) {
      if (st.has("speed_mph")) st.fail("speed_mps", "give speed_mph or speed_mps, not both");
      s.start_speed_mps = st.number("speed_mps", 0, 0, 40);
    }
    st.done();
  }
  if (f.has("traffic")) {
    Fields t = f.object("traffic");
    t.allow({"head", "vehicles", "model", "driver_variation", "cut_in_rate_per_min", "pilot", "initial_gap_s", "acc_gains_file",
             "lead", "cut_ins"});
    if (t.has("head")) s.traffic.head = read_head(t.object("head"));
    s.traffic.vehicles = static_cast<int>(t.integer("vehicles", 10, 0, 500));
    s.traffic.model = t.choice("model", "idm", {"idm", "gunter"});
    s.traffic.driver_variation = t.number("driver_variation", 0.1, 0, 0.5);
    s.traffic.cut_in_rate_per_min = t.number("cut_in_rate_per_min", 0, 0, 10);
    s.traffic.pilot = t.boolean("pilot", true);
    s.traffic.initial_gap_s = t.number("initial_gap_s", 2, 0.5, 10);
    s.traffic.acc_gains_file = t.string("acc_gains_file", "");
    if (!s.traffic.acc_gains_file.empty() && s.traffic.model != "gunter")
      t.fail("acc_gains_file", "needs \"model\": \"gunter\" (the gains are the linear ACC model's), got \"" +
                                   s.traffic.model + "\"");
    const bool has_lead = s.traffic.vehicles + (s.traffic.pilot ? 1 : 0) > 0;
    if (t.has("lead")) {
      if (!has_lead) t.fail("lead", "needs a vehicle ahead of the ego (pilot true or vehicles >= 1)");
      s.traffic.lead = read_lead(t.object("lead"), s.start_speed_mps, s.duration_s);
    }
    if (t.has("cut_ins")) {
      if (!has_lead) t.fail("cut_ins", "needs a lane ahead of the ego (pilot true or vehicles >= 1)");
      const json& list = t.array("cut_ins");
      for (std::size_t i = 0; i < list.size(); ++i) {
        Fields c(list[i], t.child_path("cut_ins", i), source);
        c.allow({"t_s", "gap_m", "relative_speed_mps"});
        CutInSpec x;
        x.t_s = c.required_number("t_s", 0, s.duration_s);
        x.gap_m = c.required_number("gap_m", 1, 500);
        x.relative_speed_mps = c.number("relative_speed_mps", 0, -30, 30);
        c.done();
        s.traffic.cut_ins.push_back(x);
      }
    }
    t.done();
  }
  if (f.has("vsl")) {
    Fields v = f.object("vsl");
    v.allow({"mode", "schedule"});
    std::string mode = v.choice("mode", "rule", {"rule", "schedule", "none"});
    s.vsl.mode = mode == "rule" ? VslSpec::Mode::rule : mode == "schedule" ? VslSpec::Mode::schedule : VslSpec::Mode::none;
    if (v.has("schedule")) {
      const json& list = v.array("schedule");
      for (std::size_t i = 0; i < list.size(); ++i) {
        Fields p(list[i], v.child_path("schedule", i), source);
        p.allow({"t_s", "gantry", "mph"});
        Posting post;
        post.t_s = p.required_number("t_s", 0, 86400);
        if (!p.has("gantry")) p.fail("gantry", "missing (a gantry id)");
        post.gantry = static_cast<int>(p.integer("gantry", 0, 1, 999));
        if (!p.has("mph")) p.fail("mph", "missing (30..70 in steps of 5)");
        post.mph = static_cast<int>(p.integer("mph", 70, 30, 70));
        if (post.mph % 5 != 0) p.fail("mph", "expected a multiple of 5 (30..70), got " + std::to_string(post.mph));
        p.done();
        s.vsl.schedule.push_back(post);
      }
    }
    if (s.vsl.mode == VslSpec::Mode::schedule && s.vsl.schedule.empty()) v.fail("schedule", "missing: mode \"schedule\" needs postings");
    v.done();
  }
  if (f.has("events")) {
    const json& list = f.array("events");
    for (std::size_t i = 0; i < list.size(); ++i) {
      Fields e(list[i], f.child_path("events", i), source);
      e.allow({"kind", "t_s", "duration_s", "pedal_pct"});
      if (!e.has("kind")) e.fail("kind", "missing (main_on, main_off, set, resume, cancel, brake_tap, gas_override)");
      Event ev;
      ev.kind = event_kind(e);
      ev.t_s = e.required_number("t_s", 0, 86400);
      bool timed = ev.kind == Event::Kind::brake_tap || ev.kind == Event::Kind::gas_override;
      ev.duration_s = e.number("duration_s", timed ? 0.5 : 0, 0, 3600);
      ev.pedal_pct = e.number("pedal_pct", ev.kind == Event::Kind::gas_override ? 20 : 0, 0, 100);
      if (!timed && (e.has("duration_s") || e.has("pedal_pct"))) e.fail("duration_s", "only brake_tap and gas_override take a duration or pedal");
      e.done();
      s.events.push_back(ev);
    }
  }
  if (f.has("faults")) {
    const json& list = f.array("faults");
    for (std::size_t i = 0; i < list.size(); ++i) {
      Fields x(list[i], f.child_path("faults", i), source);
      s.faults.push_back(read_fault(x));
    }
  }
  if (f.has("sensors")) {
    Fields n = f.object("sensors");
    n.allow({"gps_noise_m", "radar_noise_m", "radar_dropout", "speed_noise_mps"});
    s.sensors.gps_noise_m = n.number("gps_noise_m", 1.0, 0, 100);
    s.sensors.radar_noise_m = n.number("radar_noise_m", 0.1, 0, 10);
    s.sensors.radar_dropout = n.number("radar_dropout", 0, 0, 1);
    s.sensors.speed_noise_mps = n.number("speed_noise_mps", 0, 0, 5);
    n.done();
  }
  f.done();
  return s;
}

bool is_frame_fault(Fault::Kind k) noexcept {
  return k == Fault::Kind::frame_drop || k == Fault::Kind::frame_delay || k == Fault::Kind::frame_corrupt ||
         k == Fault::Kind::frame_duplicate;
}

bool is_vsl_fault(Fault::Kind k) noexcept {
  return k == Fault::Kind::vsl_down || k == Fault::Kind::vsl_slow || k == Fault::Kind::vsl_error ||
         k == Fault::Kind::vsl_malformed;
}

const Fault* active_fault(const std::vector<Fault>& faults, Fault::Kind kind, double t) noexcept {
  for (const auto& f : faults)
    if (f.kind == kind && t >= f.start_s && t < f.end_s) return &f;
  return nullptr;
}

Scenario load_scenario(const std::string& path, const std::vector<ScenarioSet>& sets) {
  sail::text::FileText f = sail::text::read_file_capped(path);
  if (f.open_failed) throw ScenarioError(path + ": cannot open scenario file");
  if (!f) throw ScenarioError(path + ": " + f.problem);
  return parse_scenario(f.text, path, sets);
}

std::string scenarios_dir() { return SAIL_VEHICLE_MODEL_SCENARIOS_DIR; }

std::string resolve_scenario_path(const std::string& arg) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // A folder is never a scenario file: `run step_up --out step_up` makes one of that name.
  if (!arg.empty() && fs::exists(arg, ec) && !fs::is_directory(arg, ec)) return arg;
  const std::string dir = scenarios_dir();
  const std::string shipped = dir + "/" + arg + (arg.ends_with(".json") ? "" : ".json");
  // A name, not a path: "../x" or "a/b" is a file that was not found.
  if (!arg.empty() && arg.find('/') == std::string::npos && fs::is_regular_file(shipped, ec)) return shipped;
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".json") names.insert(e.path().stem().string());
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw ScenarioError("no scenario " + arg + " (neither a file nor one of " + dir + ": " + list + ")");
}

}  // namespace sail::vehicle_model
