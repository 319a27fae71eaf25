// The GPS receiver of the car: fixes at 10 Hz from the ego's route position, with
// Gaussian position noise, speed/course noise and outages. A value type stepped by the
// plant; no I/O, no clock; its own seeded RNG. Turn the fixes into sentences with
// format_epoch() (nmea.hpp) and send them through a GpsOutput (gps_output.hpp).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "sail/vehicle_model/noise.hpp"
#include "sail/vehicle_model/nmea.hpp"
#include "sail/vehicle_model/route.hpp"

namespace sail::vehicle_model {

enum class GpsOutageKind {
  no_fix,  // sentences keep coming with RMC status V / GGA quality 0 (a receiver in a tunnel)
  silent,  // no sentences at all (unplugged, or the receiver stalls)
};

// An outage covers the fix epochs with t_start_s <= t < t_end_s.
struct GpsOutage {
  double t_start_s = 0.0;
  double t_end_s = 0.0;
  GpsOutageKind kind = GpsOutageKind::no_fix;
};

// 2022-11-16 11:30:00 UTC = 05:30 CST, the start of the paper's morning window.
inline constexpr std::int64_t kDefaultGpsUtcStartNs = 1668598200LL * 1000000000LL;

struct GpsConfig {
  double rate_hz = 10.0;             // epochs per second (period rounded to whole ns)
  double position_noise_m = 0.0;     // 1-sigma of each horizontal axis (east, north)
  double noise_correlation_s = 0.0;  // 0: white; > 0: first-order Gauss-Markov time constant
  double speed_noise_mps = 0.0;      // 1-sigma, white; reported speed clamped at 0
  double course_noise_deg = 0.0;     // 1-sigma, white
  std::int64_t utc_start_ns = kDefaultGpsUtcStartNs;  // UTC at t = 0
  int fix_quality = 1;
  int satellites = 10;
  double hdop = 0.9;
  // The table has no elevation: a constant altitude (I-24 between mm 53 and 70 runs at
  // about 170-200 m) and the EGM96 geoid separation near Nashville.
  double altitude_m = 180.0;
  double geoid_separation_m = -30.0;
  std::vector<GpsOutage> outages;
  std::uint64_t seed = 1;
};

// Throws std::invalid_argument naming the field ("gps.outages[1]: t_end_s ...").
void validate(const GpsConfig& config);

struct GpsInput {
  double s_m = 0.0;        // ego route position at the end of the step
  double speed_mps = 0.0;  // ego speed (>= 0)
};

class GpsSensor {
 public:
  // `route` must outlive the sensor (it is held by pointer so the sensor stays cheap to
  // copy). Validates the config.
  GpsSensor(const Route& route, GpsConfig config);

  // Advances time by dt (> 0) and returns the fixes of the epochs in (t, t + dt] (epoch k
  // at t = k / rate_hz, k >= 1), oldest first: usually none or one. The ego position at an
  // epoch inside the step is s_m - speed_mps * (t_end - t_epoch). Epochs in a silent
  // outage produce nothing; in a no_fix outage a fix with quality 0. The noise sequence
  // does not depend on the outages (it is drawn for every epoch).
  std::vector<GpsFix> step(const GpsInput& input, double dt);
  // The same, appending the fixes to `out` (the plant keeps one vector for the run).
  void step(const GpsInput& input, double dt, std::vector<GpsFix>& out);

  double time_s() const { return t_s_; }
  const GpsConfig& config() const { return config_; }
  std::uint64_t epochs() const { return next_epoch_ - 1; }

 private:
  double normal();
  const GpsOutage* outage_at(double t) const;

  const Route* route_;
  GpsConfig config_;
  std::int64_t period_ns_;
  double t_s_ = 0.0;
  double run_start_s_ = 0.0, run_dt_ = 0.0;  // the current run of equal steps
  std::uint64_t run_steps_ = 0;
  std::uint64_t next_epoch_ = 1;
  NoiseRng rng_;
  ZigguratNormal normal_;
  double east_err_m_ = 0.0;
  double north_err_m_ = 0.0;
  bool first_epoch_ = true;
};

}  // namespace sail::vehicle_model
