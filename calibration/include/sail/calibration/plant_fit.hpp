// Fits the plant's longitudinal coefficients to a recorded drive: the ACCEL_CMD the car
// received in, the speed it reported out, through exactly the dynamics the bench runs
// (vehicle_model::advance on Ceres Jets).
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

namespace sail::calibration {

// The coefficients a fit may free (params-file keys), in this order. The last, the
// standstill release delay, only moves when a command edge is held: it is profiled on a
// grid over the windows that move off from standstill, not fitted on Jets.
inline constexpr std::array<std::string_view, 10> kFittableCoefficients{
    "actuator_dead_time_s", "powertrain_tau_s",   "brake_tau_s",    "brake_activation_delay_s",
    "coast_threshold_mps2", "rolling_resistance", "drag_area_m2",   "standstill_release_delay_s",
    "low_speed_gain",       "low_speed_gain_fade_mps"};

// What a fit frees by default: rolling resistance and drag only show in a drive the PCM
// does not compensate them in (road_load_compensation < 1), so they are left out; name
// them with fit to free them.
inline constexpr std::array<std::string_view, 8> kDefaultFit{
    "actuator_dead_time_s",       "powertrain_tau_s", "brake_tau_s",
    "brake_activation_delay_s",   "coast_threshold_mps2",
    "standstill_release_delay_s", "low_speed_gain",   "low_speed_gain_fade_mps"};

struct PlantFitOptions {
  // Keys of kFittableCoefficients to fit; the others keep the initial params' values.
  std::vector<std::string> fit{kDefaultFit.begin(), kDefaultFit.end()};
  // Multiple-shooting window length. 10 s: on the recorded RAV4 drive an unexplained
  // acceleration of about 0.08 m/s^2 RMS remains (the road's grade is not in the log), which
  // over 20 s windows drifts the speed past what the model's structure can be judged by.
  // At least kMinWindowS and kMinWindowSamples sample periods.
  double window_s = 10.0;
  double warmup_s = 4.0;          // simulated before each window's first residual (5 lags of 0.7 s)
  double sample_period_s = 0.1;   // one residual per this (the first SPEED sample at or after); >= kMinSamplePeriodS
  // Windows (with their warm-up) whose reported speed goes below this are left out (0: the
  // whole drive, standstill, creep and moving off included).
  double min_speed_mps = 0.0;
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

// What a window needs to say anything (a fit, score or report refuses less): a window
// shorter than a lag holds no dynamics, and one of a few samples is its own starting speed.
inline constexpr double kMinWindowS = 0.5;
inline constexpr int kMinWindowSamples = 5;
// The simulation steps at most one sample period: below a SPEED frame's period it only costs.
inline constexpr double kMinSamplePeriodS = 0.01;

struct PlantFitResult {
  vehicle_model::VehicleParams params{};  // the initial params with the fitted coefficients set
  std::vector<FittedCoefficient> coefficients;  // the fitted ones, in kFittableCoefficients order
  std::size_t windows = 0;
  std::size_t residuals = 0;
  double rms_initial_mps = 0;  // speed residual RMS with the initial coefficients (speed_rms)
  double rms_fitted_mps = 0;   // and with the fitted ones
  int iterations = 0;
  // Ceres converged, with residuals left over (residuals > fitted coefficients + windows'
  // starting speeds) and a covariance: the fit can say how well each coefficient is known.
  bool converged = false;
  // Why the coefficients' spreads are unknown when Ceres converged ("" when converged or
  // when Ceres did not): no residual to spare, no covariance, no coefficient identified.
  std::string not_identified;
  std::string report;          // Ceres' one-line summary
  double speed_floor_mps = 0;  // SPEED reads 0 below this on the drive (0: no such floor seen)
};

// One window of a drive simulated with given params: per speed sample, what the car
// reported and what the model does (for reports and for explaining residuals).
struct WindowTrace {
  double t_first_s = 0, t_last_s = 0;
  struct Sample {
    double t_s = 0;
    double v_meas_mps = 0, v_sim_mps = 0;  // v_sim as the SPEED sensor would report it
    double a_sim_mps2 = 0;                 // the model's net acceleration
    double cmd_mps2 = 0;                   // ACCEL_CMD in force (after the standstill hold)
    double accel_net_sim_mps2 = 0, accel_net_rec_mps2 = 0;  // PCM_CRUISE ACCEL_NET
    bool braking_sim = false, braking_rec = false;          // PCM_CRUISE ACC_BRAKING
    bool has_pcm = false;                                   // a recorded PCM_CRUISE before it
  };
  std::vector<Sample> samples;
  double rms_mps = 0;
};

// Each window simulated from its own fitted starting speed (the coefficients held).
std::vector<WindowTrace> trace_windows(const Drive& drive, const vehicle_model::VehicleParams& params,
                                       const PlantFitOptions& options = {});

// k-fold cross-validation by window: the drive's windows dealt into `folds` groups (window
// i to fold i mod folds); each group's windows are scored (coefficients held, starting
// speed fitted) with the coefficients fitted to the other groups.
struct FoldResult {
  std::vector<std::size_t> held_out;  // window indexes
  double rms_train_mps = 0;           // the fold's fit on its training windows
  double rms_held_out_mps = 0;        // its coefficients on the held-out windows
  std::vector<FittedCoefficient> coefficients;
};
struct CrossValidation {
  std::size_t windows = 0;
  double rms_in_sample_mps = 0;   // the fit to every window (the params a fit writes)
  double rms_held_out_mps = 0;    // every window scored by the fold that did not see it
  std::vector<FoldResult> folds;
};
// Throws std::invalid_argument for fewer than 2 folds or fewer windows than folds. progress
// (may be null) is called before each fold with (fold, folds).
CrossValidation cross_validate(const Drive& drive, const vehicle_model::VehicleParams& initial, int folds,
                               const PlantFitOptions& options = {}, const vehicle_model::ParamsDocument* initial_document = nullptr,
                               void (*progress)(int, int) = nullptr);

// Throws std::invalid_argument for an unknown or repeated key in options.fit, an empty
// fit list, non-positive window or sample period, a negative warm-up, or a drive with no window to fit
// ("no engaged stretch of at least ..."), naming the problem.
PlantFitResult fit_plant(const Drive& drive, const vehicle_model::VehicleParams& initial, const PlantFitOptions& options = {},
                         const vehicle_model::ParamsDocument* initial_document = nullptr);

// The speed residual RMS of params over the drive's windows, the coefficients held and
// only each window's own starting speed fitted: how well a params file explains a drive.
// A fit's rms_initial_mps is this figure for its initial params; speed_rms of the fitted
// params may come out a hair below rms_fitted_mps (its own solve of the windows' starts).
double speed_rms(const Drive& drive, const vehicle_model::VehicleParams& params, const PlantFitOptions& options = {});

}  // namespace sail::calibration
