// sail-bench: the closed-loop bench. Runs the production firmware against the plant and
// the VSL feed, measures it like the paper does, writes the reports, and gates CI on them.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "sail/bench/bands.hpp"
#include "sail/bench/lockstep.hpp"
#include "sail/vehicle_model/scenario.hpp"

using namespace sail;
namespace fs = std::filesystem;

namespace {

// A scenario argument: a path, or the name of a shipped scenario (i24_morning).
std::string scenario_path(const std::string& arg) {
  if (fs::exists(arg)) return arg;
  const std::string shipped = vm::scenarios_dir() + "/" + arg + (arg.ends_with(".json") ? "" : ".json");
  if (fs::exists(shipped)) return shipped;
  throw std::runtime_error("no scenario " + arg + " (neither a file nor one of " + vm::scenarios_dir() + ")");
}

std::string fmt(double v, int decimals = 2) {
  if (!std::isfinite(v)) return "-";
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

void print_summary(std::FILE* out, const bench::LockstepResult& r, const fs::path& dir) {
  const auto& a = r.analysis;
  std::fprintf(out, "scenario %s  seed %llu  mode %s\n", r.run.scenario.c_str(),
               static_cast<unsigned long long>(r.run.seed), r.run.mode.c_str());
  std::fprintf(out, "simulated %.1f s in %.2f s wall (%.0fx real time); %s\n", r.run.simulated_s, r.run.wall_s,
               r.run.wall_s > 0 ? r.run.simulated_s / r.run.wall_s : 0.0, r.end_reason.c_str());
  std::fprintf(out, "\n%-6s %6s %8s %8s %8s   %s\n", "", "count", "min_s", "max_s", "mean_s", "paper");
  std::fprintf(out, "%-6s %6d %8s %8s %8s   8 events, 3.97-11.50 s, mean 6.21 s\n", "rise", a.rise.count,
               fmt(a.rise.min_s).c_str(), fmt(a.rise.max_s).c_str(), fmt(a.rise.mean_s).c_str());
  std::fprintf(out, "%-6s %6d %8s %8s %8s   6 events, 5.21-8.08 s, mean 6.79 s\n", "fall", a.fall.count,
               fmt(a.fall.min_s).c_str(), fmt(a.fall.max_s).c_str(), fmt(a.fall.mean_s).c_str());
  int constrained = 0, incomplete = 0;
  for (const auto& e : a.events) constrained += e.constrained, incomplete += !e.complete();
  std::fprintf(out, "(%zu events: %d constrained, %d incomplete, not counted)\n", a.events.size(), constrained,
               incomplete);
  std::fprintf(out, "\n%-18s %8s %8s %8s %8s %10s\n", "segment", "pilot_m", "pilot_sd", "ego_m", "ego_sd",
               "reduction");
  for (const auto& v : a.variability)
    std::fprintf(out, "%-18s %8s %8s %8s %8s %9s%%\n", v.segment.c_str(), fmt(v.pilot_mean_mps).c_str(),
                 fmt(v.pilot_std_mps).c_str(), fmt(v.ego_mean_mps).c_str(), fmt(v.ego_std_mps).c_str(),
                 fmt(v.reduction_pct, 1).c_str());
  std::fprintf(out, "(speeds in m/s; reduction: of the coefficient of variation, pilot to ego; paper 10-25%%)\n");
  std::fprintf(out, "\nsafety: %d collisions, min gap %s m, min time gap %s s, CBF active %s%% of engaged time\n",
               a.safety.collisions, fmt(a.safety.min_gap_m).c_str(), fmt(a.safety.min_time_gap_s).c_str(),
               fmt(100.0 * a.safety.cbf_active_fraction, 1).c_str());
  std::fprintf(out, "compliance: %s%% of unconstrained in-corridor engaged time within 1 m/s of v_gr\n",
               fmt(100.0 * a.compliance, 1).c_str());
  if (!dir.empty()) std::fprintf(out, "\nreport: %s\n", (dir / "report.html").c_str());
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

struct RunArgs {
  std::string scenario, out, mode = "lockstep", params, firmware_config;
  std::optional<std::uint64_t> seed;
  double duration = 0;
  bool quiet = false;
};

bench::LockstepOptions lockstep_options(const RunArgs& a) {
  bench::LockstepOptions o;
  o.scenario_path = scenario_path(a.scenario);
  o.seed = a.seed;
  if (a.duration > 0) o.duration_s = a.duration;
  o.params_path = a.params;
  o.firmware_config_path = a.firmware_config;
  return o;
}

int cmd_run(const RunArgs& a) {
  if (a.mode != "lockstep")
    throw std::runtime_error("--mode " + a.mode + " is not available in this build (lockstep only so far)");
  const bench::LockstepOptions o = lockstep_options(a);
  const std::string name = fs::path(o.scenario_path).stem().string();
  const fs::path dir = a.out.empty() ? fs::path("bench-out") / name : fs::path(a.out);
  const auto r = bench::run_lockstep_to_dir(o, dir);
  if (!a.quiet) print_summary(stdout, r, dir);
  return r.collision ? 3 : 0;
}

struct CheckArgs {
  std::string bands = SAIL_BANDS_FILE, out;
  std::vector<std::string> scenarios;
};

int cmd_check(const CheckArgs& a) {
  const nlohmann::json bands = read_json(a.bands);
  std::vector<std::string> names = a.scenarios;
  if (names.empty())
    for (const auto& [name, _] : bands.at("scenarios").items()) names.push_back(name);
  int failures = 0;
  for (const auto& name : names) {
    RunArgs ra;
    ra.scenario = name;
    const bench::LockstepOptions o = lockstep_options(ra);
    bench::LockstepResult r;
    if (a.out.empty()) {
      r = bench::run_lockstep(o);
    } else {
      r = bench::run_lockstep_to_dir(o, fs::path(a.out) / name);
    }
    const auto report = bench::make_report_json(r.run, r.analysis);
    const auto fails = bench::check_bands(bands, name, report);
    std::printf("%-20s %s  (rise %d, fall %d, collisions %d, min time gap %s s)\n", name.c_str(),
                fails.empty() ? "ok  " : "FAIL", r.analysis.rise.count, r.analysis.fall.count,
                r.analysis.safety.collisions, fmt(r.analysis.safety.min_time_gap_s).c_str());
    for (const auto& f : fails) std::printf("    %s\n", f.message.c_str());
    failures += static_cast<int>(fails.size());
  }
  if (failures) std::printf("%d figure(s) out of band (bands: %s)\n", failures, a.bands.c_str());
  return failures ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "sail-bench: the closed-loop bench. Runs the production firmware (sail-firmware's core) against the RAV4\n"
      "plant and the VSL feed, measures rise and fall times, speed variability and safety margins like the\n"
      "paper, writes report.json and report.html, and fails CI when a figure leaves its band.\n\n"
      "  sail-bench run i24_morning                 the paper's morning drive, lockstep, report in bench-out/\n"
      "  sail-bench run step_up --seed 7 --out DIR  any shipped scenario name or a scenario file\n"
      "  sail-bench check                           every scenario of bench/bands.json against its bands\n"};
  app.set_version_flag("--version", std::string("sail-bench ") + SAIL_VERSION);
  app.require_subcommand(1);

  RunArgs ra;
  auto* run = app.add_subcommand("run", "run one scenario closed loop and write its outputs into --out");
  run->add_option("scenario", ra.scenario, "scenario file, or a shipped name (i24_morning, step_up, ...)")->required();
  run->add_option("--out", ra.out, "output folder (default bench-out/<scenario>): bus.log, gps.nmea, vsl.jsonl,\n"
                                   "timeseries.csv, report.json, report.html");
  run->add_option("--mode", ra.mode, "lockstep: plant, firmware and VSL feed in one process on a simulated clock")
      ->check(CLI::IsMember({"lockstep", "processes", "vm"}));
  run->add_option("--seed", ra.seed, "seed (default: the scenario's)");
  run->add_option("--params", ra.params, "vehicle params file (default: the scenario's)");
  run->add_option("--firmware-config", ra.firmware_config, "firmware config JSON (sail-firmware --print-config shows the keys)");
  run->add_option("--duration", ra.duration, "simulated seconds (default: the scenario's)");
  run->add_flag("--quiet", ra.quiet, "no summary table");

  CheckArgs ca;
  auto* check = app.add_subcommand("check", "run the standard scenarios and compare their figures with the bands;\n"
                                            "exit 1 when any figure is out of its band");
  check->add_option("--bands", ca.bands, "bands file")->capture_default_str();
  check->add_option("--out", ca.out, "also write each run's outputs into OUT/<scenario>");
  check->add_option("scenarios", ca.scenarios, "scenarios to check (default: every scenario of the bands file)");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*run) return cmd_run(ra);
    if (*check) return cmd_check(ca);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sail-bench: %s\n", e.what());
    return 2;
  }
  return 0;
}
