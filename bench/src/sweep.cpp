#include "sail/bench/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "heap.hpp"
#include "sail/bench/lockstep.hpp"
#include "sail/bench/analysis.hpp"
#include "sail/bench/report.hpp"
#include "sail/vehicle_model/params.hpp"
#include "sail/text/json_document.hpp"

namespace sail::bench {

namespace {

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

std::string num(double v) {
  if (!std::isfinite(v)) return "";
  char b[32];
  auto [p, ec] = std::to_chars(b, b + sizeof b, v);
  (void)ec;
  return std::string(b, p);
}

// A field of sweep.csv that is not what sweep_csv_line writes: the column and the text.
struct RowFieldError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void bad_field(const char* column, const std::string& expected, const std::string& text) {
  throw RowFieldError("column " + std::string(column) + ": expected " + expected + ", got \"" + text + "\"");
}

// The whole field as an integer >= 0 that fits T (no sign, no fraction, no trailing text).
template <class T>
T parse_count(const std::string& s, const char* column) {
  T v{};
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || s[0] == '-' || ec != std::errc() || p != s.data() + s.size()) bad_field(column, "an integer >= 0", s);
  return v;
}

// The whole field as a finite number >= min, or NaN for an empty field (no figure).
double parse_num(const std::string& s, const char* column, double min = -INFINITY, double max = INFINITY) {
  if (s.empty()) return std::nan("");
  double v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v) || v < min || v > max) {
    std::string want = "a finite number";
    if (min == 0 && max == 1) want += " in [0, 1]";
    else if (min == 0) want += " >= 0";
    bad_field(column, want + " or an empty field", s);
  }
  return v;
}

// Splits a CSV line whose fields hold no quotes (error texts are quoted, commas kept).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') quoted = false;
      else cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c == '\n' ? ' ' : c;
  }
  return q + "\"";
}

// A JSON scalar as a scenario set's value; throws naming `where` for lists and objects.
vehicle_model::ScenarioSet scenario_set(const std::string& key, const nlohmann::json& v, const std::string& where) {
  if (v.is_number_integer()) return {key, v.get<std::int64_t>()};
  if (v.is_number()) return {key, v.get<double>()};
  if (v.is_boolean()) return {key, v.get<bool>()};
  if (v.is_string()) return {key, v.get<std::string>()};
  bad(where, std::string("expected a number, true/false or a string, got ") + v.type_name());
}

// "traffic.lead.brake.decel_mps2" -> "decel_mps2"; "vsl.schedule[3].mph" -> "mph".
std::string last_part(const std::string& key) {
  const std::size_t dot = key.rfind('.');
  std::string p = dot == std::string::npos ? key : key.substr(dot + 1);
  if (const auto b = p.find('['); b != std::string::npos) p.resize(b);
  return p;
}

// A value in a variation name: the JSON text, with what a folder name must not hold made _.
std::string name_value(const nlohmann::json& v) {
  std::string t = v.is_string() ? v.get<std::string>() : v.dump();
  for (char& c : t)
    if (c == '/' || c == '\\' || c == ' ' || c == ',' || c == '"') c = '_';
  return t;
}

}  // namespace

