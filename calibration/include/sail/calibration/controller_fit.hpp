// Fits the gains of the controller that produced a log's ACC_CONTROL. Two controllers:
//
// 1. The SAIL firmware's own chain (firmware: ramp -> NominalP -> CbfFilter -> min ->
//    AccelLimits), from its telemetry frames on the bus (SAIL_FW_STATE/SPEED/ACCEL, 10 Hz,
//    dbc/sail_firmware.dbc), which carry what the controller saw (V, RAMP, LEAD_GAP,
//    LEAD_SPEED) and what it sent (U_CMD, and U_NOM/U_SAFE, which say which samples the
//    limits changed):
//      u_cmd = min(u_nom, u_safe),  u_nom = k_p (ramp - v),
//      u_safe = (k / t_min) (s - (t_min v + s_min)) + (v_l - v) / t_min,
//    fitted to U_CMD with Ceres, the branch chosen per sample by the fitted gains; the ramp
//    rates from RAMP against time while it is rate-limited towards V_GR (closed-form least
//    squares, one intercept per stretch); the accel limits from U_CMD held flat while
//    min(U_NOM, U_SAFE) lies beyond it.
// 2. A stock ACC's car following, from ACC_CONTROL, SPEED, DSU_CRUISE and the radar tracks:
//    the traffic's linear model for ACC drivers (vehicle_model::LinearParams, Gunter et al.):
//      a = k1 (s - min_gap - tau v) + k2 (v_l - v),
//    linear least squares with the gains' covariance.
//
// Functional core: the fits take samples (values), the builders take frames; reading a
// file is read_controller_log. A gain the data cannot pin down is reported as not
// identified, with the reason, never as a number.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "sail/can/frame.hpp"

namespace sail::calibration {

// One fitted gain. `key` is the firmware config key (section.name) or the traffic's
// LinearParams field name.
struct FittedGain {
  std::string key;
  std::string unit;
  bool identified = false;
  double value = NAN;       // NaN when not identified
  double stddev = NAN;      // 1 sd (the covariance scaled by the residual variance)
  std::size_t samples = 0;  // samples that carried information about it
  std::string why_not;      // when not identified: what the log lacks
};

// ---------------------------------------------------------------------------------------
// The firmware's own controller.

// One 10 Hz telemetry sample (the three telemetry frames of one firmware step).
struct FirmwareSample {
  double t_s = 0;               // from the log's first frame
  double v_mps = 0;             // V: the measured speed the controller used
  double v_gr_mps = 0;          // V_GR: the mux output, the ramp's target
  double ramp_mps = 0;          // RAMP
  double lead_gap_m = NAN;      // LEAD_GAP, NaN: no lead
  double lead_speed_mps = NAN;  // LEAD_SPEED, NaN: no lead
  double u_nom_mps2 = 0;        // U_NOM
  double u_safe_mps2 = INFINITY;  // U_SAFE, +inf: no lead
  double u_cmd_mps2 = 0;        // U_CMD: what was sent
  bool cbf_active = false;      // CBF_ACTIVE
  bool controls_allowed = false;  // CONTROLS_ALLOWED
  bool engaged = false;         // WHY_ENGAGE == active: the command is the chain's, not a forced zero
};

struct FirmwareFitOptions {
  // A branch's gains are fitted only from at least this many samples on it (and the
  // ramp rates and limits from at least this many samples each).
  std::size_t min_samples = 20;
  // U_CMD within this of min(U_NOM, U_SAFE): the limits left the sample alone (the
  // signals' resolution is 0.001 m/s^2).
  double unlimited_tolerance_mps2 = 0.0025;
  // The ramp counts as rate-limited while RAMP is at least this far from V_GR.
  double ramp_margin_mps = 0.05;
  int max_iterations = 100;
};

struct FirmwareFitResult {
  // In this order: nominal.k_p_per_s, cbf.k_cbf, cbf.t_min_s, cbf.s_min_m,
  // ramp.up_rate_mps2, ramp.down_rate_mps2, limits.u_min_mps2, limits.u_max_mps2.
  std::vector<FittedGain> gains;
  std::size_t samples = 0;          // telemetry samples in the log
  std::size_t engaged = 0;          // with the chain's own command (controls allowed, active)
  std::size_t command_samples = 0;  // of those, the limits left alone: the command fit's
  std::size_t nominal_samples = 0;  // of those, on the nominal branch at the fitted gains
  std::size_t cbf_samples = 0;      // on the CBF branch
  std::size_t branch_disagreements = 0;  // fitted branch != CBF_ACTIVE
  double rms_nominal_mps2 = NAN;    // command residual RMS per branch
  double rms_cbf_mps2 = NAN;
  double rms_ramp_mps = NAN;        // RAMP residual RMS of the rate fits
  // The command fit converged (Ceres), with samples to spare over its gains and a
  // covariance, so its gains have a spread; not_identified says why not when Ceres did.
  bool converged = false;
  std::string not_identified;
  [[nodiscard]] const FittedGain& gain(const std::string& key) const;
};

// Assembles telemetry samples from frames in log order: one sample per SAIL_FW_ACCEL frame
// that follows a SAIL_FW_STATE and a SAIL_FW_SPEED frame (the firmware sends the three
// together). Frames with a bad Toyota checksum or shorter than the DBC's are dropped and
// counted.
class FirmwareLogBuilder {
 public:
  FirmwareLogBuilder();
  void add(const can::Frame& f);
  [[nodiscard]] const std::vector<FirmwareSample>& samples() const noexcept { return samples_; }
  std::vector<FirmwareSample> take() { return std::move(samples_); }
  std::uint64_t telemetry_frames = 0, bad_checksum = 0, bad_length = 0;

