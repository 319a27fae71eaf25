#include "sail/bench/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "heap.hpp"
#include "sail/bench/lockstep.hpp"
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

double parse_num(const std::string& s) {
  if (s.empty()) return std::nan("");
  return std::stod(s);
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
    if (!s.contains("from") || !s["from"].is_number_unsigned()) bad(src + ": seeds.from", "expected an integer >= 0");
    if (!s.contains("count") || !s["count"].is_number_unsigned() || s["count"].get<std::uint64_t>() == 0)
      bad(src + ": seeds.count", "expected an integer >= 1");
    for (std::uint64_t k = 0; k < s["count"].get<std::uint64_t>(); ++k) seeds.push_back(s["from"].get<std::uint64_t>() + k);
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
        } else {
          bad(where, "unknown key \"" + k + "\" (known: name, firmware, params, set_params)");
        }
      }
      if (!v.contains("name")) bad(where + ".name", "missing");
      for (const auto& other : variations)
        if (other.name == var.name) bad(where + ".name", "\"" + var.name + "\" is used twice");
      variations.push_back(var);
    }
  }
  std::vector<SweepJob> jobs;
  for (const auto& sc : scenarios) {
    const std::string path = resolve_scenario(sc);
    for (const auto& var : variations)
      for (const auto& seed : seeds) jobs.push_back(SweepJob{jobs.size(), sc, path, seed, var});
  }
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
         "compliance,simulated_s,wall_s,error";
}

std::string sweep_csv_line(const SweepRow& r) {
  std::ostringstream o;
  o << r.job << ',' << quote(r.scenario) << ',' << quote(r.variation) << ',' << r.seed << ',' << r.rise_count << ','
    << num(r.rise_mean_s) << ',' << r.fall_count << ',' << num(r.fall_mean_s) << ',' << r.collisions << ','
    << num(r.min_time_gap_s) << ',' << num(r.compliance) << ',' << num(r.simulated_s) << ',' << num(r.wall_s) << ','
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
    if (f.size() != 14)
      throw std::runtime_error(path.string() + ":" + std::to_string(n) + ": expected 14 fields, got " +
                               std::to_string(f.size()));
    try {
      SweepRow r;
      r.job = std::stoull(f[0]);
      r.scenario = f[1];
      r.variation = f[2];
      r.seed = std::stoull(f[3]);
      r.rise_count = std::stoi(f[4]);
      r.rise_mean_s = parse_num(f[5]);
      r.fall_count = std::stoi(f[6]);
      r.fall_mean_s = parse_num(f[7]);
      r.collisions = std::stoi(f[8]);
      r.min_time_gap_s = parse_num(f[9]);
      r.compliance = parse_num(f[10]);
      r.simulated_s = parse_num(f[11]);
      r.wall_s = parse_num(f[12]);
      r.error = f[13];
      rows.push_back(r);
    } catch (const std::exception&) {
      throw std::runtime_error(path.string() + ":" + std::to_string(n) + ": bad number");
    }
  }
  return rows;
}

std::vector<SweepRow> run_sweep(const std::vector<SweepJob>& all, const Shard& shard, unsigned threads,
                                const std::filesystem::path& out, bool record) {
  std::vector<const SweepJob*> mine;
  for (const auto& j : all)
    if (j.index % shard.count == shard.index) mine.push_back(&j);
  std::filesystem::create_directories(out);
  std::vector<SweepRow> rows(mine.size());
  std::atomic<std::size_t> next{0};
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
        row.wall_s = r.run.wall_s;
      } catch (const std::exception& e) {
        row.seed = job.seed.value_or(0);
        row.error = e.what();
        row.rise_mean_s = row.fall_mean_s = row.min_time_gap_s = row.compliance = std::nan("");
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
  return rows;
}

}  // namespace sail::bench