std::vector<SweepJob> parse_matrix(const std::string& text, const std::filesystem::path& matrix_path,
                                   const std::function<std::string(const std::string&)>& resolve_scenario) {
  const std::string src = matrix_path.string();
  nlohmann::json j;
  try {
    j = sail::text::parse_json_document(text);
  } catch (const std::invalid_argument& e) {
    bad(src, e.what());
  }
  if (!j.is_object()) bad(src, "expected an object with scenarios, seeds, variations");
  for (const auto& [k, _] : j.items())
    if (k != "scenarios" && k != "seeds" && k != "variations" && k != "about")
      bad(src, "unknown key \"" + k + "\" (known: scenarios, seeds, variations, about)");
  if (!j.contains("scenarios") || !j["scenarios"].is_array() || j["scenarios"].empty())
    bad(src + ": scenarios", "expected a non-empty list of scenario names or files");
  std::vector<std::string> scenarios;
  for (std::size_t i = 0; i < j["scenarios"].size(); ++i) {
    const auto& s = j["scenarios"][i];
    if (!s.is_string()) bad(src + ": scenarios[" + std::to_string(i) + "]", "expected a string");
    scenarios.push_back(s.get<std::string>());
  }
  std::vector<std::optional<std::uint64_t>> seeds;
  if (!j.contains("seeds")) {
    seeds.push_back(std::nullopt);
  } else if (j["seeds"].is_array()) {
    for (std::size_t i = 0; i < j["seeds"].size(); ++i) {
      const auto& s = j["seeds"][i];
      if (!s.is_number_unsigned()) bad(src + ": seeds[" + std::to_string(i) + "]", "expected an integer >= 0");
      seeds.push_back(s.get<std::uint64_t>());
    }
    if (seeds.empty()) bad(src + ": seeds", "expected at least one seed");
  } else if (j["seeds"].is_object()) {
    const auto& s = j["seeds"];
    constexpr std::uint64_t kMaxSeeds = 1'000'000;  // a million runs per scenario and variation
    if (!s.contains("from") || !s["from"].is_number_unsigned()) bad(src + ": seeds.from", "expected an integer >= 0");
    if (!s.contains("count") || !s["count"].is_number_unsigned() || s["count"].get<std::uint64_t>() == 0 ||
        s["count"].get<std::uint64_t>() > kMaxSeeds)
      bad(src + ": seeds.count", "expected an integer from 1 to " + std::to_string(kMaxSeeds));
    const std::uint64_t from = s["from"].get<std::uint64_t>(), count = s["count"].get<std::uint64_t>();
    if (count - 1 > UINT64_MAX - from)
      bad(src + ": seeds", "from " + std::to_string(from) + " + count " + std::to_string(count) +
                               " passes the largest seed, " + std::to_string(UINT64_MAX));
    for (std::uint64_t k = 0; k < count; ++k) seeds.push_back(from + k);
  } else {
    bad(src + ": seeds", "expected a list of integers or {\"from\": N, \"count\": M}");
  }
  std::vector<SweepVariation> variations;
  if (!j.contains("variations")) {
    variations.emplace_back();
  } else {
    if (!j["variations"].is_array() || j["variations"].empty()) bad(src + ": variations", "expected a non-empty list");
    for (std::size_t i = 0; i < j["variations"].size(); ++i) {
      const std::string where = src + ": variations[" + std::to_string(i) + "]";
      const auto& v = j["variations"][i];
      if (!v.is_object()) bad(where, "expected an object {name, firmware?, params?, set_params?}");
      SweepVariation var;
      const nlohmann::json* grid = nullptr;
      for (const auto& [k, val] : v.items()) {
        if (k == "name") {
          if (!val.is_string() || val.get<std::string>().empty() ||
              val.get<std::string>().find_first_of("/\\ ,\"") != std::string::npos)
            bad(where + ".name", "expected a non-empty name without / \\ space , or quote (it names a folder)");
          var.name = val.get<std::string>();
        } else if (k == "firmware") {
          if (!val.is_object()) bad(where + ".firmware", "expected a firmware config object");
          var.firmware_config_text = val.dump();
        } else if (k == "params") {
          if (!val.is_string()) bad(where + ".params", "expected a params file path");
          std::filesystem::path p = val.get<std::string>();
          if (p.is_relative()) p = matrix_path.parent_path() / p;
          var.params_path = p.string();
        } else if (k == "set_params") {
          if (!val.is_object() || val.empty()) bad(where + ".set_params", "expected an object {coefficient: value, ...}");
          vehicle_model::VehicleParams scratch = vehicle_model::default_params();
          for (const auto& [key, x] : val.items()) {
            if (!x.is_number()) bad(where + ".set_params." + key, std::string("expected a number, got ") + x.type_name());
            // Checked here so a bad key stops the sweep before any job runs.
            vehicle_model::set_param(scratch, key, x.get<double>(), where + ".set_params");
            var.set_params.emplace_back(key, x.get<double>());
          }
        } else if (k == "set_scenario") {
          if (!val.is_object() || val.empty()) bad(where + ".set_scenario", "expected an object {\"key.path\": value, ...}");
          for (const auto& [key, x] : val.items())
            var.set_scenario.push_back(scenario_set(key, x, where + ".set_scenario." + key));
        } else if (k == "scenarios") {
          if (!val.is_array() || val.empty()) bad(where + ".scenarios", "expected a non-empty list of the matrix's scenarios");
          for (std::size_t n = 0; n < val.size(); ++n) {
            const std::string w = where + ".scenarios[" + std::to_string(n) + "]";
            if (!val[n].is_string()) bad(w, "expected a string");
            if (std::find(scenarios.begin(), scenarios.end(), val[n].get<std::string>()) == scenarios.end())
              bad(w, "\"" + val[n].get<std::string>() + "\" is not one of the matrix's scenarios");
            var.scenarios.push_back(val[n].get<std::string>());
          }
        } else if (k == "grid") {
          if (!val.is_object() || val.empty()) bad(where + ".grid", "expected {\"set_scenario\": {key: [values]}, \"set_params\": {...}}");
          grid = &val;
        } else {
          bad(where, "unknown key \"" + k + "\" (known: name, firmware, params, set_params, set_scenario, scenarios, grid)");
        }
      }
      if (!v.contains("name")) bad(where + ".name", "missing");
      // The grid's product, each point a variation of its own.
      std::vector<SweepVariation> expanded{var};
      if (grid) {
        for (const auto& [part, keys] : grid->items()) {
          const std::string gw = where + ".grid." + part;
          if (part != "set_scenario" && part != "set_params") bad(where + ".grid", "unknown key \"" + part + "\" (known: set_scenario, set_params)");
          if (!keys.is_object() || keys.empty()) bad(gw, "expected an object {key: [values], ...}");
          for (const auto& [key, values] : keys.items()) {
            const std::string kw = gw + "." + key;
            if (!values.is_array() || values.empty()) bad(kw, "expected a non-empty list of values");
            std::vector<SweepVariation> next;
            for (const auto& base : expanded)
              for (std::size_t n = 0; n < values.size(); ++n) {
                const std::string vw = kw + "[" + std::to_string(n) + "]";
                SweepVariation x = base;
                x.name += "_" + last_part(key) + "=" + name_value(values[n]);
                if (part == "set_params") {
                  if (!values[n].is_number()) bad(vw, std::string("expected a number, got ") + values[n].type_name());
                  vehicle_model::VehicleParams scratch = vehicle_model::default_params();
                  vehicle_model::set_param(scratch, key, values[n].get<double>(), gw);
                  x.set_params.emplace_back(key, values[n].get<double>());
                } else {
                  x.set_scenario.push_back(scenario_set(key, values[n], vw));
                }
                next.push_back(std::move(x));
              }
            expanded = std::move(next);
            if (expanded.size() > 100000) bad(where + ".grid", "more than 100000 points");
          }
        }
      }
      for (auto& x : expanded) {
        for (const auto& other : variations)
          if (other.name == x.name) bad(where + ".name", "\"" + x.name + "\" is used twice");
        variations.push_back(std::move(x));
      }
    }
  }
  std::vector<SweepJob> jobs;
  for (const auto& sc : scenarios) {
    const std::string path = resolve_scenario(sc);
    for (std::size_t vi = 0; vi < variations.size(); ++vi) {
      const auto& var = variations[vi];
      if (!var.scenarios.empty() && std::find(var.scenarios.begin(), var.scenarios.end(), sc) == var.scenarios.end()) continue;
      if (!var.set_scenario.empty()) {
        // The scenario's own checks on the set values, before any job runs.
        try {
          (void)vehicle_model::load_scenario(path, var.set_scenario);
        } catch (const vehicle_model::ScenarioError& e) {
          bad(src + ": variation " + var.name + ": set_scenario", e.what());
        }
      }
      for (const auto& seed : seeds) jobs.push_back(SweepJob{jobs.size(), sc, path, seed, var});
    }
  }
  if (jobs.empty()) bad(src, "no job: no variation applies to any of the scenarios");
  return jobs;
}