 private:
  std::vector<FirmwareSample> samples_;
  FirmwareSample cur_;
  bool have_state_ = false, have_speed_ = false, started_ = false;
  std::int64_t t0_ns_ = 0;
};

// Throws std::invalid_argument naming what is missing: no engaged sample, too few for
// the nominal branch, no variation of ramp - v (no excitation).
FirmwareFitResult fit_firmware(const std::vector<FirmwareSample>& samples, const FirmwareFitOptions& options = {});

// The fitted gains as a firmware config (sections nominal, cbf, ramp, limits; identified
// gains only), which sail-firmware --config and sail-bench --firmware-config take.
std::string firmware_config_json(const FirmwareFitResult& r);

// ---------------------------------------------------------------------------------------
// A stock ACC's car following.

// One sample at an ACC_CONTROL time: the latest value of each input at or before it.
struct AccSample {
  double t_s = 0;
  double accel_cmd_mps2 = 0;  // ACC_CONTROL ACCEL_CMD
  double v_mps = 0;           // SPEED
  double gap_m = 0;           // DSU_CRUISE LEAD_DISTANCE
  double lead_speed_mps = 0;  // v + the matched track's REL_SPEED
};

struct AccLogOptions {
  double no_lead_distance_m = 252.0;  // LEAD_DISTANCE at or above: no lead
  double match_tolerance_m = 1.0;     // the track within this of LEAD_DISTANCE ...
  double max_lateral_m = 0.5;         // ... and this laterally (can_to_ros, firmware::LeadSelector)
  // The logger's gaps: SPEED ~10 Hz, DSU_CRUISE ~2 Hz, a track ~5 Hz. Held values older
  // than these are not used.
  double max_speed_age_s = 0.5;
  double max_lead_age_s = 1.0;
  double max_track_age_s = 1.0;
};

// Counts of the ACC_CONTROL times that gave no sample, by reason (in this order of checks).
struct AccSkips {
  std::size_t not_engaged = 0;     // PCM_CRUISE not active, gas pressed or brake pressed
  std::size_t no_speed = 0;        // no SPEED yet, or older than max_speed_age_s
  std::size_t no_lead = 0;         // no DSU_CRUISE yet, older than max_lead_age_s, or 252 (no lead)
  std::size_t no_track = 0;        // no radar track within 1 m of the lead distance, |lat| <= 0.5 m
  [[nodiscard]] std::size_t total() const { return not_engaged + no_speed + no_lead + no_track; }
};

// Aligns by sample-and-hold at ACC_CONTROL times. Frames with a bad Toyota checksum or
// shorter than the DBC's are dropped and counted. Frames of both buses count (their ids do
// not collide).
class AccLogBuilder {
 public:
  explicit AccLogBuilder(AccLogOptions options = {});
  void add(const can::Frame& f);
  [[nodiscard]] const std::vector<AccSample>& samples() const noexcept { return samples_; }
  std::vector<AccSample> take() { return std::move(samples_); }
  AccSkips skips;
  std::uint64_t acc_frames = 0, speed_frames = 0, dsu_frames = 0, track_frames = 0, bad_checksum = 0, bad_length = 0;

 private:
  AccLogOptions o_;
  std::vector<AccSample> samples_;
  bool started_ = false, active_ = false, gas_released_ = false, brake_pressed_ = false;
  std::int64_t t0_ns_ = 0;
  std::optional<std::pair<double, double>> speed_, lead_;  // (t, value)
  struct Track {
    double t = -INFINITY, long_m = 0, lat_m = 0, rel_mps = 0;
    bool valid = false;
  };
  std::array<Track, 16> tracks_{};
};

struct AccFitOptions {
  std::size_t min_samples = 30;
};

struct AccFitResult {
  // k1, k2, tau_s, min_gap_m (vehicle_model::LinearParams' names).
  std::vector<FittedGain> gains;
  std::size_t samples = 0;
  double rms_mps2 = NAN;  // acceleration residual RMS
  double r2 = NAN;        // of the command explained
  double accel_sd_mps2 = NAN;  // the commands' own standard deviation
  [[nodiscard]] const FittedGain& gain(const std::string& key) const;
};

// Throws std::invalid_argument naming what is missing: too few samples, no variation of
// the spacing, the speed or the relative speed (no excitation).
AccFitResult fit_stock_acc(const std::vector<AccSample>& samples, const AccFitOptions& options = {});

// The gains file the traffic's ACC drivers take (scenario key traffic.acc_gains_file,
// vehicle_model::load_acc_gains): the gains, their sd, the fit's figures and `source`.
std::string acc_gains_json(const AccFitResult& r, const std::string& source, const AccSkips& skips);

// ---------------------------------------------------------------------------------------
// A log read once into both views.

struct ControllerLog {
  std::vector<FirmwareSample> firmware;
  std::vector<AccSample> acc;
  AccSkips acc_skips;
  std::uint64_t frames = 0, telemetry_frames = 0, acc_frames = 0, speed_frames = 0, dsu_frames = 0,
                track_frames = 0, bad_checksum = 0, bad_length = 0;
};

// Reads any log can::open_log_reader detects. Each line the reader cannot read goes to
// `warn` as "FILE:LINE: why", and a log with any is refused once read ("FILE: N
// unreadable lines (the first: FILE:LINE: why)"). Throws std::runtime_error naming the
// file.
ControllerLog read_controller_log(const std::string& path, const AccLogOptions& options = {},
                                  const std::function<void(const std::string&)>& warn = {});

enum class ControllerModel { firmware, stock_acc };

// Telemetry frames: the firmware; else ACC_CONTROL and DSU_CRUISE: a stock ACC. Throws
// std::invalid_argument naming what the log lacks.
ControllerModel detect_model(const ControllerLog& log);

}  // namespace sail::calibration
