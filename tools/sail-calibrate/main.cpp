// sail-calibrate: fits the plant's coefficients to a recorded drive, so the bench runs the
// car that was recorded (ARCHITECTURE.md, user 2). The fit itself is sail::cal::fit_plant.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "sail/calibration/drive.hpp"
#include "sail/calibration/plant_fit.hpp"
#include "sail/vehicle_model/params.hpp"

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
  cal::PlantFitOptions fit;
  cal::DriveOptions drive;
};

void add_common(CLI::App* c, Common& a) {
  c->add_option("log", a.log, "bus log of the drive: candump -L, libpanda CSV or ASC (a sail-bench run folder:\n"
                              "its bus.log)")->required();
  c->add_option("--params", a.params, "params file to start from (default: the documented estimates,\n"
                                      "calibration/params/rav4_2020_default.json)");
  c->add_option("--window", a.fit.window_s, "multiple-shooting window, s: each window restarts from its own speed")
      ->capture_default_str()->check(CLI::PositiveNumber);
  c->add_option("--warmup", a.fit.warmup_s, "simulated before each window's first residual, s (the lags forget\n"
                                           "their settled starting guess meanwhile)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  c->add_option("--sample-period", a.fit.sample_period_s, "one speed residual per this many seconds")
      ->capture_default_str()->check(CLI::PositiveNumber);
  c->add_option("--min-speed", a.fit.min_speed_mps, "windows that slow below this (m/s) are left out: standstill,\n"
                                                  "creep and moving off are not what the lags describe")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  c->add_option("--min-segment", a.drive.min_segment_s, "engaged stretches shorter than this (s) are not used")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
}

struct Loaded {
  cal::Drive drive;
  vm::ParamsDocument doc;
};

Loaded load(const Common& a) {
  Loaded l;
  fs::path log = a.log;
  if (fs::is_directory(log)) log /= "bus.log";
  l.drive = cal::read_drive(log.string(), a.drive);
  l.doc = a.params.empty() ? vm::load_params_document(vm::default_params_path()) : vm::load_params_document(a.params);
  std::printf("drive %s: %zu engaged stretches, %.1f s engaged (%llu frames: %llu SPEED, %llu ACC_CONTROL, %llu bad "
              "checksum)\n",
              log.c_str(), l.drive.segments.size(), l.drive.stats.engaged_s,
              static_cast<unsigned long long>(l.drive.stats.frames),
              static_cast<unsigned long long>(l.drive.stats.speed_frames),
              static_cast<unsigned long long>(l.drive.stats.acc_frames),
              static_cast<unsigned long long>(l.drive.stats.bad_checksum));
  return l;
}

struct FitArgs : Common {
  std::string out;
  bool quiet = false;
};

int cmd_fit(const FitArgs& a) {
  Loaded l = load(a);
  const cal::PlantFitResult r = cal::fit_plant(l.drive, l.doc.values, a.fit, &l.doc);
  std::printf("fit: %zu windows of %.3g s, %zu speed residuals; %d iterations, %s\n", r.windows, a.fit.window_s,
              r.residuals, r.iterations, r.converged ? "converged" : "NOT converged");
  std::printf("speed residual RMS: %s m/s with the initial coefficients, %s m/s fitted\n\n",
              num(r.rms_initial_mps, "%.4f").c_str(), num(r.rms_fitted_mps, "%.4f").c_str());
  std::printf("%-26s %10s %10s %10s %17s  %s\n", "coefficient", "initial", "fitted", "+-1 sd", "plausible", "unit");
  int outside = 0;
  for (const auto& c : r.coefficients) {
    std::string flag;
    if (c.at_domain_bound) flag = "  at the model's limit: the drive does not pin it down";
    else if (c.fitted < c.plausible_min || c.fitted > c.plausible_max) flag = "  outside the plausible range", ++outside;
    std::printf("%-26s %10s %10s %10s %8s..%-8s  %s%s\n", c.key.c_str(), num(c.initial).c_str(), num(c.fitted).c_str(),
                num(c.stddev, "%.2g").c_str(), num(c.plausible_min).c_str(), num(c.plausible_max).c_str(), c.unit.c_str(),
                flag.c_str());
  }
  if (!a.out.empty()) {
    vm::ParamsDocument doc = l.doc;
    doc.values = r.params;
    doc.description = "Fitted by sail-calibrate to " + a.log + " (" + std::to_string(r.windows) +
                      " windows, speed RMS " + num(r.rms_fitted_mps, "%.4f") + " m/s) from " +
                      (a.params.empty() ? std::string("the documented estimates") : a.params) + ".";
    for (const auto& c : r.coefficients) {
      vm::ParamMeta& m = doc.meta_of(c.key);
      std::string src = "fitted by sail-calibrate: " + num(c.fitted, "%.6g") + " +- " + num(c.stddev, "%.2g") +
                        " (from " + num(c.initial, "%.6g") + ")";
      if (c.fitted < m.min || c.fitted > m.max) {
        src += "; outside the estimate's plausible range " + num(m.min) + ".." + num(m.max) + ", widened to hold it";
        m.min = std::min(m.min, c.fitted);
        m.max = std::max(m.max, c.fitted);
      }
      m.source = src;
    }
    vm::save_params(doc, a.out);
    std::printf("\nwrote %s (sail-bench run SCENARIO --params %s runs the fitted car)\n", a.out.c_str(), a.out.c_str());
  }
  if (outside) std::printf("(%d coefficient(s) outside the plausible range: check the drive before trusting them)\n", outside);
  return r.converged ? 0 : 1;
}

int cmd_score(const Common& a) {
  Loaded l = load(a);
  std::printf("speed residual RMS of %s: %s m/s (windows of %.3g s, each from its own fitted starting speed)\n",
              a.params.empty() ? "the documented estimates" : a.params.c_str(),
              num(cal::speed_rms(l.drive, l.doc.values, a.fit), "%.4f").c_str(), a.fit.window_s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "sail-calibrate: fit the RAV4 plant's coefficients to a recorded drive, so the bench runs the car that\n"
      "was recorded. The drive is a bus log with the ACC_CONTROL the car received and the SPEED it reported\n"
      "(the real car's log, or a bench run's bus.log); only engaged stretches count (cruise active, gas\n"
      "released, brake not pressed). The fit runs the bench's own dynamics on Ceres Jets.\n\n"
      "  sail-calibrate fit drive.log --out fitted.json       fit every fittable coefficient\n"
      "  sail-calibrate fit drive.log --fit powertrain_tau_s,brake_tau_s --params mine.json\n"
      "  sail-calibrate score drive.log --params fitted.json  how well a params file explains a drive\n"
      "  sail-bench check --params fitted.json                the CI bands on the fitted car\n\n"
      "Exit status: 0 ok, 1 the fit did not converge, 2 bad input.\n"};
  app.set_version_flag("--version", std::string("sail-calibrate ") + SAIL_VERSION);
  app.require_subcommand(1);

  FitArgs fa;
  auto* fit = app.add_subcommand("fit", "fit coefficients to the drive; print them with their standard deviations");
  add_common(fit, fa);
  std::string known;
  for (auto k : cal::kFittableCoefficients) known += (known.empty() ? "" : ", ") + std::string(k);
  fit->add_option("--fit", fa.fit.fit, "coefficients to fit, comma-separated (default: all of " + known + ")")
      ->delimiter(',');
  fit->add_option("--dead-time-grid", fa.fit.dead_time_grid, "points of the dead time's plausible range profiled\n"
                                                           "for the start (0: start from the params file's)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  fit->add_option("--max-iterations", fa.fit.max_iterations, "Levenberg-Marquardt iterations at most, per solve")
      ->capture_default_str()->check(CLI::PositiveNumber);
  fit->add_option("--threads", fa.fit.threads, "threads for the fit")->capture_default_str()->check(CLI::Range(1, 256));
  fit->add_option("--out", fa.out, "write the fitted params file here (the starting file with the fitted values and\n"
                                   "their sources)");

  Common sa;
  auto* score = app.add_subcommand("score", "the speed residual RMS of a params file over the drive, without fitting");
  add_common(score, sa);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*fit) return cmd_fit(fa);
    if (*score) return cmd_score(sa);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sail-calibrate: %s\n", e.what());
    return 2;
  }
  return 0;
}