Shard parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  auto parse = [&](std::string_view s, std::size_t& out) {
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && p == s.data() + s.size() && !s.empty();
  };
  Shard s;
  if (slash == std::string::npos || !parse(std::string_view(text).substr(0, slash), s.index) ||
      !parse(std::string_view(text).substr(slash + 1), s.count) || s.count == 0 || s.index >= s.count)
    throw std::invalid_argument("--shard: expected I/N with 0 <= I < N (e.g. 0/4 for the first of four), got \"" + text +
                                "\"");
  return s;
}

std::string sweep_csv_header() {
  return "job,scenario,variation,seed,rise_count,rise_mean_s,fall_count,fall_mean_s,collisions,min_time_gap_s,"
         "compliance,simulated_s,min_gap_m,cbf_violation_max_m,cbf_violation_max_fraction,cbf_violation_s,hazards,"
         "hazard_v_mps,hazard_gap_m,avoid_min_gap_m,avoidable,wall_s,error";
}

std::string sweep_csv_line(const SweepRow& r) {
  std::ostringstream o;
  o << r.job << ',' << quote(r.scenario) << ',' << quote(r.variation) << ',' << r.seed << ',' << r.rise_count << ','
    << num(r.rise_mean_s) << ',' << r.fall_count << ',' << num(r.fall_mean_s) << ',' << r.collisions << ','
    << num(r.min_time_gap_s) << ',' << num(r.compliance) << ',' << num(r.simulated_s) << ',' << num(r.min_gap_m) << ','
    << num(r.cbf_violation_max_m) << ',' << num(r.cbf_violation_max_fraction) << ',' << num(r.cbf_violation_s) << ','
    << r.hazards << ',' << num(r.hazard_v_mps) << ',' << num(r.hazard_gap_m) << ',' << num(r.avoid_min_gap_m) << ',' << (r.avoidable ? 1 : 0) << ',' << num(r.wall_s) << ','
    << quote(r.error);
  return o.str();
}

