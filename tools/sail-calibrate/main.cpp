// sail-calibrate: fits the plant's coefficients to a recorded drive, so the bench runs the
// car that was recorded (ARCHITECTURE.md, user 2). The fit itself is sail::calibration::fit_plant.
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sail/calibration/controller_fit.hpp"
#include "sail/calibration/drive.hpp"
#include "sail/calibration/plant_fit.hpp"
#include "sail/cli/exit.hpp"
#include "sail/cli/progress.hpp"
#include "sail/cli/numbers.hpp"
#include "sail/vehicle_model/params.hpp"
#include "report_html.hpp"

namespace fs = std::filesystem;
using namespace sail;

namespace {

std::string num(double x, const char* f = "%.4g") {
  if (!std::isfinite(x)) return "-";
  char b[48];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

struct Common {
  std::string log, params;
  bool from_estimates = false;  // no --params: the documented estimates, not the shipped car
  calibration::PlantFitOptions fit;
  calibration::DriveOptions drive;
};

void add_common(CLI::App* c, Common& a) {
  c->add_option("log", a.log, "bus log of the drive: candump -L, libpanda CSV or ASC (a sail-bench run folder:\n"
                              "its bus.log)")->required();
  c->add_option("--params", a.params, "params file: where a fit starts (default: the documented estimates), what a\n"
                                      "score or report shows (default: the shipped car, calibration/params/\n"
                                      "rav4_2020_default.json)");
  c->add_option("--window", a.fit.window_s, "multiple-shooting window, s: each window restarts from its own speed")
      ->capture_default_str()->check(sail::cli::finite_above(0, 3600));
  c->add_option("--warmup", a.fit.warmup_s, "simulated before each window's first residual, s (the lags forget\n"
                                           "their settled starting guess meanwhile)")
      ->capture_default_str()->check(sail::cli::finite_in(0, 3600));
  c->add_option("--sample-period", a.fit.sample_period_s, "one speed residual per this many seconds")
      ->capture_default_str()->check(sail::cli::finite_above(0, 60));
  c->add_option("--min-speed", a.fit.min_speed_mps, "windows that slow below this (m/s) are left out (0: the whole\n"
                                                  "drive, standstill, creep and moving off included)")
      ->capture_default_str()->check(sail::cli::finite_in(0, 100));
  c->add_option("--min-segment", a.drive.min_segment_s, "engaged stretches shorter than this (s) are not used")
      ->capture_default_str()->check(sail::cli::finite_in(0, 86400));
}

struct Loaded {
  calibration::Drive drive;
  vehicle_model::ParamsDocument doc;
};

// Each line of a log the reader cannot read, on stderr (the read then fails).
void warn(const std::string& w) { std::fprintf(stderr, "sail-calibrate: %s\n", w.c_str()); }

Loaded load(const Common& a) {
  Loaded l;
  fs::path log = a.log;
  if (fs::is_directory(log)) log /= "bus.log";
  l.drive = calibration::read_drive(log.string(), a.drive, warn);
  l.doc = !a.params.empty() ? vehicle_model::load_params_document(a.params)
          : a.from_estimates ? vehicle_model::estimates_document()
                             : vehicle_model::load_params_document(vehicle_model::default_params_path());
  std::printf("drive %s: %zu engaged stretches, %.1f s engaged (%llu frames: %llu SPEED, %llu ACC_CONTROL, %llu bad "
              "checksum, %llu bad length)\n",
              log.c_str(), l.drive.segments.size(), l.drive.stats.engaged_s,
              static_cast<unsigned long long>(l.drive.stats.frames),
              static_cast<unsigned long long>(l.drive.stats.speed_frames),
              static_cast<unsigned long long>(l.drive.stats.acc_frames),
              static_cast<unsigned long long>(l.drive.stats.bad_checksum),
              static_cast<unsigned long long>(l.drive.stats.bad_length));
  return l;
}

struct FitArgs : Common {
  std::string out, report;
  int folds = 5;
  bool quiet = false;
};

// SPEED is 0.01 km/h a bit: rounding alone leaves an RMS of a bit / sqrt(12).
constexpr double kSpeedBitMps = 0.01 / 3.6;

// The folds on one line of a terminal's stderr (sail_cli's progress line: done/total,
// elapsed, time left); nothing when stderr is not a terminal.
void progress(int fold, int folds) {
  static sail::cli::ProgressLine line("sail-calibrate: cross-validation ", "folds");
  line.update(fold, folds);
  if (fold == folds) line.finish();
}

// What the model still does not explain, window by window, and how its PCM_CRUISE compares.
void print_windows(const std::vector<calibration::WindowTrace>& traces) {
  std::printf("\n%-16s %12s %10s %26s\n", "window", "speed", "RMS", "largest residual");
  double net_ss = 0;
  std::size_t net_n = 0, brk_same = 0;
  for (const auto& w : traces) {
    double vmin = 1e9, vmax = -1e9, worst = 0, worst_t = 0;
    for (const auto& s : w.samples) {
      vmin = std::min(vmin, s.v_meas_mps), vmax = std::max(vmax, s.v_meas_mps);
      const double r = s.v_sim_mps - s.v_meas_mps;
      if (std::fabs(r) > std::fabs(worst)) worst = r, worst_t = s.t_s;
      if (s.has_pcm) {
        net_ss += (s.accel_net_sim_mps2 - s.accel_net_rec_mps2) * (s.accel_net_sim_mps2 - s.accel_net_rec_mps2);
        ++net_n;
        brk_same += s.braking_sim == s.braking_rec;
      }
    }
    if (worst == 0.0) {
      std::printf("%6.1f-%6.1f s %5.2f-%5.2f m/s %8s m/s %26s\n", w.t_first_s, w.t_last_s, vmin, vmax,
                  num(w.rms_mps, "%.4f").c_str(), "none (at standstill)");
      continue;
    }
    std::printf("%6.1f-%6.1f s %5.2f-%5.2f m/s %8s m/s %+9.3f m/s at %6.1f s\n", w.t_first_s, w.t_last_s, vmin, vmax,
                num(w.rms_mps, "%.4f").c_str(), worst, worst_t);
  }
  if (net_n > 0) {
    std::printf("PCM_CRUISE at the %zu samples: ACCEL_NET simulated vs recorded RMS %s m/s^2; ACC_BRAKING agrees on %.1f%%\n",
                net_n, num(std::sqrt(net_ss / static_cast<double>(net_n)), "%.3f").c_str(),
                100.0 * static_cast<double>(brk_same) / static_cast<double>(net_n));
  }
}

int cmd_fit(const FitArgs& a) {
  Loaded l = load(a);
  const calibration::PlantFitResult r = calibration::fit_plant(l.drive, l.doc.values, a.fit, &l.doc);
  std::printf("fit: %zu windows of %.3g s, %zu speed residuals; %d iterations, %s%s\n", r.windows, a.fit.window_s,
              r.residuals, r.iterations,
              r.converged                  ? "converged"
              : !r.not_identified.empty() ? "converged but not identified: "
                                           : "NOT converged",
              r.not_identified.c_str());
  if (r.speed_floor_mps > 0)
    std::printf("SPEED reads 0 below %.3f m/s on this drive: the simulated speed is compared as the sensor reports it\n",
                r.speed_floor_mps);
  std::printf("speed residual RMS: %s m/s with the initial coefficients, %s m/s fitted (SPEED's 0.01 km/h quantisation "
              "alone: %.4f m/s)\n",
              num(r.rms_initial_mps, "%.4f").c_str(), num(r.rms_fitted_mps, "%.4f").c_str(), kSpeedBitMps / std::sqrt(12.0));
  double held_out = 0;
  if (a.folds >= 2) {
    if (r.windows < static_cast<std::size_t>(a.folds)) {
      std::printf("cross-validation: skipped, %zu windows are fewer than %d folds (shorten --window)\n", r.windows, a.folds);
    } else {
      const calibration::CrossValidation cv = calibration::cross_validate(l.drive, l.doc.values, a.folds, a.fit, &l.doc, progress);
      held_out = cv.rms_held_out_mps;
      std::printf("cross-validation, %d folds by window: in-sample %s m/s, held-out %s m/s (%.2fx)\n", a.folds,
                  num(cv.rms_in_sample_mps, "%.4f").c_str(), num(cv.rms_held_out_mps, "%.4f").c_str(),
                  cv.rms_held_out_mps / cv.rms_in_sample_mps);
      for (std::size_t f = 0; f < cv.folds.size(); ++f) {
        std::string ids;
        const auto& held = cv.folds[f].held_out;
        for (std::size_t k = 0; k < held.size() && k < 6; ++k) ids += (ids.empty() ? "" : ",") + std::to_string(held[k] + 1);
        if (held.size() > 6) ids += ",... (" + std::to_string(held.size()) + " windows)";
        std::printf("  fold %zu: held out window %s: train %s m/s, held-out %s m/s\n", f + 1, ids.c_str(),
                    num(cv.folds[f].rms_train_mps, "%.4f").c_str(), num(cv.folds[f].rms_held_out_mps, "%.4f").c_str());
      }
    }
  }
  std::printf("\n");
  std::printf("%-26s %10s %10s %10s %17s  %s\n", "coefficient", "initial", "fitted", "+-1 sd", "plausible", "unit");
  int outside = 0;
  for (const auto& c : r.coefficients) {
    std::string flag;
    if (!std::isfinite(c.stddev)) flag = "  not identified: no standard deviation";
    else if (c.at_domain_bound) flag = "  at the model's limit: the drive does not pin it down";
    else if (c.fitted < c.plausible_min || c.fitted > c.plausible_max) flag = "  outside the plausible range", ++outside;
    std::printf("%-26s %10s %10s %10s %8s..%-8s  %s%s\n", c.key.c_str(), num(c.initial).c_str(), num(c.fitted).c_str(),
                num(c.stddev, "%.2g").c_str(), num(c.plausible_min).c_str(), num(c.plausible_max).c_str(), c.unit.c_str(),
                flag.c_str());
  }
  if (!a.out.empty()) {
    vehicle_model::ParamsDocument doc = l.doc;
    doc.values = r.params;
    const std::string drive = fs::path(a.log).filename().string();
    doc.description = "Fitted by sail-calibrate to " + drive + " (" + std::to_string(r.windows) + " windows of " +
                      num(a.fit.window_s, "%g") + " s, speed RMS " + num(r.rms_fitted_mps, "%.4f") + " m/s" +
                      (held_out > 0 ? ", held-out " + num(held_out, "%.4f") + " m/s over " + std::to_string(a.folds) +
                                          " folds by window"
                                    : std::string()) +
                      ") from " + (a.params.empty() ? std::string("the documented estimates") : a.params) +
                      "; the coefficients it did not fit keep their sources.";
    for (const auto& c : r.coefficients) {
      vehicle_model::ParamMeta& m = doc.meta_of(c.key);
      std::string src = "fitted by sail-calibrate to " + drive + ": " + num(c.fitted, "%.6g") + " +- " +
                        num(c.stddev, "%.2g") + " (1 sd; started from " + num(c.initial, "%.6g") + ")";
      if (c.at_domain_bound)
        src += "; at the model's limit: the drive asks for more than the model allows, and pins it down only to the "
               "interval";
      if (c.fitted < m.min || c.fitted > m.max) {
        src += "; outside the estimate's plausible range " + num(m.min) + ".." + num(m.max) + ", widened to hold it";
        m.min = std::min(m.min, c.fitted);
        m.max = std::max(m.max, c.fitted);
      }
      m.source = src;
    }
    // Rolling resistance and drag left out of an ACC drive's fit: say why it cannot set them.
    for (auto key : calibration::kFittableCoefficients) {
      if (std::any_of(r.coefficients.begin(), r.coefficients.end(), [&](const auto& c) { return c.key == key; })) continue;
      vehicle_model::ParamMeta& m = doc.meta_of(key);
      if (m.source.find("not fitted to ") != std::string::npos) continue;
      const bool road_load = key == "rolling_resistance" || key == "drag_area_m2";
      if (road_load && r.params.road_load_compensation == 1.0)
        m.source += "; not fitted to " + drive + ": the PCM compensates road load under the ACC, so an ACC drive "
                                                 "cannot pin it down";
    }
    vehicle_model::save_params(doc, a.out);
    std::printf("\nwrote %s (sail-bench run SCENARIO --params %s runs the fitted car)\n", a.out.c_str(), a.out.c_str());
  }
  const std::vector<calibration::WindowTrace> traces = calibration::trace_windows(l.drive, r.params, a.fit);
  print_windows(traces);
  if (!a.report.empty()) {
    vehicle_model::ParamsDocument shown = l.doc;
    shown.values = r.params;
    write_calibration_report(a.report, a.log, shown, &r, traces);
    std::printf("wrote %s\n", a.report.c_str());
  }
  if (outside) std::printf("(%d coefficient(s) outside the plausible range: check the drive before trusting them)\n", outside);
  return r.converged ? 0 : 1;
}

struct ReportArgs : Common {
  std::string out, csv;
};

// Every window's samples as CSV, for pandas or a spreadsheet.
void write_trace_csv(const std::string& path, const std::vector<calibration::WindowTrace>& traces) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  std::fprintf(f, "window,t_s,v_meas_mps,v_sim_mps,a_sim_mps2,accel_cmd_mps2,accel_net_sim_mps2,accel_net_rec_mps2,"
                  "acc_braking_sim,acc_braking_rec\n");
  for (std::size_t k = 0; k < traces.size(); ++k)
    for (const auto& s : traces[k].samples)
      std::fprintf(f, "%zu,%.3f,%.4f,%.4f,%.4f,%.3f,%.4f,%s,%d,%s\n", k + 1, s.t_s, s.v_meas_mps, s.v_sim_mps,
                   s.a_sim_mps2, s.cmd_mps2, s.accel_net_sim_mps2, s.has_pcm ? num(s.accel_net_rec_mps2, "%.4f").c_str() : "",
                   s.braking_sim ? 1 : 0, s.has_pcm ? (s.braking_rec ? "1" : "0") : "");
  if (std::fclose(f) != 0) throw std::runtime_error(path + ": write failed");
}

int cmd_report(const ReportArgs& a) {
  Loaded l = load(a);
  const std::vector<calibration::WindowTrace> traces = calibration::trace_windows(l.drive, l.doc.values, a.fit);
  print_windows(traces);
  write_calibration_report(a.out, a.log, l.doc, nullptr, traces);
  std::printf("wrote %s\n", a.out.c_str());
  if (!a.csv.empty()) {
    write_trace_csv(a.csv, traces);
    std::printf("wrote %s\n", a.csv.c_str());
  }
  return 0;
}

int cmd_score(const Common& a) {
  Loaded l = load(a);
  std::printf("speed residual RMS of %s: %s m/s (windows of %.3g s, each from its own fitted starting speed)\n",
              a.params.empty() ? "the shipped car" : a.params.c_str(),
              num(calibration::speed_rms(l.drive, l.doc.values, a.fit), "%.4f").c_str(), a.fit.window_s);
  return 0;
}

struct ControllerArgs {
  std::string log, model = "auto", out, source;
  calibration::FirmwareFitOptions firmware;
  calibration::AccFitOptions acc;
};

void print_gains(const std::vector<calibration::FittedGain>& gains) {
  std::printf("%-22s %11s %10s %8s  %s\n", "gain", "fitted", "+-1 sd", "samples", "unit");
  for (const auto& g : gains) {
    if (g.identified)
      std::printf("%-22s %11s %10s %8zu  %s\n", g.key.c_str(), num(g.value, "%.5g").c_str(), num(g.stddev, "%.2g").c_str(),
                  g.samples, g.unit.c_str());
    else
      std::printf("%-22s %11s %10s %8zu  %s  not identified: %s\n", g.key.c_str(), "-", "-", g.samples, g.unit.c_str(),
                  g.why_not.c_str());
  }
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  if (!(f << text) || !f.flush()) throw std::runtime_error(path + ": cannot write");
}

int cmd_fit_controller(const ControllerArgs& a) {
  fs::path log = a.log;
  if (fs::is_directory(log)) log /= "bus.log";
  const calibration::ControllerLog l = calibration::read_controller_log(log.string(), {}, warn);
  std::printf("log %s: %llu frames (%llu telemetry, %llu ACC_CONTROL, %llu SPEED, %llu DSU_CRUISE, %llu radar track, "
              "%llu bad checksum, %llu bad length)\n",
              log.c_str(), static_cast<unsigned long long>(l.frames), static_cast<unsigned long long>(l.telemetry_frames),
              static_cast<unsigned long long>(l.acc_frames), static_cast<unsigned long long>(l.speed_frames),
              static_cast<unsigned long long>(l.dsu_frames), static_cast<unsigned long long>(l.track_frames),
              static_cast<unsigned long long>(l.bad_checksum), static_cast<unsigned long long>(l.bad_length));
  calibration::ControllerModel model;
  if (a.model == "firmware") model = calibration::ControllerModel::firmware;
  else if (a.model == "stock-acc") model = calibration::ControllerModel::stock_acc;
  else model = calibration::detect_model(l);
  const bool forced = a.model != "auto";

  if (model == calibration::ControllerModel::firmware) {
    std::printf("model: the SAIL firmware (%s): u_cmd = min(k_p (ramp - v), (k/t_min)(s - (t_min v + s_min)) + "
                "(v_l - v)/t_min), ramp and limits\n",
                forced ? "--model firmware" : "telemetry frames in the log");
    const calibration::FirmwareFitResult r = calibration::fit_firmware(l.firmware, a.firmware);
    std::printf("samples: %zu telemetry, %zu engaged, %zu the limits left alone (the command fit's)\n", r.samples,
                r.engaged, r.command_samples);
    const std::string state = r.converged                  ? "converged"
                              : !r.not_identified.empty() ? "converged but not identified: " + r.not_identified
                                                           : "NOT converged";
    std::printf("command fit (%s): nominal branch %zu samples, RMS %s m/s^2; CBF branch %zu samples, RMS %s m/s^2; "
                "%zu disagree with CBF_ACTIVE\n",
                state.c_str(), r.nominal_samples, num(r.rms_nominal_mps2, "%.2g").c_str(),
                r.cbf_samples, num(r.rms_cbf_mps2, "%.2g").c_str(), r.branch_disagreements);
    std::printf("ramp fit: RAMP residual RMS %s m/s (RAMP resolution 0.01 m/s)\n\n", num(r.rms_ramp_mps, "%.2g").c_str());
    print_gains(r.gains);
    if (!a.out.empty()) {
      write_file(a.out, calibration::firmware_config_json(r));
      std::printf("\nwrote %s (the identified gains as a firmware config: sail-bench run SCENARIO --firmware-config "
                  "%s)\n", a.out.c_str(), a.out.c_str());
    }
    return r.converged ? 0 : 1;
  }

  std::printf("model: a stock ACC (%s): the traffic's ACC drivers, a = k1 (s - min_gap - tau v) + k2 (v_l - v)\n",
              forced ? "--model stock-acc" : "no telemetry; ACC_CONTROL and DSU_CRUISE in the log");
  const calibration::AccSkips& k = l.acc_skips;
  std::printf("samples at ACC_CONTROL times: %zu used of %llu; skipped %zu not engaged (cruise inactive, gas or brake), "
              "%zu no SPEED within 0.5 s, %zu no lead (DSU_CRUISE LEAD_DISTANCE 252, or none within 1 s), %zu no radar "
              "track within 1 m of the lead distance (|lat| <= 0.5 m)\n",
              l.acc.size(), static_cast<unsigned long long>(l.acc_frames), k.not_engaged, k.no_speed, k.no_lead,
              k.no_track);
  if (l.acc_frames == 0) throw std::invalid_argument("no ACC_CONTROL (0x343) frame with a good checksum in the log");
  if (l.dsu_frames == 0) throw std::invalid_argument("no DSU_CRUISE (0x365) frame with a good checksum: no lead gap");
  const calibration::AccFitResult r = calibration::fit_stock_acc(l.acc, a.acc);
  std::printf("fit: acceleration residual RMS %s m/s^2 (the commands' sd %s), R^2 %s, %zu samples\n\n",
              num(r.rms_mps2, "%.3f").c_str(), num(r.accel_sd_mps2, "%.3f").c_str(), num(r.r2, "%.3f").c_str(),
              r.samples);
  print_gains(r.gains);
  if (!a.out.empty()) {
    char fig[256];
    std::snprintf(fig, sizeof fig, "%zu of %llu ACC_CONTROL samples, acceleration residual RMS %.3f m/s^2, R^2 %.3f",
                  r.samples, static_cast<unsigned long long>(l.acc_frames), r.rms_mps2, r.r2);
    std::string src = (a.source.empty() ? std::string() : a.source + ". ") + "Fitted by sail-calibrate fit-controller " +
                      "--model stock-acc to " + fs::path(a.log).filename().string() +
                      ": ACCEL_CMD (ACC_CONTROL) against the linear CTH-RV model of Gunter et al. 2020 the traffic "
                      "uses for ACC drivers, by least squares, inputs held at ACC_CONTROL times (SPEED, DSU_CRUISE "
                      "LEAD_DISTANCE, the radar track within 1 m of it and |lat| <= 0.5 m); " + fig + ".";
    write_file(a.out, calibration::acc_gains_json(r, src, k));
    std::printf("\nwrote %s (a scenario's \"traffic\": {\"model\": \"gunter\", \"acc_gains_file\": \"%s\"} runs "
                "its ACC drivers with these gains)\n", a.out.c_str(), a.out.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "sail-calibrate: fit the RAV4 plant's coefficients to a recorded drive, so the bench runs the car that\n"
      "was recorded. The drive is a bus log with the ACC_CONTROL the car received and the SPEED it reported\n"
      "(the real car's log, or a bench run's bus.log); only engaged stretches count (cruise active, gas\n"
      "released, brake not pressed). The fit runs the bench's own dynamics on Ceres Jets.\n\n"
      "  sail-calibrate fit drive.log --out fitted.json       fit from the documented estimates, cross-validated\n"
      "  sail-calibrate fit drive.log --fit powertrain_tau_s,brake_tau_s --params mine.json\n"
      "  sail-calibrate score drive.log --params fitted.json  how well a params file explains a drive\n"
      "  sail-calibrate report drive.log --params fitted.json --out fit.html   the same, window by window, in HTML\n"
      "  sail-bench check --params fitted.json                the CI bands on the fitted car\n"
      "  sail-calibrate fit-controller drive.log              the gains of the controller behind ACC_CONTROL\n\n"
      "Exit status: 0 ok, 1 the fit did not converge or identifies nothing, 2 bad input.\n"};
  app.set_version_flag("--version", std::string("sail-calibrate ") + SAIL_VERSION);
  app.require_subcommand(1);

  FitArgs fa;
  fa.from_estimates = true;
  auto* fit = app.add_subcommand("fit", "fit coefficients to the drive; print them with their standard deviations");
  add_common(fit, fa);
  // The keys three to a line, so the help stays readable.
  auto listed = [](const auto& keys) {
    std::string out;
    for (std::size_t i = 0; i < keys.size(); ++i) out += (i == 0 ? "" : i % 3 == 0 ? ",\n  " : ", ") + std::string(keys[i]);
    return out;
  };
  fit->add_option("--fit", fa.fit.fit, "coefficients to fit, comma-separated, of\n  " + listed(calibration::kFittableCoefficients) +
                                           "\n(default: all but rolling_resistance and drag_area_m2, which cancel out of\n"
                                           "a drive whose PCM compensates road load)")
      ->delimiter(',');
  fit->add_option("--dead-time-grid", fa.fit.dead_time_grid, "points of the dead time's plausible range profiled\n"
                                                           "for the start (0: start from the params file's)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  fit->add_option("--max-iterations", fa.fit.max_iterations, "Levenberg-Marquardt iterations at most, per solve")
      ->capture_default_str()->check(CLI::PositiveNumber);
  fit->add_option("--threads", fa.fit.threads, "threads for the fit")->capture_default_str()->check(CLI::Range(1, 256));
  fit->add_option("--folds", fa.folds, "k-fold cross-validation by window: each window scored with the coefficients\n"
                                       "fitted to the others' folds (0: none)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  fit->add_option("--report", fa.report, "write a self-contained HTML report here: measured and simulated speed and\n"
                                         "acceleration per window, residuals, the coefficients with their intervals");
  fit->add_option("--out", fa.out, "write the fitted params file here (the starting file with the fitted values and\n"
                                   "their sources)");

  Common sa;
  auto* score = app.add_subcommand("score", "the speed residual RMS of a params file over the drive, without fitting");
  add_common(score, sa);

  ReportArgs ra;
  auto* report = app.add_subcommand("report", "an HTML report of how a params file explains the drive, window by window");
  add_common(report, ra);
  report->add_option("--out", ra.out, "the HTML file to write")->required();
  report->add_option("--csv", ra.csv, "also write every window's samples (measured and simulated) as CSV here");
  ControllerArgs ca;
  auto* fc = app.add_subcommand(
      "fit-controller",
      "fit the gains of the controller that produced the log's ACC_CONTROL, each with its standard deviation:\n"
      "  the SAIL firmware (its telemetry frames SAIL_FW_STATE/SPEED/ACCEL in the log, e.g. a sail-bench run):\n"
      "    k_p of u_nom = k_p (ramp - v); the CBF's k, t_min, s_min of\n"
      "    u_safe = (k/t_min)(s - (t_min v + s_min)) + (v_l - v)/t_min, fitted to U_CMD = min(u_nom, u_safe)\n"
      "    with the branch chosen per sample; the ramp rates from RAMP rate-limited towards V_GR; the accel\n"
      "    limits from U_CMD held while min(U_NOM, U_SAFE) lies beyond it. --out writes them as a firmware\n"
      "    config (sail-bench run --firmware-config).\n"
      "  a stock ACC (no telemetry; ACC_CONTROL, SPEED, DSU_CRUISE and the radar tracks): the traffic's linear\n"
      "    ACC model a = k1 (s - min_gap - tau v) + k2 (v_l - v), inputs held at ACC_CONTROL times, samples\n"
      "    without a lead (LEAD_DISTANCE 252) or its radar track skipped and counted. --out writes a gains file\n"
      "    a scenario loads with \"traffic\": {\"model\": \"gunter\", \"acc_gains_file\": FILE}.\n"
      "A gain the log cannot pin down (no lead, no setpoint step, no saturation) is reported as not identified\n"
      "with what is missing.\n\n"
      "  sail-calibrate fit-controller run/ --out fw.json\n"
      "  sail-calibrate fit-controller drive.csv --model stock-acc --out gains.json");
  fc->add_option("log", ca.log, "bus log: candump -L, libpanda CSV or ASC (a sail-bench run folder: its bus.log)")
      ->required();
  fc->add_option("--model", ca.model, "which controller: firmware, stock-acc, or auto (telemetry frames present:\n"
                                      "firmware; else ACC_CONTROL and DSU_CRUISE: stock-acc)")
      ->capture_default_str()->check(CLI::IsMember({"auto", "firmware", "stock-acc"}));
  fc->add_option("--out", ca.out, "write the fitted gains: a firmware config, or a traffic ACC gains file");
  fc->add_option("--source", ca.source, "what the drive is, written first into a gains file's \"source\"");
  fc->add_option("--min-samples", ca.firmware.min_samples,
                 "firmware: samples a branch, a ramp direction or a limit needs to be identified")
      ->capture_default_str()->check(CLI::PositiveNumber);

  if (auto rc = sail::cli::parse(app, argc, argv)) return *rc;
  return sail::cli::run(
      "sail-calibrate",
      [&] {
        if (*fit) return cmd_fit(fa);
        if (*score) return cmd_score(sa);
        if (*report) return cmd_report(ra);
        if (*fc) return cmd_fit_controller(ca);
        return 0;
      },
      {.failure_code = 2, .flush_stdout = true});
}
