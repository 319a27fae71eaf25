#include "sail/bench/faults.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "sail/bench/lockstep.hpp"

namespace sail::bench {

namespace {

using nlohmann::json;

struct Expect {
  std::vector<std::string> states, only_states, log, cruise_log;
  std::string final_state;
  std::map<std::string, std::uint64_t> counters_min;
  bool cbf = false;
};

struct Entry {
  std::string name, expected;
  json faults, events;
  Expect expect;
  double window_start_s = 0, window_end_s = 0;
};

[[noreturn]] void fail(const std::string& where, const std::string& what) { throw std::invalid_argument(where + ": " + what); }

std::vector<std::string> strings(const json& j, const std::string& where) {
  if (!j.is_array()) fail(where, "expected a list of strings");
  std::vector<std::string> out;
  for (const auto& s : j) {
    if (!s.is_string()) fail(where, "expected a list of strings, got " + s.dump());
    out.push_back(s.get<std::string>());
  }
  return out;
}

// One "state:" line: its time and its three words.
struct StateLine {
  double t_s = 0;
  std::string state;
};

bool parse_time(const std::string& line, double& t) {
  if (line.rfind("t=", 0) != 0) return false;
  char* end = nullptr;
  t = std::strtod(line.c_str() + 2, &end);
  return end != line.c_str() + 2;
}

std::vector<StateLine> state_lines(const std::vector<std::string>& log, std::int64_t epoch_ns) {
  std::vector<StateLine> out;
  const double epoch_s = static_cast<double>(epoch_ns) * 1e-9;
  for (const auto& line : log) {
    const auto at = line.find(" state: ");
    double t = 0;
    if (at == std::string::npos || !parse_time(line, t)) continue;
    std::istringstream words(line.substr(at + 8));
    std::string a, b, c;
    words >> a >> b >> c;
    out.push_back({t - epoch_s, a + " " + b + " " + c});
  }
  return out;
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

std::string fmt_fixed(double v, int decimals = 2) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::vector<Entry> read_matrix(const json& m, const std::string& src, double settle_s) {
  if (!m.contains("entries") || !m.at("entries").is_array() || m.at("entries").empty())
    fail(src, "entries: missing (a list of fault variants)");
  std::vector<Entry> out;
  std::set<std::string> names;
  const json& list = m.at("entries");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = src + ": entries[" + std::to_string(i) + "]";
    const json& e = list[i];
    if (!e.is_object()) fail(where, "expected an object");
    for (const auto& [k, _] : e.items())
      if (k != "name" && k != "faults" && k != "events" && k != "expected" && k != "expect")
        fail(where + "." + k, "unknown key (known here: name, faults, events, expected, expect)");
    Entry en;
    if (!e.contains("name") || !e["name"].is_string() || e["name"].get<std::string>().empty())
      fail(where + ".name", "missing (a name, used as the run's folder)");
    en.name = e["name"];
    if (en.name.find_first_of("/\\ ") != std::string::npos) fail(where + ".name", "no slashes or spaces: " + en.name);
    if (!names.insert(en.name).second) fail(where + ".name", "repeated: " + en.name);
    if (!e.contains("expected") || !e["expected"].is_string()) fail(where + ".expected", "missing (the expected behaviour in words)");
    en.expected = e["expected"];
    if (!e.contains("faults") || !e["faults"].is_array() || e["faults"].empty())
      fail(where + ".faults", "missing (a list of scenario faults)");
    en.faults = e["faults"];
    if (e.contains("events")) en.events = e["events"];
    en.window_start_s = std::numeric_limits<double>::infinity();
    en.window_end_s = 0;
    for (const auto& f : en.faults) {
      if (!f.is_object() || !f.contains("start_s") || !f.contains("end_s") || !f["start_s"].is_number() || !f["end_s"].is_number())
        fail(where + ".faults", "each fault needs start_s and end_s (the scenario format)");
      en.window_start_s = std::min(en.window_start_s, f["start_s"].get<double>());
      en.window_end_s = std::max(en.window_end_s, f["end_s"].get<double>() + settle_s);
    }
    if (!e.contains("expect") || !e["expect"].is_object()) fail(where + ".expect", "missing (the checks: states, log, ...)");
    for (const auto& [k, v] : e["expect"].items()) {
      const std::string w = where + ".expect." + k;
      if (k == "states") en.expect.states = strings(v, w);
      else if (k == "only_states") en.expect.only_states = strings(v, w);
      else if (k == "log") en.expect.log = strings(v, w);
      else if (k == "cruise_log") en.expect.cruise_log = strings(v, w);
      else if (k == "final_state") {
        if (!v.is_string()) fail(w, "expected a string (engagement setpoint vsl)");
        en.expect.final_state = v;
      } else if (k == "cbf") {
        if (!v.is_boolean()) fail(w, "expected true or false");
        en.expect.cbf = v;
      } else if (k == "counters_min") {
        if (!v.is_object()) fail(w, "expected an object of counter: minimum");
        for (const auto& [c, n] : v.items()) {
          if (!n.is_number_unsigned()) fail(w + "." + c, "expected a whole number >= 0");
          en.expect.counters_min[c] = n.get<std::uint64_t>();
        }
      } else {
        fail(w, "unknown key (known here: states, only_states, final_state, log, cruise_log, counters_min, cbf)");
      }
    }
    out.push_back(std::move(en));
  }
  return out;
}

FaultCheck check_entry(const Entry& en, const json& base, const std::filesystem::path& dir) {
  FaultCheck c;
  c.name = en.name;
  std::set<std::string> kinds_seen;
  std::vector<std::string> kinds;
  for (const auto& f : en.faults) {
    std::string k = f.value("kind", "?");
    if (f.contains("message")) k += " " + f["message"].get<std::string>();
    if (f.contains("probability")) k += " " + fmt_fixed(f["probability"].get<double>() * 100, 0) + "%";
    if (kinds_seen.insert(k).second) kinds.push_back(k);
  }
  c.faults = join(kinds, " + ");
  // The variant: the base with these faults (and events), as a scenario file of its own.
  json sc = base;
  sc["name"] = en.name;
  sc["description"] = en.expected;
  sc["faults"] = en.faults;
  if (!en.events.is_null()) sc["events"] = en.events;
  std::filesystem::create_directories(dir);
  const std::filesystem::path scenario = dir / "scenario.json";
  {
    std::ofstream o(scenario, std::ios::binary);
    o << sc.dump(2) << '\n';
  }
  LockstepOptions o;
  o.scenario_path = scenario.string();
  const auto t0 = std::chrono::steady_clock::now();
  const LockstepResult r = run_lockstep(o);
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_run_logs(r, dir);

  const double w0 = en.window_start_s, w1 = en.window_end_s;
  const auto in_window = [&](double t) { return t >= w0 - 1e-9 && t <= w1 + 1e-9; };
  const double epoch_s = static_cast<double>(r.epoch_ns) * 1e-9;
  const std::vector<StateLine> states = state_lines(r.firmware_log, r.epoch_ns);

  // Invariants.
  if (r.collision) c.failures.push_back("collision: " + r.end_reason);
  if (r.end_reason.rfind("scenario done", 0) != 0) c.failures.push_back("the run ended early: " + r.end_reason);
  const json fw = json::parse(r.firmware_config_json);
  const double up = fw.at("ramp").at("up_rate_mps2").get<double>(), down = fw.at("ramp").at("down_rate_mps2").get<double>();
  double max_up = 0, max_down = 0;
  for (std::size_t i = 1; i < r.samples.size(); ++i) {
    const Sample& a = r.samples[i - 1];
    const Sample& b = r.samples[i];
    if (!a.engaged || !b.engaged || !(b.t_s > a.t_s)) continue;  // not allowed: the ramp sits on the measured speed
    const double rate = (b.ramp - a.ramp) / (b.t_s - a.t_s);
    max_up = std::max(max_up, rate);
    max_down = std::max(max_down, -rate);
  }
  if (max_up > up * (1 + 1e-6) + 1e-9) c.failures.push_back("setpoint rose at " + fmt_fixed(max_up, 3) + " m/s^2 > ramp " + fmt_fixed(up, 3));
  if (max_down > down * (1 + 1e-6) + 1e-9)
    c.failures.push_back("setpoint fell at " + fmt_fixed(max_down, 3) + " m/s^2 > ramp " + fmt_fixed(down, 3));

  // The expected fallback and lines.
  std::vector<std::string> entered;  // states entered inside the window, in order
  for (const auto& s : states)
    if (in_window(s.t_s) && (entered.empty() || entered.back() != s.state)) entered.push_back(s.state);
  for (const auto& want : en.expect.states)
    if (std::find(entered.begin(), entered.end(), want) == entered.end())
      c.failures.push_back("state \"" + want + "\" not entered in " + fmt_fixed(w0, 0) + ".." + fmt_fixed(w1, 0) + " s");
  if (!en.expect.only_states.empty())
    for (const auto& s : entered)
      if (std::find(en.expect.only_states.begin(), en.expect.only_states.end(), s) == en.expect.only_states.end())
        c.failures.push_back("unexpected state \"" + s + "\" in " + fmt_fixed(w0, 0) + ".." + fmt_fixed(w1, 0) + " s");
  const std::string final_state = states.empty() ? "" : states.back().state;
  if (!en.expect.final_state.empty() && final_state != en.expect.final_state)
    c.failures.push_back("final state \"" + final_state + "\", expected \"" + en.expect.final_state + "\"");
  auto find_line = [&](const std::vector<std::string>& lines, const std::string& want, double offset_s) -> std::string {
    for (const auto& line : lines) {
      double t = 0;
      if (!parse_time(line, t) || !in_window(t - offset_s)) continue;
      if (line.find(want) != std::string::npos) return line;
    }
    return "";
  };
  std::vector<std::string> lines_found;
  for (const auto& want : en.expect.log) {
    if (find_line(r.firmware_log, want, epoch_s).empty()) c.failures.push_back("no firmware line \"" + want + "\" in the window");
    else lines_found.push_back("`" + want + "`");
  }
  for (const auto& want : en.expect.cruise_log) {
    if (find_line(r.cruise_log, want, 0).empty()) c.failures.push_back("no cruise line \"" + want + "\" in the window");
    else lines_found.push_back("`" + want + "`");
  }
  std::vector<std::string> counters_seen;
  for (const auto& [name, min] : en.expect.counters_min) {
    std::uint64_t value = 0;
    bool known = false;
    for (const auto& [n, v] : r.firmware_counters)
      if (n == name) value = v, known = true;
    if (!known) c.failures.push_back("no firmware counter " + name);
    else if (value < min) c.failures.push_back("counter " + name + " = " + std::to_string(value) + " < " + std::to_string(min));
    counters_seen.push_back(name + "=" + std::to_string(value));
  }
  bool cbf_seen = false;
  double min_gap = std::numeric_limits<double>::infinity();
  for (const auto& s : r.samples) {
    if (in_window(s.t_s) && s.cbf_active) cbf_seen = true;
    if (in_window(s.t_s) && std::isfinite(s.lead_gap_m)) min_gap = std::min(min_gap, s.lead_gap_m);
  }
  if (en.expect.cbf && !cbf_seen) c.failures.push_back("the CBF was never active in the window");

  // The table's cells.
  std::string expected = en.expected;
  if (!expected.empty() && expected.back() != '.') expected += '.';
  if (!en.expect.states.empty()) expected += " Enters: " + join(en.expect.states, ", ") + ".";
  if (!en.expect.only_states.empty()) expected += " Only: " + join(en.expect.only_states, ", ") + ".";
  if (!en.expect.final_state.empty()) expected += " Ends: " + en.expect.final_state + ".";
  c.expected = expected;
  std::string obs = "states: " + (entered.empty() ? std::string("(no change)") : join(entered, " -> "));
  if (!final_state.empty()) obs += "; ends " + final_state;
  if (!lines_found.empty()) obs += "; lines " + join(lines_found, ", ");
  if (!counters_seen.empty()) obs += "; " + join(counters_seen, ", ");
  if (en.expect.cbf || cbf_seen) obs += cbf_seen ? "; CBF active" : "; CBF never active";
  obs += "; collisions " + std::to_string(r.collision ? 1 : 0);
  if (std::isfinite(min_gap)) obs += ", min gap " + fmt_fixed(min_gap, 1) + " m in the window";
  obs += "; ramp max +" + fmt_fixed(max_up) + "/-" + fmt_fixed(max_down) + " m/s^2";
  c.observed = obs;
  return c;
}

std::string cell(const std::string& s) {
  std::string out;
  for (char ch : s) out += ch == '|' ? std::string("\\|") : std::string(1, ch == '\n' ? ' ' : ch);
  return out;
}

}  // namespace

std::vector<FaultCheck> run_fault_matrix(const std::filesystem::path& matrix, const std::filesystem::path& out,
                                         const std::vector<std::string>& only) {
  std::ifstream in(matrix, std::ios::binary);
  if (!in) throw std::invalid_argument(matrix.string() + ": cannot open fault matrix");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string src = matrix.string();
  json m;
  try {
    m = json::parse(ss.str());
  } catch (const json::parse_error& e) {
    fail(src, std::string("not valid JSON: ") + e.what());
  }
  if (!m.is_object()) fail(src, "expected an object");
  for (const auto& [k, _] : m.items())
    if (k != "format" && k != "description" && k != "settle_s" && k != "base" && k != "entries")
      fail(src + ": " + k, "unknown key (known here: format, description, settle_s, base, entries)");
  if (m.value("format", "") != "sail.fault_matrix/1") fail(src + ": format", "expected \"sail.fault_matrix/1\"");
  if (!m.contains("base") || !m["base"].is_object()) fail(src + ": base", "missing (the scenario every entry varies)");
  if (m["base"].contains("faults")) fail(src + ": base.faults", "the base has no faults: each entry gives its own");
  const double settle_s = m.value("settle_s", 15.0);
  if (!(settle_s >= 0 && settle_s <= 3600)) fail(src + ": settle_s", "expected a number 0..3600");
  std::vector<Entry> entries = read_matrix(m, src, settle_s);
  for (const auto& name : only)
    if (std::none_of(entries.begin(), entries.end(), [&](const Entry& e) { return e.name == name; }))
      fail(src, "no entry named " + name);
  std::vector<FaultCheck> checks;
  for (const auto& e : entries) {
    if (!only.empty() && std::find(only.begin(), only.end(), e.name) == only.end()) continue;
    checks.push_back(check_entry(e, m["base"], out / e.name));
  }
  return checks;
}

std::string fault_table_markdown(const std::vector<FaultCheck>& checks) {
  std::string t = "| fault | expected | observed | result |\n| --- | --- | --- | --- |\n";
  for (const auto& c : checks)
    t += "| " + cell(c.name + " (" + c.faults + ")") + " | " + cell(c.expected) + " | " + cell(c.observed) + " | " +
         cell(c.failures.empty() ? std::string("ok") : "FAIL: " + join(c.failures, "; ")) + " |\n";
  return t;
}

}  // namespace sail::bench