std::vector<SweepRow> read_sweep_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::string line;
  if (sail::text::read_line_capped(in, line, 4096) != sail::text::LineRead::line || line != sweep_csv_header())
    throw std::runtime_error(path.string() + ":1: expected the sweep.csv header " + sweep_csv_header());
  std::vector<SweepRow> rows;
  std::size_t n = 1;
  for (sail::text::LineRead got; (got = sail::text::read_line_capped(in, line)) != sail::text::LineRead::end;) {
    ++n;
    if (got == sail::text::LineRead::too_long)
      throw std::runtime_error(path.string() + ":" + std::to_string(n) + ": line longer than " +
                               sail::text::byte_size_text(sail::text::kMaxLineBytes));
    if (line.empty()) continue;
    const auto f = split_csv(line);
    if (f.size() != 23)
      throw std::runtime_error(path.string() + ":" + std::to_string(n) + ": expected 23 fields, got " +
                               std::to_string(f.size()));
    try {
      SweepRow r;
      r.job = parse_count<std::size_t>(f[0], "job");
      r.scenario = f[1];
      r.variation = f[2];
      r.seed = parse_count<std::uint64_t>(f[3], "seed");
      r.rise_count = parse_count<int>(f[4], "rise_count");
      r.rise_mean_s = parse_num(f[5], "rise_mean_s", 0);
      r.fall_count = parse_count<int>(f[6], "fall_count");
      r.fall_mean_s = parse_num(f[7], "fall_mean_s", 0);
      r.collisions = parse_count<int>(f[8], "collisions");
      r.min_time_gap_s = parse_num(f[9], "min_time_gap_s");
      r.compliance = parse_num(f[10], "compliance", 0, 1);
      r.simulated_s = parse_num(f[11], "simulated_s", 0);
      r.min_gap_m = parse_num(f[12], "min_gap_m");
      r.cbf_violation_max_m = parse_num(f[13], "cbf_violation_max_m", 0);
      r.cbf_violation_max_fraction = parse_num(f[14], "cbf_violation_max_fraction", 0);
      r.cbf_violation_s = parse_num(f[15], "cbf_violation_s", 0);
      r.hazards = parse_count<int>(f[16], "hazards");
      r.hazard_v_mps = parse_num(f[17], "hazard_v_mps", 0);
      r.hazard_gap_m = parse_num(f[18], "hazard_gap_m");
      r.avoid_min_gap_m = parse_num(f[19], "avoid_min_gap_m");
      if (f[20] != "0" && f[20] != "1") bad_field("avoidable", "0 or 1", f[20]);
      r.avoidable = f[20] == "1";
      r.wall_s = parse_num(f[21], "wall_s", 0);
      r.error = f[22];
      rows.push_back(r);
    } catch (const RowFieldError& e) {
      throw std::runtime_error(path.string() + ":" + std::to_string(n) + ": " + e.what());
    }
  }
  return rows;
}

