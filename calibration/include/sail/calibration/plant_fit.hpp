// Fits the plant's longitudinal coefficients to a recorded drive: the ACCEL_CMD the car
// received in, the speed it reported out, through exactly the dynamics the bench runs
// (vm::advance on Ceres Jets).
//
// Method: simulation error with multiple shooting. Each engaged stretch is cut into
// windows; each window is simulated on the recorded commands alone from warmup_s before
// its first residual, from its own fitted speed with the lags settled on the command then
// (by the first residual the lags have forgotten that guess); the residuals are simulated
// minus reported speed every sample_period_s. The coefficients are shared by
// all windows. Short windows keep a small model error from integrating into a large speed
// drift (the car's loop is closed by the controller; the fit's is not).
//
// What a drive identifies: the delays and lags from how the speed answers command
// changes, the coast threshold only if the drive asks for decelerations past it, rolling
// resistance and drag only apart if the drive covers a range of speeds. The standard
// deviations (from the fit's covariance, scaled by its residual variance) say which ones
// this drive pinned down; a coefficient at a bound of its domain is flagged.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "sail/calibration/drive.hpp"
#include "sail/vehicle_model/params.hpp"

namespace sail::cal {

// The coefficients a fit may free (params-file keys), in this order.
inline constexpr std::array<std::string_view, 7> kFittableCoefficients{
    "actuator_dead_time_s", "powertrain_tau_s",   "brake_tau_s",  "brake_activation_delay_s",
    "coast_threshold_mps2", "rolling_resistance", "drag_area_m2"};

struct PlantFitOptions {
  // Keys of kFittableCoefficients to fit; the others keep the initial params' values.
  std::vector<std::string> fit{kFittableCoefficients.begin(), kFittableCoefficients.end()};
  double window_s = 20.0;         // multiple-shooting window length
  double warmup_s = 10.0;         // simulated before each window's first residual (5 lags of 2 s)
  double sample_period_s = 0.1;   // one residual per this (the first SPEED sample at or after)
  // Windows (with their warm-up) whose reported speed goes below this are left out:
  // standstill, creep and moving off are not what the lags describe.
  double min_speed_mps = 2.0;
  int max_iterations = 100;
  // The dead time is first profiled on this many points spread over its plausible range
  // (held at each while the lags and road load are fitted), the best point the fit's start:
  // a delay and a slower lag can stand in for each other, so the cost has more than one
  // valley in it. 0 or 1: start from the initial value.
  int dead_time_grid = 6;
  int threads = 1;
};

struct FittedCoefficient {
  std::string key;
  std::string unit;
  double initial = 0;
  double fitted = 0;
  double stddev = 0;           // NaN when the covariance could not be computed
  double plausible_min = 0;    // the initial document's range (for the reader)
  double plausible_max = 0;
  bool at_domain_bound = false;  // the fit ran into the model's hard limit
};

struct PlantFitResult {
  vm::VehicleParams params{};  // the initial params with the fitted coefficients set
  std::vector<FittedCoefficient> coefficients;  // the fitted ones, in kFittableCoefficients order
  std::size_t windows = 0;
  std::size_t residuals = 0;
  double rms_initial_mps = 0;  // speed residual RMS with the initial coefficients (speed_rms)
  double rms_fitted_mps = 0;   // and with the fitted ones
  int iterations = 0;
  bool converged = false;
  std::string report;          // Ceres' one-line summary
};

// Throws std::invalid_argument for an unknown or repeated key in options.fit, an empty
// fit list, non-positive window or sample period, a negative warm-up, or a drive with no window to fit
// ("no engaged stretch of at least ..."), naming the problem.
PlantFitResult fit_plant(const Drive& drive, const vm::VehicleParams& initial, const PlantFitOptions& options = {},
                         const vm::ParamsDocument* initial_document = nullptr);

// The speed residual RMS of params over the drive's windows, the coefficients held and
// only each window's own starting speed fitted: how well a params file explains a drive.
// A fit's rms_initial_mps is this figure for its initial params; speed_rms of the fitted
// params may come out a hair below rms_fitted_mps (its own solve of the windows' starts).
double speed_rms(const Drive& drive, const vm::VehicleParams& params, const PlantFitOptions& options = {});

}  // namespace sail::cal
