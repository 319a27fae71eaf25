#include "sail/vehicle_model/driver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sail::vehicle_model {

namespace {

void need(bool ok, const char* field, const char* what, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("driver params: ") + field + " " + what + ", got " + std::to_string(value));
  }
}

constexpr double kMinFreeSpeed = 0.1;  // m/s, desired speed floor (v / v0 stays finite)
constexpr double kMinGap = 0.1;        // m, gap floor (s* / s stays finite)

}  // namespace

void DriverParams::validate() const {
  auto fin = [](double x) { return std::isfinite(x); };
  need(fin(desired_speed_mps) && desired_speed_mps > 0.0, "desired_speed_mps", "must be > 0", desired_speed_mps);
  need(fin(time_headway_s) && time_headway_s >= 0.0, "time_headway_s", "must be >= 0", time_headway_s);
  need(fin(min_gap_m) && min_gap_m >= 0.0, "min_gap_m", "must be >= 0", min_gap_m);
  need(fin(max_accel_mps2) && max_accel_mps2 > 0.0, "max_accel_mps2", "must be > 0", max_accel_mps2);
  need(fin(comfort_decel_mps2) && comfort_decel_mps2 > 0.0, "comfort_decel_mps2", "must be > 0", comfort_decel_mps2);
  need(fin(accel_exponent) && accel_exponent > 0.0, "accel_exponent", "must be > 0", accel_exponent);
  need(fin(max_decel_mps2) && max_decel_mps2 > 0.0, "max_decel_mps2", "must be > 0", max_decel_mps2);
  need(fin(pedal_tau_s) && pedal_tau_s >= 0.0, "pedal_tau_s", "must be >= 0", pedal_tau_s);
  need(fin(gas_threshold_mps2), "gas_threshold_mps2", "must be finite", gas_threshold_mps2);
  need(fin(brake_threshold_mps2) && brake_threshold_mps2 < gas_threshold_mps2, "brake_threshold_mps2",
       "must be below gas_threshold_mps2", brake_threshold_mps2);
  need(fin(standstill_speed_mps) && standstill_speed_mps >= 0.0, "standstill_speed_mps", "must be >= 0",
       standstill_speed_mps);
  need(fin(hold_decel_mps2) && hold_decel_mps2 >= 0.0, "hold_decel_mps2", "must be >= 0", hold_decel_mps2);
}

DriverParams sample_driver(const DriverParams& mean, double spread, std::mt19937_64& rng) {
  if (!(spread >= 0.0 && spread < 1.0)) {
    throw std::invalid_argument("sample_driver: spread must be in [0, 1), got " + std::to_string(spread));
  }
  auto factor = [&] {
    const double u01 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    return 1.0 + spread * (2.0 * u01 - 1.0);
  };
  DriverParams p = mean;
  p.desired_speed_mps *= factor();
  p.time_headway_s *= factor();
  p.min_gap_m *= factor();
  p.max_accel_mps2 *= factor();
  p.comfort_decel_mps2 *= factor();
  p.validate();
  return p;
}

double idm_accel(const DriverParams& p, double v, double v0, const std::optional<DriverLead>& lead) {
  v = std::max(v, 0.0);
  const double r = v / std::max(v0, kMinFreeSpeed);
  // The usual exponent 4 by two squarings: pow() is the costliest call of a plant step.
  const double free = p.accel_exponent == 4.0 ? (r * r) * (r * r) : std::pow(r, p.accel_exponent);
  double interaction = 0.0;
  if (lead) {
    const double dv = v - lead->speed_mps;
    const double brake_term = v * dv / (2.0 * std::sqrt(p.max_accel_mps2 * p.comfort_decel_mps2));
    const double s_star = p.min_gap_m + std::max(0.0, v * p.time_headway_s + brake_term);
    const double ratio = s_star / std::max(lead->gap_m, kMinGap);
    interaction = ratio * ratio;
  }
  return p.max_accel_mps2 * (1.0 - free - interaction);
}

HumanDriver::HumanDriver(DriverParams params, double initial_cmd_mps2) : p_(params), cmd_(initial_cmd_mps2) {
  p_.validate();
}

DriverOutputs HumanDriver::step(const DriverInputs& in, double dt) {
  const double v0 = in.desired_speed_mps.value_or(p_.desired_speed_mps);
  const double a_idm = idm_accel(p_, in.speed_mps, v0, in.lead);
  double target = std::clamp(a_idm + in.road_load_mps2, -p_.max_decel_mps2, p_.max_accel_mps2 + in.road_load_mps2);
  if (in.speed_mps < p_.standstill_speed_mps && a_idm <= 0.0) target = std::min(target, -p_.hold_decel_mps2);
  if (p_.pedal_tau_s > 0.0 && dt > 0.0) {
    if (dt != decay_dt_) {  // the plant's step is fixed: one exp per run, not per step
      decay_dt_ = dt;
      decay_ = std::exp(-dt / p_.pedal_tau_s);
    }
    cmd_ = target + (cmd_ - target) * decay_;
  } else if (p_.pedal_tau_s == 0.0) {
    cmd_ = target;
  }
  DriverOutputs o;
  o.accel_cmd_mps2 = cmd_;
  o.gas_pressed = cmd_ > p_.gas_threshold_mps2;
  o.brake_pressed = cmd_ < p_.brake_threshold_mps2;
  o.idm_accel_mps2 = a_idm;
  return o;
}

}  // namespace sail::vehicle_model