std::vector<SweepRow> run_sweep(const std::vector<SweepJob>& all, const Shard& shard, unsigned threads,
                                const std::filesystem::path& out, bool record,
                                const std::function<void(std::size_t, std::size_t)>& on_done) {
  std::vector<const SweepJob*> mine;
  for (const auto& j : all)
    if (j.index % shard.count == shard.index) mine.push_back(&j);
  std::filesystem::create_directories(out);
  std::vector<SweepRow> rows(mine.size());
  std::atomic<std::size_t> next{0};
  std::mutex done_mutex;
  std::size_t done = 0;
  auto worker = [&] {
    for (std::size_t k = next++; k < mine.size(); k = next++) {
      const SweepJob& job = *mine[k];
      SweepRow& row = rows[k];
      row.job = job.index;
      row.scenario = job.scenario;
      row.variation = job.variation.name;
      LockstepOptions o;
      o.scenario_path = job.scenario_path;
      o.seed = job.seed;
      o.params_path = job.variation.params_path;
      o.set_params = job.variation.set_params;
      o.firmware_config_text = job.variation.firmware_config_text;
      o.set_scenario = job.variation.set_scenario;
      const std::string name = std::filesystem::path(job.scenario_path).stem().string();
      try {
        const auto t0 = std::chrono::steady_clock::now();
        const std::filesystem::path dir = out / name / job.variation.name;
        LockstepResult r;
        if (record) {
          r = run_lockstep_to_dir(o, dir / ("seed-" + std::to_string(job.seed.value_or(0))));
        } else {
          r = run_lockstep(o);
          r.run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
        const std::filesystem::path job_dir = dir / ("seed-" + std::to_string(r.run.seed));
        std::filesystem::create_directories(job_dir);
        if (!record) {
          std::ofstream j(job_dir / "report.json", std::ios::binary);
          j << report_json_text(make_report_json(r.run, r.analysis));
        }
        row.seed = r.run.seed;
        row.rise_count = r.analysis.rise.count;
        row.rise_mean_s = r.analysis.rise.mean_s;
        row.fall_count = r.analysis.fall.count;
        row.fall_mean_s = r.analysis.fall.mean_s;
        row.collisions = r.analysis.safety.collisions;
        row.min_time_gap_s = r.analysis.safety.min_time_gap_s;
        row.compliance = r.analysis.compliance;
        row.simulated_s = r.run.simulated_s;
        const Safety& sf = r.analysis.safety;
        row.min_gap_m = sf.min_gap_m;
        row.cbf_violation_max_m = sf.cbf_violation_max_m;
        row.cbf_violation_max_fraction = sf.cbf_violation_max_fraction;
        row.cbf_violation_s = sf.cbf_violation_s;
        row.hazards = sf.hazards;
        row.hazard_v_mps = sf.hazard_v_mps;
        row.hazard_gap_m = sf.hazard_gap_m;
        row.avoid_min_gap_m = sf.avoid_min_gap_m;
        row.avoidable = sf.avoidable();
        row.wall_s = r.run.wall_s;
      } catch (const std::exception& e) {
        row.seed = job.seed.value_or(0);
        row.error = e.what();
        row.rise_mean_s = row.fall_mean_s = row.min_time_gap_s = row.compliance = std::nan("");
        row.min_gap_m = row.cbf_violation_max_m = row.cbf_violation_max_fraction = row.cbf_violation_s = std::nan("");
        row.avoid_min_gap_m = row.hazard_v_mps = row.hazard_gap_m = std::nan("");
      }
      if (on_done) {
        std::lock_guard lock(done_mutex);
        on_done(++done, mine.size());
      }
    }
  };
  std::vector<std::thread> pool;
  const unsigned n = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(std::max<std::size_t>(1, mine.size()))));
  keep_heap_mapped();  // see heap.hpp: two workers ran 1.7x one without it
  for (unsigned t = 0; t < n; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  std::sort(rows.begin(), rows.end(), [](const SweepRow& a, const SweepRow& b) { return a.job < b.job; });
  std::ofstream csv(out / "sweep.csv", std::ios::binary);
  if (!csv) throw std::runtime_error("cannot write " + (out / "sweep.csv").string());
  csv << sweep_csv_header() << '\n';
  for (const auto& r : rows) csv << sweep_csv_line(r) << '\n';
  std::ofstream summary(out / "safety.json", std::ios::binary);
  summary << safety_summary_json(summarise_safety(rows), rows);
  return rows;
}

