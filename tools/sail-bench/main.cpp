// sail-bench: the closed-loop bench. Runs the production firmware against the plant and
// the VSL feed, measures it like the paper does, writes the reports, and gates CI on them.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "sail/bench/bands.hpp"
#include "sail/bench/from_log.hpp"
#include "sail/bench/processes.hpp"
#include "sail/bench/lockstep.hpp"
#include "sail/bench/replay.hpp"
#include "sail/bench/faults.hpp"
#include "sail/bench/sweep.hpp"
#include "sail/cli/exit.hpp"
#include "sail/cli/numbers.hpp"
#include "sail/cli/progress.hpp"
#include "sail/cli/signals.hpp"
#include "sail/vehicle_model/params.hpp"
#include "sail/vehicle_model/scenario.hpp"
#include "sail/text/json_document.hpp"

using namespace sail;
namespace fs = std::filesystem;

namespace {

// A scenario argument: a path, or the name of a shipped scenario (i24_morning).
std::string scenario_path(const std::string& arg) { return vehicle_model::resolve_scenario_path(arg); }

std::string fmt(double v, int decimals = 2) {
  if (!std::isfinite(v)) return "-";
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

// A tolerance as given: 0.005, 0.01, 1e-06.
std::string fmt_g(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// "-" when no plant log said whether the car collided.
std::string collisions_text(const bench::Safety& sf) {
  return sf.collisions_observed ? std::to_string(sf.collisions) : std::string("-");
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
  std::fprintf(out, "(to within %s m/s of v_gr; %zu events: %d constrained, %d incomplete, not counted)\n",
               fmt(a.tolerance_mps, 2).c_str(), a.events.size(), constrained, incomplete);
  std::fprintf(out, "\n%-6s %-9s %6s %8s %8s %8s %9s %9s\n", "", "from", "count", "min_s", "max_s", "mean_s", "lag_mean",
               "lag_max");
  const auto start_line = [&](const char* kind, const char* from, const bench::StartStats& st) {
    std::fprintf(out, "%-6s %-9s %6d %8s %8s %8s %9s %9s\n", kind, from, st.duration.count, fmt(st.duration.min_s).c_str(),
                 fmt(st.duration.max_s).c_str(), fmt(st.duration.mean_s).c_str(), fmt(st.lag.mean_s).c_str(),
                 fmt(st.lag.max_s).c_str());
  };
  start_line("rise", "crossing", a.rise_from_gantry);
  start_line("rise", "feed", a.rise_from_feed);
  start_line("fall", "crossing", a.fall_from_gantry);
  start_line("fall", "feed", a.fall_from_feed);
  std::fprintf(out, "(the counted events again, from what made the new limit apply: the ego crossing the gantry's\n"
                    " threshold, or the feed posting it at a gantry already reached; lag: from there to the ingestion)\n");
  std::fprintf(out, "\n%-18s %8s %8s %8s %8s %10s\n", "segment", "pilot_m", "pilot_sd", "ego_m", "ego_sd",
               "reduction");
  for (const auto& v : a.variability)
    std::fprintf(out, "%-18s %8s %8s %8s %8s %9s%%\n", v.segment.c_str(), fmt(v.pilot_mean_mps).c_str(),
                 fmt(v.pilot_std_mps).c_str(), fmt(v.ego_mean_mps).c_str(), fmt(v.ego_std_mps).c_str(),
                 fmt(v.reduction_pct, 1).c_str());
  std::fprintf(out, "(speeds in m/s; reduction: of the coefficient of variation, pilot to ego; paper 10-25%%)\n");
  std::fprintf(out, "\nsafety: %s collisions, min gap %s m, min time gap %s s, CBF active %s%% of engaged time\n",
               collisions_text(a.safety).c_str(), fmt(a.safety.min_gap_m).c_str(), fmt(a.safety.min_time_gap_s).c_str(),
               fmt(100.0 * a.safety.cbf_active_fraction, 1).c_str());
  std::fprintf(out, "CBF gap t_min v + s_min: violated by at most %s m (%s%%), for %s s\n",
               fmt(a.safety.cbf_violation_max_m).c_str(), fmt(100.0 * a.safety.cbf_violation_max_fraction, 1).c_str(),
               fmt(a.safety.cbf_violation_s, 1).c_str());
  if (a.safety.hazards > 0)
    std::fprintf(out, "hazard at %s s (gap %s m, %s -> %s m/s): braking at -3.5 m/s^2 after the car's lag keeps %s m: %s\n",
                 fmt(a.safety.hazard_t_s).c_str(), fmt(a.safety.hazard_gap_m).c_str(), fmt(a.safety.hazard_v_mps).c_str(),
                 fmt(a.safety.hazard_lead_v_mps).c_str(), fmt(a.safety.avoid_min_gap_m).c_str(),
                 a.safety.avoidable() ? "avoidable" : "unavoidable");
  std::fprintf(out, "compliance: %s%% of unconstrained in-corridor engaged time within 1 m/s of v_gr\n",
               fmt(100.0 * a.compliance, 1).c_str());
  if (!dir.empty()) std::fprintf(out, "\nreport: %s\n", (dir / "report.html").c_str());
}

// A whole file of the user's (bands, a run's JSON, a matrix), read with a bound.
std::string slurp(const std::string& path) {
  sail::text::FileText f = sail::text::read_file_capped(path);
  if (f.open_failed) throw std::runtime_error("cannot open " + path);
  if (!f) throw std::runtime_error(path + ": " + f.problem);
  return std::move(f.text);
}

nlohmann::json read_json(const std::string& path) {
  const std::string text = slurp(path);
  try {
    return sail::text::parse_json_document(text);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

struct RunArgs {
  std::string scenario, out, mode = "lockstep", params, firmware_config;
  std::vector<std::string> set_params;  // KEY=VALUE
  std::optional<std::uint64_t> seed;
  double duration = 0;
  std::optional<double> settle_tolerance;  // m/s; default the analysis' 0.5
  bool quiet = false;
  // hil: the bench PC's side of a bench with the controller on another machine.
  std::string bus = "socketcan:can0", gps = "serial:/dev/ttyUSB0?baud=9600", vsl_listen = "0.0.0.0:8080";
  double controller_timeout = 60;
  std::string hil_flag_given;  // the first hil-only option on the command line, "" if none
};

// What every mode takes from the run's arguments (LockstepOptions, ProcessesOptions).
template <class Options>
void set_run_options(Options& o, const RunArgs& a) {
  o.scenario_path = scenario_path(a.scenario);
  o.seed = a.seed;
  if (a.duration > 0) o.duration_s = a.duration;
  o.params_path = a.params;
  o.firmware_config_path = a.firmware_config;
  if (a.settle_tolerance) o.analysis.tolerance_mps = *a.settle_tolerance;
}

bench::LockstepOptions lockstep_options(const RunArgs& a) {
  bench::LockstepOptions o;
  set_run_options(o, a);
  vehicle_model::VehicleParams scratch = vehicle_model::default_params();
  for (const auto& kv : a.set_params) {
    const std::size_t eq = kv.find('=');
    double value = 0;
    const char* end = kv.data() + kv.size();
    bool ok = eq != std::string::npos && eq > 0;
    if (ok) {
      const auto [p, ec] = std::from_chars(kv.data() + eq + 1, end, value);
      ok = ec == std::errc() && p == end;
    }
    if (!ok)
      throw std::invalid_argument("--set-param: expected KEY=VALUE (e.g. powertrain_tau_s=1.0), got \"" + kv + "\"");
    const std::string key = kv.substr(0, eq);
    vehicle_model::set_param(scratch, key, value, "--set-param");  // a bad key or value fails before the run
    o.set_params.emplace_back(key, value);
  }
  return o;
}

// ---- real-time modes (processes, vm) and report DIR ----------------------------------

// The summary table of a report rebuilt from a log (print_summary's layout).
void print_log_summary(std::FILE* out, const bench::ReportFromLog& r, const fs::path& dir, const std::string& how) {
  bench::LockstepResult l;
  l.run = r.run;
  l.analysis = r.analysis;
  l.end_reason = how;
  print_summary(out, l, dir);
  if (!r.stats.has_plant_log)
    std::fprintf(out, "(no plant log: pilot speed and lead gap are empty, so variability and the gap figures are null)\n");
}

// Prints each process that failed: its status and its last stderr lines.
void print_process_problems(const bench::ProcessesResult& r) {
  for (const auto& p : r.processes) {
    if (p.ok) continue;
    std::fprintf(stderr, "sail-bench: %s: %s%s%s\n", p.name.c_str(), p.status.c_str(),
                 p.ended_early ? " (ended during the run)" : "", p.needed_sigkill ? " (did not stop on SIGINT: SIGKILL)" : "");
    for (const auto& l : p.stderr_tail) std::fprintf(stderr, "    %s\n", l.c_str());
  }
  if (!r.problem.empty()) std::fprintf(stderr, "sail-bench: run failed: %s\n", r.problem.c_str());
}

bench::ProcessesOptions processes_options(const RunArgs& a, const std::string& mode) {
  bench::ProcessesOptions o;
  set_run_options(o, a);
  o.mode = mode;
  o.progress = !a.quiet;
  // SIGINT/SIGTERM during a real-time run: stop the processes in order, keep the report.
  o.stop_requested = &sail::cli::stop_requested();
  sail::cli::stop_on_signals();
  return o;
}

int finish_processes(const bench::ProcessesResult& r, const RunArgs& a, const fs::path& dir) {
  if (r.have_report && !a.quiet) print_log_summary(stdout, r.report, dir, "real time, " + std::to_string(r.processes.size()) + " processes");
  if (!r.all_ok) {
    print_process_problems(r);
    return 1;
  }
  return r.report.analysis.safety.collisions > 0 ? 3 : 0;
}

// A processes or hil run with its progress line on a terminal (unless --quiet): the
// scenario's seconds done of its duration, ended before the summary is printed.
int run_processes_mode(bench::ProcessesOptions o, const RunArgs& a, const fs::path& dir) {
  sail::cli::ProgressLine progress("sail-bench: scenario ", "s");
  if (!a.quiet) o.on_tick = [&progress](double t, double duration) { progress.update(t, duration); };
  o.on_message = [&progress](const std::string& line) { progress.print(line); };
  const bench::ProcessesResult r = bench::run_processes_to_dir(o, dir);
  progress.finish();
  return finish_processes(r, a, dir);
}

// vm mode. On the host: tests/qemu/run boots the guest and runs tests/qemu/bench_run.sh, which
// runs this same command in the guest (SAIL_QEMU_GUEST=1 there), with the outputs written to the
// run's read-write share and copied back into DIR (SAIL_QEMU_OUT_HOST). In the guest: the
// processes mode on the guest's real vcan0, recorded by candump -L.
int run_vm(const RunArgs& a, const fs::path& dir) {
  const char* in_guest = std::getenv("SAIL_QEMU_GUEST");
  if (in_guest && std::string(in_guest) == "1") {
    bench::ProcessesOptions o = processes_options(a, "vm");
    o.bus = "socketcan:vcan0";
    o.startup_timeout_s = 60;  // process start-up in a TCG guest takes seconds under load
    return run_processes_mode(o, a, dir);
  }
  const fs::path source = fs::path(SAIL_BANDS_FILE).parent_path().parent_path();
  const char* run_env = std::getenv("SAIL_QEMU_RUN");
  const fs::path vm_run = run_env ? fs::path(run_env) : source / "tests/qemu/run";
  const fs::path guest_script = vm_run.parent_path() / "bench_run.sh";
  if (!fs::exists(vm_run) || !fs::exists(guest_script))
    throw std::runtime_error("no VM harness at " + vm_run.string() + " (set SAIL_QEMU_RUN to tests/qemu/run)");
  fs::create_directories(dir);
  std::vector<std::string> args{"bash", vm_run.string(), guest_script.string(), bench::own_bin_dir().string(),
                                fs::absolute(scenario_path(a.scenario)).string()};
  auto add = [&](const char* flag, const std::string& v) { args.insert(args.end(), {flag, v}); };
  if (a.seed) add("--seed", std::to_string(*a.seed));
  if (a.duration > 0) add("--duration", fmt(a.duration, 3));
  if (!a.params.empty()) add("--params", fs::absolute(a.params).string());
  if (!a.firmware_config.empty()) add("--firmware-config", fs::absolute(a.firmware_config).string());
  if (a.settle_tolerance) add("--settle-tolerance", fmt(*a.settle_tolerance, 6));
  if (a.quiet) args.push_back("--quiet");
  ::setenv("SAIL_QEMU_OUT_HOST", fs::absolute(dir).c_str(), 1);
  if (!std::getenv("SAIL_QEMU_TIMEOUT")) {
    const double duration = a.duration > 0 ? a.duration : vehicle_model::load_scenario(scenario_path(a.scenario)).duration_s;
    ::setenv("SAIL_QEMU_TIMEOUT", std::to_string(static_cast<int>(duration) + 180).c_str(), 1);
  }
  if (!a.quiet) std::fprintf(stderr, "sail-bench: booting the VM (%s)\n", vm_run.c_str());
  // The guest's stderr (progress, failures) is kept in DIR/logs/vm.stderr; its last lines
  // are shown here. The summary is rebuilt on the host from the outputs that came back.
  fs::create_directories(dir / "logs");
  bench::ChildProcess vm_proc("tests/qemu/run", args, dir / "logs" / "vm.stderr");
  vm_proc.wait_for(std::chrono::hours(24));
  const int rc = vm_proc.term_signal() ? 1 : vm_proc.exit_code();
  if (rc != 0 && rc != 3) {
    for (const auto& l : vm_proc.last_lines()) std::fprintf(stderr, "  vm: %s\n", l.c_str());
    std::fprintf(stderr, "sail-bench: the vm run failed: tests/qemu/run %s (124: guest timeout, 125: VM failure)\n",
                 vm_proc.status_text().c_str());
    return 1;
  }
  if (!a.quiet && fs::exists(dir / "report.json")) {
    bench::ReportFromLogOptions o;
    const nlohmann::json j = read_json((dir / "report.json").string());
    o.scenario = j.value("scenario", "");
    o.seed = j.value("seed", std::uint64_t{0});
    o.mode = "vm";
    o.wall_s = j.value("wall_s", 0.0);
    o.analysis.tolerance_mps = j.value("settle_tolerance_mps", o.analysis.tolerance_mps);
    print_log_summary(stdout, bench::report_from_log_dir(dir, o), dir, "real time in the VM, vcan0, candump -L");
  }
  return rc;
}

int cmd_run_real_time(const RunArgs& a) {
  const std::string name = fs::path(scenario_path(a.scenario)).stem().string();
  const fs::path dir = a.out.empty() ? fs::path("bench-out") / name : fs::path(a.out);
  if (a.mode == "vm") return run_vm(a, dir);
  if (a.mode == "hil") {
    bench::ProcessesOptions o = processes_options(a, "hil");
    o.external_controller = true;
    o.bus = a.bus;
    o.gps_out = a.gps;
    o.vsl_listen = a.vsl_listen;
    o.controller_timeout_s = a.controller_timeout;
    return run_processes_mode(o, a, dir);
  }
  return run_processes_mode(processes_options(a, "processes"), a, dir);
}

struct ReportArgs {
  std::string dir, plant_log, scenario, mode, bands;
  std::optional<std::uint64_t> seed;
  std::optional<double> settle_tolerance;
  bool quiet = false, force = false;
};

// "a, b, c and 4 more": the first few of a list.
std::string first_few(const std::vector<std::string>& items, std::size_t shown = 6) {
  std::string out;
  for (std::size_t i = 0; i < items.size() && i < shown; ++i) out += (i ? ", " : "") + items[i];
  if (items.size() > shown) out += " and " + std::to_string(items.size() - shown) + " more";
  return out;
}

int cmd_report(const ReportArgs& a) {
  if (a.settle_tolerance) bench::check_settle_tolerance(*a.settle_tolerance, "--settle-tolerance");
  bench::ReportFromLogOptions o;
  // Rebuilding a run's folder keeps what its report.json said about the run.
  const fs::path old = fs::path(a.dir) / "report.json";
  nlohmann::json old_report;
  if (fs::exists(old)) {
    const nlohmann::json j = read_json(old.string());
    old_report = j;
    if (j.contains("scenario") && j["scenario"].is_string()) o.scenario = j["scenario"].get<std::string>();
    if (j.contains("seed") && j["seed"].is_number_unsigned()) o.seed = j["seed"].get<std::uint64_t>();
    if (j.contains("mode") && j["mode"].is_string()) o.mode = j["mode"].get<std::string>();
    if (j.contains("wall_s") && j["wall_s"].is_number()) o.wall_s = j["wall_s"].get<double>();
    if (j.contains("settle_tolerance_mps") && j["settle_tolerance_mps"].is_number())
      o.analysis.tolerance_mps = j["settle_tolerance_mps"].get<double>();
  }
  // A lockstep folder's run.json says what its analysis knew beside the logs (postings,
  // hazards, the firmware's threshold and CBF gap): the same figures again.
  const fs::path run_json = fs::path(a.dir) / "run.json";
  if (fs::exists(run_json)) {
    const nlohmann::json j = read_json(run_json.string());
    if (j.contains("analysis")) bench::apply_analysis_context(j["analysis"], o.analysis, run_json.string());
  }
  if (a.settle_tolerance) o.analysis.tolerance_mps = *a.settle_tolerance;
  if (!a.scenario.empty()) o.scenario = a.scenario;
  if (a.seed) o.seed = *a.seed;
  if (!a.mode.empty()) o.mode = a.mode;
  o.plant_log = a.plant_log;
  o.warn = [](const std::string& w) { std::fprintf(stderr, "sail-bench: %s\n", w.c_str()); };
  const bench::ReportFromLog r = bench::rebuild_report_from_log_dir(a.dir, o);
  // Never lose silently what the folder's report had (the pilot's and the gaps' figures
  // come from plant.csv): refuse, and keep the old files, unless --force.
  if (!old_report.is_null()) {
    const auto lost = bench::figures_lost(old_report, bench::make_report_json(r.run, r.analysis));
    if (!lost.empty() && !a.force) {
      std::fprintf(stderr,
                   "sail-bench: %s has %zu figure(s) the rebuild from the logs cannot produce%s: %s; kept %s, "
                   "report.html and timeseries.csv as they were (--force rebuilds them without those figures)\n",
                   old.c_str(), lost.size(),
                   r.stats.has_plant_log ? "" : (" (no plant log: " + (fs::path(a.dir) / "plant.csv").string() + ")").c_str(),
                   first_few(lost).c_str(), old.filename().c_str());
      return 1;
    }
    if (!lost.empty())
      std::fprintf(stderr, "sail-bench: --force: %zu figure(s) of the old %s dropped: %s\n", lost.size(), old.c_str(),
                   first_few(lost).c_str());
  }
  bench::write_report_from_log(a.dir, r);
  if (!r.stats.has_plant_log)
    std::fprintf(stderr, "sail-bench: no plant log (%s/plant.csv or --plant-log): pilot speed and lead gap are empty\n",
                 a.dir.c_str());
  if (!a.quiet) {
    std::printf("rebuilt from %s/bus.log: %llu frames (%llu SPEED, %llu telemetry, %llu ACC_CONTROL, %llu bad checksum, "
                "%llu bad length, %llu out of order)%s%s\n",
                a.dir.c_str(), static_cast<unsigned long long>(r.stats.frames),
                static_cast<unsigned long long>(r.stats.speed_frames),
                static_cast<unsigned long long>(r.stats.telemetry_frames),
                static_cast<unsigned long long>(r.stats.acc_frames),
                static_cast<unsigned long long>(r.stats.bad_checksum), static_cast<unsigned long long>(r.stats.bad_length),
                static_cast<unsigned long long>(r.stats.out_of_order), r.plant_log_path.empty() ? "" : " + ",
                r.plant_log_path.c_str());
    print_log_summary(stdout, r, a.dir, "rebuilt from the bus log");
  } else if (r.stats.bad_checksum + r.stats.bad_length + r.stats.out_of_order > 0) {
    std::fprintf(stderr, "sail-bench: %s/bus.log: frames dropped or late: %llu bad checksum, %llu bad length, %llu out of order\n",
                 a.dir.c_str(), static_cast<unsigned long long>(r.stats.bad_checksum),
                 static_cast<unsigned long long>(r.stats.bad_length), static_cast<unsigned long long>(r.stats.out_of_order));
  }
  if (a.bands.empty()) return 0;
  // The figures against the bands of the report's scenario (real-time modes loosened).
  bench::BandsContext context;
  if (!r.stats.has_plant_log) context.safety_not_observed = "no plant log, and the bus shows neither a collision nor the lead gap";
  const auto fails =
      bench::check_bands(read_json(a.bands), r.run.scenario, bench::make_report_json(r.run, r.analysis), context);
  std::printf("%-20s %s  (mode %s, rise %d, fall %d, collisions %s, min time gap %s s)\n", r.run.scenario.c_str(),
              fails.empty() ? "ok  " : "FAIL", r.run.mode.c_str(), r.analysis.rise.count, r.analysis.fall.count,
              collisions_text(r.analysis.safety).c_str(), fmt(r.analysis.safety.min_time_gap_s).c_str());
  for (const auto& f : fails) std::printf("    %s\n", f.message.c_str());
  if (!fails.empty()) std::printf("%zu figure(s) out of band (bands: %s)\n", fails.size(), a.bands.c_str());
  return fails.empty() ? 0 : 1;
}

int cmd_run(const RunArgs& a) {
  if (a.settle_tolerance) bench::check_settle_tolerance(*a.settle_tolerance, "--settle-tolerance");
  if (a.mode != "hil" && !a.hil_flag_given.empty())
    throw std::invalid_argument(a.hil_flag_given + ": hil mode only (--mode hil)");
  if (a.mode != "lockstep" && !a.set_params.empty())
    throw std::invalid_argument("--set-param: lockstep mode only (for --mode " + a.mode +
                                ", write the coefficients into a params file and pass --params)");
  if (a.mode != "lockstep") return cmd_run_real_time(a);
  const bench::LockstepOptions o = lockstep_options(a);
  const std::string name = fs::path(o.scenario_path).stem().string();
  const fs::path dir = a.out.empty() ? fs::path("bench-out") / name : fs::path(a.out);
  const auto r = bench::run_lockstep_to_dir(o, dir);
  if (!a.quiet) print_summary(stdout, r, dir);
  return r.collision ? 3 : 0;
}

struct CheckArgs {
  std::string bands = SAIL_BANDS_FILE, out, params, firmware_config;
  std::vector<std::string> scenarios, figures, set_params;
};

// The bands of the named figure groups only (rise, fall, variability, safety,
// target_before_gantry): what a caller gates on while the rest is only reported.
nlohmann::json select_figures(nlohmann::json bands, const std::vector<std::string>& figures) {
  if (figures.empty()) return bands;
  for (auto& [name, sc] : bands.at("scenarios").items()) {
    if (!sc.is_object()) continue;
    nlohmann::json kept = nlohmann::json::object();
    for (const auto& f : figures)
      if (sc.contains(f)) kept[f] = sc[f];
    sc = kept;
  }
  return bands;
}

int cmd_check(const CheckArgs& a) {
  const nlohmann::json bands = select_figures(read_json(a.bands), a.figures);
  // Durations are measured to the tolerance the bands were written for.
  const double tolerance = bench::bands_settle_tolerance(bands, a.bands);
  std::vector<std::string> names = a.scenarios;
  if (names.empty())
    for (const auto& [name, _] : bands.at("scenarios").items()) names.push_back(name);
  if (names.empty()) {
    std::printf("cannot judge anything: %s has no scenario (nothing would be checked)\n", a.bands.c_str());
    return 1;
  }
  int failures = 0;
  for (const auto& name : names) {
    RunArgs ra;
    ra.scenario = name;
    ra.params = a.params;
    ra.set_params = a.set_params;
    ra.firmware_config = a.firmware_config;
    ra.settle_tolerance = tolerance;
    const bench::LockstepOptions o = lockstep_options(ra);
    bench::LockstepResult r;
    if (a.out.empty()) {
      r = bench::run_lockstep(o);
    } else {
      r = bench::run_lockstep_to_dir(o, fs::path(a.out) / name);
    }
    const auto report = bench::make_report_json(r.run, r.analysis);
    std::vector<bench::BandFailure> fails;
    const auto& sc = bands.at("scenarios");
    if (!a.figures.empty() && sc.contains(name) && sc[name].is_object() && sc[name].empty()) {
      std::string list;
      for (const auto& f : a.figures) list += (list.empty() ? "" : ",") + f;
      fails.push_back({name, name + ": no bands for --figures " + list + " (nothing would be checked)"});
    } else {
      fails = bench::check_bands(bands, name, report);
    }
    std::printf("%-20s %s  (rise %d, fall %d, collisions %d, min time gap %s s)\n", name.c_str(),
                fails.empty() ? "ok  " : "FAIL", r.analysis.rise.count, r.analysis.fall.count,
                r.analysis.safety.collisions, fmt(r.analysis.safety.min_time_gap_s).c_str());
    for (const auto& f : fails) std::printf("    %s\n", f.message.c_str());
    failures += static_cast<int>(fails.size());
  }
  if (failures) std::printf("%d figure(s) out of band (bands: %s)\n", failures, a.bands.c_str());
  return failures ? 1 : 0;
}

// run.json's epoch_ns: whole nanoseconds >= 0 that fit the clock's int64.
std::int64_t epoch_ns_of(const nlohmann::json& v, const fs::path& file) {
  const bool ok = v.is_number_integer() && (v.is_number_unsigned() ? v.get<std::uint64_t>() <= INT64_MAX
                                                                    : v.get<std::int64_t>() >= 0);
  if (!ok) throw std::invalid_argument(file.string() + ": epoch_ns: expected an integer of nanoseconds >= 0, got " + v.dump());
  return v.get<std::int64_t>();
}

struct ReplayArgs {
  std::string log, gps, vsl, firmware_config, out;
  std::optional<std::int64_t> start_ns;
  double time_tolerance = 0, value_tolerance = 0;
};

int cmd_replay(const ReplayArgs& a) {
  bench::ReplayOptions o;
  fs::path log = a.log;
  if (fs::is_directory(log)) log /= "bus.log";
  o.bus_log = log;
  const fs::path dir = log.parent_path().empty() ? fs::path(".") : log.parent_path();
  // A bench run folder carries its other recordings and run.json beside the bus log.
  nlohmann::json run;
  if (fs::exists(dir / "run.json")) run = read_json((dir / "run.json").string());
  if (!a.gps.empty()) o.gps = a.gps;
  else if (fs::exists(dir / "gps.nmea")) o.gps = dir / "gps.nmea";
  if (!a.vsl.empty()) o.vsl = a.vsl;
  else if (fs::exists(dir / "vsl.jsonl")) o.vsl = dir / "vsl.jsonl";
  if (!a.firmware_config.empty()) o.firmware_config_text = slurp(a.firmware_config);
  else if (run.contains("firmware_config")) o.firmware_config_text = run["firmware_config"].dump();
  if (!a.out.empty()) o.out = a.out;
  o.time_tolerance_s = a.time_tolerance;
  o.value_tolerance = a.value_tolerance;
  if (a.start_ns) o.start_ns = a.start_ns;
  else if (run.contains("epoch_ns")) o.start_ns = epoch_ns_of(run["epoch_ns"], dir / "run.json");
  o.warn = [](const std::string& w) { std::fprintf(stderr, "sail-bench: %s\n", w.c_str()); };

  const bench::ReplayResult r = bench::replay_firmware(o);
  std::printf("replayed %s: %zu CAN frames, %zu NMEA sentences, %zu VSL responses in\n", o.bus_log.c_str(),
              r.inputs_frames, r.inputs_sentences, r.inputs_vsl);
  std::string counters;
  for (const auto& [name, value] : r.firmware_counters)
    if (value > 0) counters += (counters.empty() ? "" : ", ") + name + " " + std::to_string(value);
  std::printf("firmware counters: %s\n", counters.empty() ? "all 0" : counters.c_str());
  if (r.bad_lines > 0)
    std::printf("not exact: %llu line(s) of %s could not be read (named on stderr): the firmware was not given every "
                "recorded input\n",
                static_cast<unsigned long long>(r.bad_lines), o.bus_log.c_str());
  const bool tolerant = a.time_tolerance > 0 || a.value_tolerance > 0;
  std::printf("ACC_CONTROL: %zu recorded, %zu replayed, %zu identical", r.recorded_frames, r.replayed_frames,
              r.identical_frames);
  if (tolerant)
    std::printf(", %zu within tolerance (time %s s, value %s)", r.matching_frames, fmt_g(a.time_tolerance).c_str(),
                fmt_g(a.value_tolerance).c_str());
  std::printf("\n");
  std::printf("%-22s %14s\n", "signal", "max |error|");
  std::string integrity;
  for (const auto& s : r.signals) {
    if (s.integrity) {
      integrity += (integrity.empty() ? "" : ", ") + s.signal;
      std::printf("%-22s %14.6g   integrity (checksum/counter): not a signal error, %zu frame(s) differ\n",
                  s.signal.c_str(), s.max_abs_error, s.frames_differing);
    } else {
      std::printf("%-22s %14.6g\n", s.signal.c_str(), s.max_abs_error);
    }
  }
  if (tolerant) std::printf("max |time error|: %.6f s\n", r.max_time_error_s);
  if (r.first_telemetry_divergence)
    std::printf("telemetry first differs: frame %zu (id 0x%X) at t = %.3f s\n", r.first_telemetry_divergence->index,
                r.first_telemetry_divergence->id, r.first_telemetry_divergence->t_s);
  if (r.first_divergence) {
    const auto& d = *r.first_divergence;
    std::printf("first divergence: frame %zu at t = %.3f s, %s: recorded %.6g, replayed %.6g\n", d.index, d.t_s,
                d.signal.c_str(), d.recorded, d.replayed);
    return 1;
  }
  if (r.bad_lines > 0) return 1;
  if (r.identical_frames == r.recorded_frames)
    std::printf("exact: the firmware reproduces the recorded ACC_CONTROL stream\n");
  else
    std::printf("within tolerance: every replayed ACC_CONTROL frame matches its recorded one to %s s and %s "
                "(%zu not byte for byte; checksum and counter signals not compared)\n",
                fmt_g(a.time_tolerance).c_str(), fmt_g(a.value_tolerance).c_str(), r.recorded_frames - r.identical_frames);
  return r.exact() ? 0 : 1;
}

struct SweepArgs {
  std::string matrix, out, shard = "0/1";
  unsigned jobs = 1;
  bool record = false;
};

// Per (scenario, variation): the seeds' rows summarised.
void print_sweep_table(const std::vector<bench::SweepRow>& rows) {
  struct Acc {
    int runs = 0, errors = 0, collisions = 0;
    double rise = 0, fall = 0, min_gap = INFINITY, sim = 0, wall = 0;
    int nrise = 0, nfall = 0;
  };
  std::vector<std::pair<std::string, Acc>> groups;
  for (const auto& r : rows) {
    const std::string key = r.scenario + " / " + r.variation;
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == key; });
    if (it == groups.end()) it = groups.insert(groups.end(), {key, Acc{}});
    Acc& a = it->second;
    ++a.runs;
    if (!r.error.empty()) {
      ++a.errors;
      continue;
    }
    a.collisions += r.collisions;
    if (std::isfinite(r.rise_mean_s)) a.rise += r.rise_mean_s, ++a.nrise;
    if (std::isfinite(r.fall_mean_s)) a.fall += r.fall_mean_s, ++a.nfall;
    if (std::isfinite(r.min_time_gap_s)) a.min_gap = std::min(a.min_gap, r.min_time_gap_s);
    a.sim += r.simulated_s;
    a.wall += r.wall_s;
  }
  std::printf("%-34s %5s %6s %11s %11s %10s %12s\n", "scenario / variation", "runs", "errors", "rise_mean_s",
              "fall_mean_s", "collisions", "min_tgap_s");
  for (const auto& [key, a] : groups)
    std::printf("%-34s %5d %6d %11s %11s %10d %12s\n", key.c_str(), a.runs, a.errors,
                fmt(a.nrise ? a.rise / a.nrise : NAN).c_str(), fmt(a.nfall ? a.fall / a.nfall : NAN).c_str(),
                a.collisions, fmt(std::isfinite(a.min_gap) ? a.min_gap : NAN).c_str());
}

int cmd_sweep(const SweepArgs& a) {
  const auto jobs = bench::parse_matrix(slurp(a.matrix), a.matrix, scenario_path);
  const bench::Shard shard = bench::parse_shard(a.shard);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t shard_jobs = 0;
  for (const auto& j : jobs) shard_jobs += j.index % shard.count == shard.index;
  sail::cli::ProgressLine progress("sail-bench: sweep ", "jobs");
  progress.update(0, static_cast<double>(shard_jobs));
  const auto rows = bench::run_sweep(jobs, shard, a.jobs, a.out, a.record, [&](std::size_t done, std::size_t total) {
    progress.update(static_cast<double>(done), static_cast<double>(total));
  });
  progress.finish();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double sim = 0;
  int errors = 0;
  for (const auto& r : rows) sim += r.simulated_s, errors += !r.error.empty();
  std::printf("shard %zu/%zu: %zu of %zu jobs on %u threads, %.0f simulated s in %.2f s wall (%.0fx real time)\n",
              shard.index, shard.count, rows.size(), jobs.size(), a.jobs, sim, wall, wall > 0 ? sim / wall : 0.0);
  print_sweep_table(rows);
  for (const auto& r : rows)
    if (!r.error.empty()) std::fprintf(stderr, "sail-bench: job %zu (%s, %s, seed %llu): %s\n", r.job, r.scenario.c_str(),
                                       r.variation.c_str(), static_cast<unsigned long long>(r.seed), r.error.c_str());
  const bench::SafetySummary safety = bench::summarise_safety(rows);
  std::fputs(bench::safety_summary_text(safety, rows).c_str(), stdout);
  std::printf("rows: %s, safety bound: %s\n", (fs::path(a.out) / "sweep.csv").c_str(), (fs::path(a.out) / "safety.json").c_str());
  return errors || !safety.failures.empty() ? 1 : 0;
}

struct FaultsArgs {
  std::string matrix = SAIL_FAULT_MATRIX_FILE, out = "bench-out/faults", table;
  std::vector<std::string> only;
};

// The fault matrix: each variant in lockstep, its expected behaviour checked; the table
// (fault, expected, observed, result) on stdout and in OUT/faults.md.
int cmd_faults(const FaultsArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto checks = bench::run_fault_matrix(a.matrix, a.out, a.only);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string table = bench::fault_table_markdown(checks);
  std::printf("%s", table.c_str());
  int failed = 0;
  for (const auto& c : checks) failed += !c.failures.empty();
  std::printf("%zu fault variants, %d failed, %.1f s wall (matrix %s; logs in %s/<name>/)\n", checks.size(), failed, wall,
              a.matrix.c_str(), a.out.c_str());
  fs::create_directories(a.out);
  for (const fs::path& p : {fs::path(a.out) / "faults.md", a.table.empty() ? fs::path() : fs::path(a.table)}) {
    if (p.empty()) continue;
    std::ofstream o(p, std::ios::binary);
    if (!o) throw std::runtime_error("cannot write " + p.string());
    o << table;
  }
  for (const auto& c : checks)
    for (const auto& f : c.failures) std::fprintf(stderr, "sail-bench: %s: %s\n", c.name.c_str(), f.c_str());
  return failed ? 1 : 0;
}

// "3, 5-7" for the job numbers below the last row's that no row has (rows sorted by job).
std::string missing_jobs(const std::vector<bench::SweepRow>& rows, std::size_t& count) {
  std::string out;
  count = 0;
  std::size_t expected = 0;
  for (const auto& r : rows) {
    if (r.job > expected) {
      out += (out.empty() ? "" : ", ") + std::to_string(expected) +
             (r.job - 1 > expected ? "-" + std::to_string(r.job - 1) : std::string());
      count += r.job - expected;
    }
    expected = r.job + 1;
  }
  return out;
}

int cmd_merge(const std::vector<std::string>& dirs, const std::string& out, bool allow_missing) {
  std::vector<bench::SweepRow> rows;
  for (const auto& d : dirs) {
    const fs::path p = fs::is_directory(d) ? fs::path(d) / "sweep.csv" : fs::path(d);
    for (auto& r : bench::read_sweep_csv(p)) rows.push_back(std::move(r));
  }
  std::sort(rows.begin(), rows.end(), [](const auto& x, const auto& y) { return x.job < y.job; });
  for (std::size_t i = 1; i < rows.size(); ++i)
    if (rows[i].job == rows[i - 1].job)
      throw std::runtime_error("job " + std::to_string(rows[i].job) + " appears in two shards");
  if (rows.empty()) {
    std::fprintf(stderr, "sail-bench: merge: no rows in the shards given: nothing merged\n");
    return 1;
  }
  std::size_t missing = 0;
  const std::string gaps = missing_jobs(rows, missing);
  if (missing > 0)
    std::fprintf(stderr, "sail-bench: merge: %zu job(s) missing below job %zu: %s (a shard not merged, or not run?)%s\n",
                 missing, rows.back().job, gaps.c_str(), allow_missing ? "; merged without them (--allow-missing)" : "");
  print_sweep_table(rows);
  if (!out.empty()) {
    std::ofstream o(out, std::ios::binary);
    if (!o) throw std::runtime_error("cannot write " + out);
    o << bench::sweep_csv_header() << '\n';
    for (const auto& r : rows) o << bench::sweep_csv_line(r) << '\n';
  }
  int errors = 0;
  for (const auto& r : rows) errors += !r.error.empty();
  const bench::SafetySummary safety = bench::summarise_safety(rows);
  std::fputs(bench::safety_summary_text(safety, rows).c_str(), stdout);
  return errors || !safety.failures.empty() || (missing > 0 && !allow_missing) ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "sail-bench: the closed-loop bench. Runs the production firmware (sail-firmware's core) against the RAV4\n"
      "plant and the VSL feed, measures rise and fall times, speed variability and safety margins like the\n"
      "paper, writes report.json and report.html, and fails CI when a figure leaves its band.\n\n"
      "  sail-bench run i24_morning                 the paper's morning drive, lockstep, report in bench-out/\n"
      "  sail-bench run step_up --seed 7 --out DIR  any shipped scenario name or a scenario file\n"
      "  sail-bench check                           every scenario of bench/bands.json against its bands\n"
      "  sail-bench replay bench-out/i24_morning     the recorded inputs through the firmware again, diffed\n"
      "  sail-bench sweep --matrix m.json --jobs 2 --out sweep/   scenarios x seeds x variations\n"
      "  sail-bench faults                          the fault matrix: each fault's fallback and invariants checked\n\n"
      "Exit status: 0 ok, 1 a check or replay failed (or a sweep job did, or a sweep had an avoidable collision), 2 bad input, 3 a collision in run.\n"};
  app.set_version_flag("--version", std::string("sail-bench ") + SAIL_VERSION);
  app.require_subcommand(1);

  RunArgs ra;
  auto* run = app.add_subcommand("run", "run one scenario closed loop and write its outputs into --out");
  run->add_option("scenario", ra.scenario, "scenario file, or a shipped name (i24_morning, step_up, ...)")->required();
  run->add_option("--out", ra.out, "output folder (default bench-out/<scenario>): bus.log, gps.nmea, vsl.jsonl,\n"
                                   "timeseries.csv, report.json, report.html, run.json (what replay needs)");
  run->add_option("--mode", ra.mode,
                  "lockstep (default): plant, firmware core and VSL feed in one process on a simulated clock,\n"
                  "deterministic for a seed; processes: sail-vsl, sail-plant and sail-firmware as separate\n"
                  "programs in real time over udp:// loopback; vm: the processes on a real vcan0 in the VM harness;\n"
                  "hil: the bench PC's side against a controller on another machine (a Raspberry Pi running\n"
                  "sail-firmware on the same CAN bus): sail-plant on --bus, GPS out on --gps, sail-vsl serve on\n"
                  "--vsl-listen; the scenario clock starts at the controller's first ACC_CONTROL (docs/bench.md)")
      ->check(CLI::IsMember({"lockstep", "processes", "vm", "hil"}));
  run->add_option("--bus", ra.bus, "hil: the bench PC's CAN interface (socketcan:IFACE, recorded by candump -L), or\n"
                                   "udp://LOCAL?peer=REMOTE for a controller bridged over UDP")
      ->capture_default_str();
  run->add_option("--gps", ra.gps, "hil: where the plant writes its GPS NMEA for the controller: serial:DEV?baud=N\n"
                                   "(a USB-serial cable to the Pi), pty:LINK, tcp://IP:PORT")
      ->capture_default_str();
  run->add_option("--vsl-listen", ra.vsl_listen, "hil: sail-vsl serve's address, where the Pi fetches /vsl/current.json")
      ->capture_default_str();
  run->add_option("--controller-timeout", ra.controller_timeout,
                  "hil: seconds to wait for the controller's first ACC_CONTROL before the run fails")
      ->capture_default_str()
      ->check(sail::cli::finite_above(0, 86400));
  run->add_option("--seed", ra.seed, "seed (default: the scenario's)");
  run->add_option("--params", ra.params, "vehicle params file (default: the scenario's)");
  run->add_option("--set-param", ra.set_params,
                  "KEY=VALUE: set one vehicle coefficient over the params file (repeatable; lockstep only;\n"
                  "the model's domain is checked, not the file's plausible range), e.g. powertrain_tau_s=1.0")
      ->allow_extra_args(false);  // one KEY=VALUE per --set-param: the scenario is never taken for one
  run->add_option("--firmware-config", ra.firmware_config, "firmware config JSON (sail-firmware --print-config shows the keys)");
  run->add_option("--duration", ra.duration, "simulated seconds (default: the scenario's)")
      ->check(sail::cli::finite_above(0, 86400));
  run->add_option("--settle-tolerance", ra.settle_tolerance,
                  "M/S: a rise or fall ends when the speed first comes within this of the new v_gr\n"
                  "(default 0.5, the bands' tolerance; report.json records it as settle_tolerance_mps)");
  run->add_flag("--quiet", ra.quiet, "no summary table");

  CheckArgs ca;
  auto* check = app.add_subcommand("check", "run the standard scenarios and compare their figures with the bands;\n"
                                            "exit 1 when any figure is out of its band");
  check->add_option("--bands", ca.bands, "bands file")->capture_default_str();
  check->add_option("--out", ca.out, "also write each run's outputs into OUT/<scenario>");
  check->add_option("--firmware-config", ca.firmware_config,
                    "firmware config JSON for every run: gate a controller change before it ships");
  check->add_option("--params", ca.params, "vehicle params file for every run (default: each scenario's), e.g. a fitted one");
  check->add_option("--set-param", ca.set_params, "KEY=VALUE: one vehicle coefficient over the params file (repeatable)")
      ->allow_extra_args(false);
  check->add_option("scenarios", ca.scenarios, "scenarios to check (default: every scenario of the bands file)");
  check->add_option("--figures", ca.figures, "check only these band groups (comma-separated): rise, fall, variability,\n"
                                             "safety, target_before_gantry (default: all)")
      ->delimiter(',')
      ->allow_extra_args(false)
      ->check(CLI::IsMember({"rise", "fall", "variability", "safety", "target_before_gantry"}));

  ReplayArgs pa;
  auto* replay = app.add_subcommand(
      "replay", "feed a recorded drive's inputs (bus log, GPS, VSL responses) to the firmware core on their\n"
                "recorded timing and diff its ACC_CONTROL stream against the recorded one; exit 1 on divergence");
  replay->add_option("log", pa.log, "bus log (candump, libpanda, ASC or BLF), or a sail-bench run folder")->required();
  replay->add_option("--gps", pa.gps, "NMEA log \"(seconds) sentence\" (default: gps.nmea beside the log)");
  replay->add_option("--vsl", pa.vsl, "VSL responses (default: vsl.jsonl beside the log)");
  replay->add_option("--firmware-config", pa.firmware_config,
                     "firmware config JSON (default: the recorded run's, from run.json; else the defaults)");
  replay->add_option("--out", pa.out, "write the replayed firmware frames (ACC_CONTROL, telemetry) to this candump log");
  replay->add_option("--start-ns", pa.start_ns, "first firmware step, ns (default: run.json's epoch, else the first ACC_CONTROL)");
  replay->add_option("--time-tolerance", pa.time_tolerance,
                     "S: a replayed ACC_CONTROL frame may be this many seconds from its recorded one (default 0:\n"
                     "the log's microsecond, what a lockstep recording replays to; a real-time recording of\n"
                     "--mode processes, vm or hil needs a few ms, e.g. 0.005)")
      ->check(sail::cli::finite_in(0, 60));
  replay->add_option("--value-tolerance", pa.value_tolerance,
                     "X: each ACC_CONTROL signal may differ by this much, in its unit (default 0: exact, bit for\n"
                     "bit). Checksum and counter signals (CHECKSUM) are never signal errors: listed apart")
      ->check(sail::cli::finite_in(0, 1e6));

  ReportArgs rpa;
  auto* report = app.add_subcommand(
      "report", "rebuild timeseries.csv, report.json and report.html of DIR from DIR/bus.log alone (SPEED,\n"
                "ACC_CONTROL, the firmware's telemetry frames), plus DIR/plant.csv (sail-plant --log; lockstep writes\n"
                "it too) when present for true speed, pilot speed and lead gap, and DIR/run.json's \"analysis\"\n"
                "(postings, hazards: a lockstep folder gets its own figures back); a log recorded on the real car\n"
                "gets the same analysis. Refuses (exit 1, old files kept) to drop a figure DIR/report.json had");
  report->add_option("dir", rpa.dir, "folder holding bus.log (candump -L)")->required()->check(CLI::ExistingDirectory);
  report->add_option("--plant-log", rpa.plant_log, "sail-plant --log CSV (default DIR/plant.csv when it exists; none: ignore it)");
  report->add_option("--scenario", rpa.scenario, "scenario name in report.json (default: DIR/report.json's, else DIR's name)");
  report->add_option("--seed", rpa.seed, "seed in report.json (default: DIR/report.json's, else 0)");
  report->add_option("--mode", rpa.mode, "mode in report.json (default: DIR/report.json's, else log)");
  report->add_option("--settle-tolerance", rpa.settle_tolerance,
                     "M/S: rise/fall tolerance (default: DIR/report.json's settle_tolerance_mps, else 0.5)");
  report->add_option("--bands", rpa.bands, "also check the figures against this bands file (bench/bands.json format);\n"
                                          "exit 1 when one is out of band")->check(CLI::ExistingFile);
  report->add_flag("--quiet", rpa.quiet, "no summary table");
  report->add_flag("--force", rpa.force,
                   "rewrite DIR/report.json even when the rebuild lacks figures the old one had (without it,\n"
                   "report names them on stderr, keeps the old files and exits 1: e.g. plant.csv deleted\n"
                   "loses the pilot's variability and the gap figures)");

  SweepArgs sa;
  auto* sweep = app.add_subcommand(
      "sweep", "run a matrix of scenarios x seeds x variations in lockstep on a thread pool (--shard splits it\n"
               "across machines: GNU parallel, Slurm array jobs, Kubernetes indexed jobs); rows in OUT/sweep.csv");
  sweep->add_option("--matrix", sa.matrix, "matrix JSON: {\"scenarios\": [...], \"seeds\": [...] or {\"from\", \"count\"},\n"
                                           "\"variations\": [{\"name\", \"firmware\": {...}, \"params\": FILE,\n"
                                           "\"set_params\": {\"powertrain_tau_s\": 1.0, ...}, \"set_scenario\": {\"start.speed_mps\": 25},\n"
                                           "\"scenarios\": [...], \"grid\": {\"set_scenario\": {KEY: [values]}, \"set_params\": {...}}}]}\n"
                                           "(bench/include/sail/bench/sweep.hpp); exit 1 when a job fails or a collision was avoidable")
      ->required()
      ->check(CLI::ExistingFile);
  sweep->add_option("--jobs", sa.jobs, "threads")->capture_default_str()->check(CLI::Range(1u, 1024u));
  sweep->add_option("--shard", sa.shard, "run the jobs whose number modulo N is I (I/N, from 0/N)")->capture_default_str();
  sweep->add_option("--out", sa.out, "output folder: sweep.csv and <scenario>/<variation>/seed-<N>/report.json")->required();
  sweep->add_flag("--record", sa.record, "write every output of each run (bus.log, ...), not only report.json");
  FaultsArgs fa;
  auto* faults = app.add_subcommand(
      "faults", "run the fault matrix (bench/faults/matrix.json: each fault alone and in pairs) in lockstep and\n"
                "check each variant's expected fallback, log lines and invariants; the table in OUT/faults.md");
  faults->add_option("--matrix", fa.matrix, "fault matrix JSON (sail.fault_matrix/1)")->capture_default_str();
  faults->add_option("--out", fa.out, "output folder: faults.md and <name>/ (scenario.json, firmware.log, plant.log)")
      ->capture_default_str();
  faults->add_option("--table", fa.table, "also write the Markdown table here");
  faults->add_option("--only", fa.only, "run only these entries (by name)");
  std::vector<std::string> merge_dirs;
  std::string merge_out;
  bool merge_allow_missing = false;
  auto* merge = app.add_subcommand("merge", "merge the sweep.csv of shards (folders or files) into one table; job\n"
                                            "numbers missing below the last one are named on stderr and exit 1");
  merge->add_option("dirs", merge_dirs, "shard output folders or sweep.csv files")->required();
  merge->add_option("-o,--out", merge_out, "write the merged sweep.csv here");
  merge->add_flag("--allow-missing", merge_allow_missing, "merge without the missing jobs (still named) and exit 0");

  if (auto rc = sail::cli::parse(app, argc, argv)) return *rc;
  for (const char* flag : {"--bus", "--gps", "--vsl-listen", "--controller-timeout"})
    if (ra.hil_flag_given.empty() && run->count(flag)) ra.hil_flag_given = flag;
  return sail::cli::run(
      "sail-bench",
      [&] {
        if (*run) return cmd_run(ra);
        if (*check) return cmd_check(ca);
        if (*report) return cmd_report(rpa);
        if (*replay) return cmd_replay(pa);
        if (*sweep) return cmd_sweep(sa);
        if (*merge) return cmd_merge(merge_dirs, merge_out, merge_allow_missing);
        if (*faults) return cmd_faults(fa);
        return 0;
      },
      {.failure_code = 2});
}
