// The RAV4's longitudinal coefficients and the params files that hold them.
//
// Every coefficient of the plant lives in a params file (calibration/params/*.json):
//
//   {
//     "vehicle": "Toyota RAV4 2020 (TSS2)",         optional string
//     "description": "...",                        optional string
//     "params": {
//       "mass_kg": {"value": 1626, "unit": "kg", "min": 1000, "max": 3000,
//                   "source": "opendbc: ..."},
//       ...                                         every key of param_specs(), no others
//     }
//   }
//
// load_params() refuses unknown keys, missing keys, wrong JSON types, a unit other than
// the one the model uses, min > max, a value outside the file's own [min, max] ("its
// plausible range") and a value outside the model's domain (where the equations stop
// making sense, e.g. a time constant of 0); every message starts with the file and the key:
//   "rav4.json: mass_kg: 99999 is outside its plausible range 1000..3000".
// save_params() writes the same format (sail-calibrate writes fitted files with it).
//
// VehicleParamsT<T> is templated on the scalar so that calibration can fit a coefficient
// as a Ceres Jet through the same dynamics code the bench runs (params_cast<Jet>(p) and
// then seed the derivative parts of the fitted members).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

namespace sail::vehicle_model {

template <typename T>
struct VehicleParamsT {
  T mass_kg{};                      // vehicle mass (opendbc's, no occupant allowance)
  T actuator_dead_time_s{};         // ACCEL_CMD -> first response (pure delay)
  T powertrain_tau_s{};             // first-order lag of the powertrain path
  T brake_tau_s{};                  // first-order lag of the brake path
  T brake_activation_delay_s{};     // extra pure delay of the brake path
  T coast_threshold_mps2{};         // <= 0: commands in [this, 0] coast (powertrain only)
  T rolling_resistance{};           // c_rr, dimensionless
  T drag_area_m2{};                 // Cd * frontal area
  T air_density_kgpm3{};            // rho
  T drivetrain_power_w{};           // power at the wheels: a <= P / (m v)
  T traction_limit_mps2{};          // a <= this at low speed
  T max_brake_decel_mps2{};         // > 0: the brake path never goes below -this
  T accel_cmd_min_mps2{};           // ACCEL_CMD accepted range (panda safety)
  T accel_cmd_max_mps2{};
  T gravity_mps2{};
  T acc_control_timeout_s{};        // ACC_CONTROL absent this long while engaged: fault
  T cruise_min_engage_speed_mps{};  // SET/RESUME need at least this speed
  // The PCM takes an ACC command as the net acceleration it aims for and adds this
  // fraction of the flat road load (rolling + aero) to it (1: fully compensated, 0: the
  // command is a propulsion force per mass like a driver's pedal).
  T road_load_compensation{};
  // From standstill under the ACC, a positive command takes effect only once it has been
  // positive (with RELEASE_STANDSTILL) this long: the PCM's hold before moving off.
  T standstill_release_delay_s{};
  // At low speed the car does more than an ACC command asks: the PCM's gain on it is
  // 1 + low_speed_gain (1 - v / low_speed_gain_fade_mps) below the fade speed (both ways,
  // moving off and stopping), 1 above.
  T low_speed_gain{};
  T low_speed_gain_fade_mps{};
};

using VehicleParams = VehicleParamsT<double>;

inline constexpr std::size_t kVehicleParamCount = 21;
static_assert(sizeof(VehicleParams) == kVehicleParamCount * sizeof(double),
              "param_specs() must list every member of VehicleParamsT");

// Converts every member with U(x) (explicit, so it works for Ceres Jets).
template <typename U, typename T>
VehicleParamsT<U> params_cast(const VehicleParamsT<T>& p) {
  VehicleParamsT<U> r;
  r.mass_kg = U(p.mass_kg);
  r.actuator_dead_time_s = U(p.actuator_dead_time_s);
  r.powertrain_tau_s = U(p.powertrain_tau_s);
  r.brake_tau_s = U(p.brake_tau_s);
  r.brake_activation_delay_s = U(p.brake_activation_delay_s);
  r.coast_threshold_mps2 = U(p.coast_threshold_mps2);
  r.rolling_resistance = U(p.rolling_resistance);
  r.drag_area_m2 = U(p.drag_area_m2);
  r.air_density_kgpm3 = U(p.air_density_kgpm3);
  r.drivetrain_power_w = U(p.drivetrain_power_w);
  r.traction_limit_mps2 = U(p.traction_limit_mps2);
  r.max_brake_decel_mps2 = U(p.max_brake_decel_mps2);
  r.accel_cmd_min_mps2 = U(p.accel_cmd_min_mps2);
  r.accel_cmd_max_mps2 = U(p.accel_cmd_max_mps2);
  r.gravity_mps2 = U(p.gravity_mps2);
  r.acc_control_timeout_s = U(p.acc_control_timeout_s);
  r.cruise_min_engage_speed_mps = U(p.cruise_min_engage_speed_mps);
  r.road_load_compensation = U(p.road_load_compensation);
  r.standstill_release_delay_s = U(p.standstill_release_delay_s);
  r.low_speed_gain = U(p.low_speed_gain);
  r.low_speed_gain_fade_mps = U(p.low_speed_gain_fade_mps);
  return r;
}

// One coefficient: its key in the file, its unit, the model's domain and its documented
// estimate (value, plausible range and source), before any fit.
struct ParamSpec {
  std::string_view key;
  std::string_view unit;
  double VehicleParams::*member;
  double domain_min;  // the model's hard limits (inclusive)
  double domain_max;
  double default_value;
  double default_min;  // default plausible range
  double default_max;
  std::string_view default_source;
};

// Every coefficient, in file order.
const std::array<ParamSpec, kVehicleParamCount>& param_specs();
// The spec of `key`, or nullptr.
const ParamSpec* find_param_spec(std::string_view key);

// The shipped car: calibration/params/rav4_2020_default.json as compiled in (the RAV4
// fitted to a recorded drive where the drive pins a coefficient down, the documented
// estimate where it does not).
VehicleParams default_params();
// The documented estimates alone (each ParamSpec's default_*): where a fit starts from.
VehicleParams documented_estimates();

// Sets one coefficient by its key (sweeps' "set_params", `sail-bench run --set-param`).
// The value must be finite and inside the model's domain; a file's plausible range is not
// applied, so a sensitivity study can step past it on purpose. Throws
// std::invalid_argument "<where>: <key>: ..." or "<where>: unknown coefficient ...".
void set_param(VehicleParams& params, std::string_view key, double value, std::string_view where);

// A params file in memory: the values and, per coefficient (param_specs() order), the
// plausible range and source written next to it.
struct ParamMeta {
  double min = 0.0;
  double max = 0.0;
  std::string source;
};

struct ParamsDocument {
  std::string vehicle;
  std::string description;
  VehicleParams values{};
  std::array<ParamMeta, kVehicleParamCount> meta{};