namespace {

void add_to_bound(SafetyBound& b, const SweepRow& r) {
  ++b.avoidable_runs;
  if (r.cbf_violation_max_m > b.worst_depth_m || !b.worst_depth_job) b.worst_depth_m = r.cbf_violation_max_m, b.worst_depth_job = r.job;
  if (r.cbf_violation_max_fraction > b.worst_depth_fraction || !b.worst_fraction_job)
    b.worst_depth_fraction = r.cbf_violation_max_fraction, b.worst_fraction_job = r.job;
  if (r.cbf_violation_s > b.worst_duration_s || !b.worst_duration_job) b.worst_duration_s = r.cbf_violation_s, b.worst_duration_job = r.job;
}

}  // namespace

SafetySummary summarise_safety(const std::vector<SweepRow>& rows) {
  SafetySummary s;
  for (const SweepRow& r : rows) {
    ++s.runs;
    if (!r.error.empty()) {
      ++s.errors;
      continue;
    }
    if (r.hazards > 0) ++s.with_hazard;
    if (std::isfinite(r.min_gap_m)) s.min_gap_m = std::isnan(s.min_gap_m) ? r.min_gap_m : std::min(s.min_gap_m, r.min_gap_m);
    if (!r.avoidable) {
      ++s.unavoidable;
      s.collisions_unavoidable += r.collisions > 0;
      continue;
    }
    if (r.collisions > 0) {
      ++s.collisions_avoidable;
      s.failures.push_back(r.job);
    }
    add_to_bound(s.bound, r);
    auto it = std::find_if(s.by_scenario.begin(), s.by_scenario.end(), [&](const SafetyBound& b) { return b.scenario == r.scenario; });
    if (it == s.by_scenario.end()) {
      s.by_scenario.emplace_back();
      it = std::prev(s.by_scenario.end());
      it->scenario = r.scenario;
    }
    add_to_bound(*it, r);
  }
  return s;
}

namespace {

const SweepRow* row_of(const std::vector<SweepRow>& rows, const std::optional<std::size_t>& job) {
  if (!job) return nullptr;
  for (const auto& r : rows)
    if (r.job == *job) return &r;
  return nullptr;
}

std::string describe(const SweepRow* r) {
  if (!r) return "-";
  return "job " + std::to_string(r->job) + " (" + r->scenario + ", " + r->variation + ", seed " + std::to_string(r->seed) + ")";
}

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

}  // namespace

namespace {

std::string bound_text(const SafetyBound& b, const std::vector<SweepRow>& rows) {
  return std::to_string(b.avoidable_runs) + " avoidable runs" + (b.scenario.empty() ? "" : " of " + b.scenario) +
         ": the CBF gap t_min v + s_min violated by at most " + fixed(b.worst_depth_m, 2) + " m (" +
         describe(row_of(rows, b.worst_depth_job)) + "), at most " + fixed(100.0 * b.worst_depth_fraction, 1) + "% of the gap (" +
         describe(row_of(rows, b.worst_fraction_job)) + "), for at most " + fixed(b.worst_duration_s, 1) + " s (" +
         describe(row_of(rows, b.worst_duration_job)) + ")\n";
}

}  // namespace

std::string safety_summary_text(const SafetySummary& s, const std::vector<SweepRow>& rows) {
  std::string t;
  const int ran = s.runs - s.errors;
  t += "safety: " + std::to_string(ran) + " runs (" + std::to_string(s.with_hazard) + " with a scripted hazard, " +
       std::to_string(s.unavoidable) + " of them unavoidable at -3.5 m/s^2 after the car's lag), " +
       std::to_string(s.errors) + " failed to run; smallest gap " + fixed(s.min_gap_m, 2) + " m\n";
  t += "collisions: " + std::to_string(s.collisions_avoidable) + " avoidable (failures), " +
       std::to_string(s.collisions_unavoidable) + " unavoidable\n";
  t += "bound over the " + bound_text(s.bound, rows);
  if (s.by_scenario.size() > 1)
    for (const auto& b : s.by_scenario) t += "  " + bound_text(b, rows);
  for (std::size_t job : s.failures) t += "FAIL: avoidable collision in " + describe(row_of(rows, job)) + "\n";
  return t;
}

std::string safety_summary_json(const SafetySummary& s, const std::vector<SweepRow>& rows) {
  auto figure = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  auto job = [&](const std::optional<std::size_t>& j) {
    const SweepRow* r = row_of(rows, j);
    if (!r) return nlohmann::json(nullptr);
    return nlohmann::json{{"job", r->job}, {"scenario", r->scenario}, {"variation", r->variation}, {"seed", r->seed}};
  };
  auto bound = [&](const SafetyBound& b) {
    return nlohmann::json{{"avoidable_runs", b.avoidable_runs},
                          {"cbf_violation_max_m", figure(b.worst_depth_m)},
                          {"cbf_violation_max_fraction", figure(b.worst_depth_fraction)},
                          {"cbf_violation_s", figure(b.worst_duration_s)},
                          {"worst_depth_job", job(b.worst_depth_job)},
                          {"worst_fraction_job", job(b.worst_fraction_job)},
                          {"worst_duration_job", job(b.worst_duration_job)}};
  };
  nlohmann::json failures = nlohmann::json::array();
  for (std::size_t j : s.failures) failures.push_back(job(j));
  nlohmann::json by = nlohmann::json::object();
  for (const auto& b : s.by_scenario) by[b.scenario] = bound(b);
  const nlohmann::json out{{"format", "sail.bench_safety/1"},
                           {"runs", s.runs},
                           {"errors", s.errors},
                           {"with_hazard", s.with_hazard},
                           {"unavoidable", s.unavoidable},
                           {"collisions_avoidable", s.collisions_avoidable},
                           {"collisions_unavoidable", s.collisions_unavoidable},
                           {"min_gap_m", figure(s.min_gap_m)},
                           {"bound", bound(s.bound)},
                           {"bound_by_scenario", by},
                           {"failures", failures}};
  return out.dump(2) + "\n";
}

}  // namespace sail::bench