  ParamMeta& meta_of(std::string_view key);
  const ParamMeta& meta_of(std::string_view key) const;  // throws std::out_of_range
};

// The shipped car as a document (what rav4_2020_default.json holds).
ParamsDocument default_document();
// The documented estimates as a document, with their plausible ranges and sources.
ParamsDocument estimates_document();

// Parses and validates; `where` (the file name) starts every error message. Throws
// std::invalid_argument on any problem listed at the top of this file.
ParamsDocument params_from_json(const nlohmann::json& j, std::string_view where);
// Validates (same checks as loading) and builds the JSON; throws std::invalid_argument.
nlohmann::json params_to_json(const ParamsDocument& doc);

// Reads a params file. Throws std::runtime_error when it cannot be read or is not JSON
// ("path: cannot open: ...", "path: not JSON: ..."), std::invalid_argument when it is
// not a valid params file.
ParamsDocument load_params_document(const std::string& path);
VehicleParams load_params(const std::string& path);

// Writes a params file (through a temporary file and a rename). The values are checked
// like a loaded file's (std::invalid_argument); std::runtime_error when writing fails.
void save_params(const ParamsDocument& doc, const std::string& path);
// Writes `params` with the default ranges; coefficients that equal the default keep the
// default source, the others get `changed_source` (e.g. "fit: sail-calibrate 2026-...").
void save_params(const VehicleParams& params, const std::string& path,
                 std::string_view changed_source = "fitted");

// calibration/params/rav4_2020_default.json in the source tree.
std::string default_params_path();

}  // namespace sail::vehicle_model
