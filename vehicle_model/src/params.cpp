#include "sail/vehicle_model/params.hpp"
#include "sail/text/json_document.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace sail::vehicle_model {

namespace {

// clang-format off
const std::array<ParamSpec, kVehicleParamCount> kSpecs{{
  {"mass_kg", "kg", &VehicleParams::mass_kg, 100.0, 20000.0,
   1626.0, 1000.0, 3000.0,
   "opendbc: Toyota RAV4 TSS2 (2019-21) mass 3585 lb = 1626 kg, the average of ICE and hybrid; "
   "openpilot adds STD_CARGO_KG (136 kg) for occupants and cargo, not included here"},
  {"actuator_dead_time_s", "s", &VehicleParams::actuator_dead_time_s, 0.0, 2.0,
   0.15, 0.05, 0.5,
   "openpilot: default longitudinal actuator delay 0.15 s"},
  {"powertrain_tau_s", "s", &VehicleParams::powertrain_tau_s, 0.001, 60.0,
   0.4, 0.1, 2.0,
   "estimate: first-order time constant of engine torque and transmission response to a "
   "step in ACCEL_CMD, 0.3-0.6 s for a naturally aspirated petrol powertrain"},
  {"brake_tau_s", "s", &VehicleParams::brake_tau_s, 0.001, 60.0,
   0.2, 0.05, 1.5,
   "estimate: first-order time constant of the hydraulic brake once applied, 0.1-0.3 s"},
  {"brake_activation_delay_s", "s", &VehicleParams::brake_activation_delay_s, 0.0, 2.0,
   0.1, 0.0, 0.5,
   "estimate: extra pure delay of the brake path (pump and caliper fill) on top of the "
   "actuator dead time"},
  {"coast_threshold_mps2", "m/s^2", &VehicleParams::coast_threshold_mps2, -3.5, 0.0,
   -0.3, -1.0, 0.0,
   "estimate: deceleration the powertrain alone gives with the throttle closed (engine "
   "braking, fuel cut); commands between it and 0 do not brake"},
  {"rolling_resistance", "1", &VehicleParams::rolling_resistance, 0.0, 0.1,
   0.010, 0.005, 0.02,
   "estimate: passenger-car tyres on dry asphalt, c_rr 0.007-0.013"},
  {"drag_area_m2", "m^2", &VehicleParams::drag_area_m2, 0.0, 5.0,
   0.86, 0.6, 1.2,
   "estimate: Cd about 0.33 times frontal area about 2.6 m^2 for a 2020 RAV4"},
  {"air_density_kgpm3", "kg/m^3", &VehicleParams::air_density_kgpm3, 0.5, 2.0,
   1.20, 1.0, 1.35,
   "estimate: dry air at 20 C and about 180 m elevation (Nashville, I-24)"},
  {"drivetrain_power_w", "W", &VehicleParams::drivetrain_power_w, 1000.0, 1.0e6,
   120000.0, 60000.0, 160000.0,
   "estimate: A25A-FKS 2.5 L engine 151 kW (203 hp) at the crankshaft, about 80% of it "
   "at the wheels"},
  {"traction_limit_mps2", "m/s^2", &VehicleParams::traction_limit_mps2, 0.1, 15.0,
   4.0, 2.0, 8.0,
   "estimate: launch-limited acceleration of the RAV4 (0-60 mph in about 8 s, 3.4 m/s^2 "
   "average)"},
  {"max_brake_decel_mps2", "m/s^2", &VehicleParams::max_brake_decel_mps2, 0.5, 15.0,
   9.0, 5.0, 11.0,
   "estimate: tyre-limited braking of about 0.9 g on dry asphalt"},
  {"accel_cmd_min_mps2", "m/s^2", &VehicleParams::accel_cmd_min_mps2, -20.0, 0.0,
   -3.5, -5.0, -1.0,
   "panda safety: Toyota longitudinal limits, ACCEL_CMD minimum -3.5 m/s^2"},
  {"accel_cmd_max_mps2", "m/s^2", &VehicleParams::accel_cmd_max_mps2, 0.0, 10.0,
   2.0, 1.0, 3.0,
   "panda safety: Toyota longitudinal limits, ACCEL_CMD maximum 2.0 m/s^2"},
  {"gravity_mps2", "m/s^2", &VehicleParams::gravity_mps2, 9.0, 11.0,
   9.80665, 9.78, 9.84,
   "estimate: standard gravity 9.80665 m/s^2 (local g near Nashville is about 9.797)"},
  {"acc_control_timeout_s", "s", &VehicleParams::acc_control_timeout_s, 0.01, 60.0,
   1.0, 0.1, 5.0,
   "estimate: the car faults the cruise when ACC_CONTROL is absent for 1 s while engaged "
   "(project issue 3)"},
  {"cruise_min_engage_speed_mps", "m/s", &VehicleParams::cruise_min_engage_speed_mps, 0.0,
   50.0, 0.0, 0.0, 15.0,
   "openpilot: the RAV4 TSS2 is a stop-and-go car (stop_and_go, minEnableSpeed -1), so SET "
   "engages at any speed"},
  {"road_load_compensation", "1", &VehicleParams::road_load_compensation, 0.0, 1.0,
   1.0, 0.0, 1.0,
   "openpilot: PR 29481 says the Toyota PCM adds the force to overcome rolling and air resistance to "
   "ACCEL_CMD, which is the net acceleration it aims for; the stock-ACC drive rav4_2020_stock_acc_libpanda.csv "
   "agrees: fitted as a car that is not compensated, its rolling resistance and drag both went to 0 (project issue 14)"},
  {"standstill_release_delay_s", "s", &VehicleParams::standstill_release_delay_s, 0.0, 10.0,
   0.0, 0.0, 3.0,
   "estimate: no hold beyond the lags"},
  {"low_speed_gain", "1", &VehicleParams::low_speed_gain, 0.0, 5.0,
   0.0, 0.0, 1.5,
   "estimate: none (the car does what it is asked at every speed)"},
  {"low_speed_gain_fade_mps", "m/s", &VehicleParams::low_speed_gain_fade_mps, 0.1, 50.0,
   8.0, 2.0, 15.0,
   "estimate: the torque converter's multiplication ends by about 8 m/s"},
}};
// clang-format on

std::string num(double x) {
  char buf[64];
  if (std::isfinite(x) && x == std::floor(x) && std::fabs(x) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", x);
  } else {
    std::snprintf(buf, sizeof buf, "%.10g", x);
  }
  return buf;
}

[[noreturn]] void fail(std::string_view where, std::string_view key, const std::string& what) {
  std::string msg(where);
  msg += ": ";
  if (!key.empty()) {
    msg += key;
    msg += ": ";
  }
  msg += what;
  throw std::invalid_argument(msg);
}

double number_field(const nlohmann::json& entry, std::string_view where, std::string_view key,
                    const char* field) {
  const auto it = entry.find(field);
  if (it == entry.end()) fail(where, key, std::string("missing \"") + field + "\"");
  if (!it->is_number()) {
    fail(where, key, std::string("\"") + field + "\" must be a number, got " + it->type_name());
  }
  const double x = it->get<double>();
  if (!std::isfinite(x)) fail(where, key, std::string("\"") + field + "\" must be finite");
  return x;
}

std::string string_field(const nlohmann::json& entry, std::string_view where, std::string_view key,
                         const char* field) {
  const auto it = entry.find(field);
  if (it == entry.end()) fail(where, key, std::string("missing \"") + field + "\"");
  if (!it->is_string()) {
    fail(where, key, std::string("\"") + field + "\" must be a string, got " + it->type_name());
  }
  return it->get<std::string>();
}

// Where the equations stop making sense (checked for files and for set_param).
void check_domain(const ParamSpec& spec, double value, std::string_view where) {
  if (value < spec.domain_min || value > spec.domain_max) {
    fail(where, spec.key,
         num(value) + " is outside the model's domain " + num(spec.domain_min) + ".." +
             num(spec.domain_max) + " (" + std::string(spec.unit) + ")");
  }
}

// The checks shared by loading and saving.
void check_entry(const ParamSpec& spec, double value, const ParamMeta& meta, std::string_view where) {
  if (!std::isfinite(value)) fail(where, spec.key, "value must be finite");
  if (!std::isfinite(meta.min) || !std::isfinite(meta.max)) fail(where, spec.key, "min and max must be finite");
  if (meta.min > meta.max) fail(where, spec.key, "min " + num(meta.min) + " > max " + num(meta.max));
  if (meta.source.empty()) fail(where, spec.key, "\"source\" must not be empty");
  if (value < meta.min || value > meta.max) {
    fail(where, spec.key,
         num(value) + " is outside its plausible range " + num(meta.min) + ".." + num(meta.max));
  }
  check_domain(spec, value, where);
}

}  // namespace

const std::array<ParamSpec, kVehicleParamCount>& param_specs() { return kSpecs; }

const ParamSpec* find_param_spec(std::string_view key) {
  for (const auto& s : kSpecs) {
    if (s.key == key) return &s;
  }
  return nullptr;
}

const char* default_params_text();  // calibration/params/rav4_2020_default.json, compiled in

VehicleParams documented_estimates() {
  VehicleParams p;
  for (const auto& s : kSpecs) p.*(s.member) = s.default_value;
  return p;
}

VehicleParams default_params() { return default_document().values; }

void set_param(VehicleParams& params, std::string_view key, double value, std::string_view where) {
  const ParamSpec* spec = find_param_spec(key);
  if (spec == nullptr) {
    std::string known;
    for (const auto& s : kSpecs) known += (known.empty() ? "" : ", ") + std::string(s.key);
    fail(where, "", "unknown coefficient \"" + std::string(key) + "\" (known: " + known + ")");
  }
  if (!std::isfinite(value)) fail(where, key, "value must be finite");
  check_domain(*spec, value, where);
  params.*(spec->member) = value;
}

ParamMeta& ParamsDocument::meta_of(std::string_view key) {
  for (std::size_t i = 0; i < kSpecs.size(); ++i) {
    if (kSpecs[i].key == key) return meta[i];
  }
  throw std::out_of_range("no vehicle param \"" + std::string(key) + "\"");
}

const ParamMeta& ParamsDocument::meta_of(std::string_view key) const {
  return const_cast<ParamsDocument*>(this)->meta_of(key);
}

ParamsDocument estimates_document() {
  ParamsDocument d;
  d.vehicle = "Toyota RAV4 2020 (TSS2)";
  d.description = "Documented estimates of the RAV4's longitudinal model (sources per coefficient).";
  d.values = documented_estimates();
  for (std::size_t i = 0; i < kSpecs.size(); ++i) {
    d.meta[i] = ParamMeta{kSpecs[i].default_min, kSpecs[i].default_max, std::string(kSpecs[i].default_source)};
  }
  return d;
}

ParamsDocument default_document() {
  static const ParamsDocument doc = params_from_json(nlohmann::json::parse(default_params_text()), "rav4_2020_default.json (compiled in)");
  return doc;
}

ParamsDocument params_from_json(const nlohmann::json& j, std::string_view where) {
  if (!j.is_object()) fail(where, "", std::string("expected a JSON object, got ") + j.type_name());
  ParamsDocument doc;
  for (const auto& [k, v] : j.items()) {
    if (k == "vehicle" || k == "description") {
      if (!v.is_string()) fail(where, k, std::string("must be a string, got ") + v.type_name());
      (k == "vehicle" ? doc.vehicle : doc.description) = v.get<std::string>();
    } else if (k != "params") {
      fail(where, k, "unknown key (expected vehicle, description, params)");
    }
  }
  const auto pit = j.find("params");
  if (pit == j.end()) fail(where, "params", "missing");
  if (!pit->is_object()) fail(where, "params", std::string("must be an object, got ") + pit->type_name());
  for (const auto& [k, v] : pit->items()) {
    if (!find_param_spec(k)) fail(where, k, "unknown key (not a vehicle coefficient)");
    (void)v;
  }
  for (std::size_t i = 0; i < kSpecs.size(); ++i) {
    const ParamSpec& spec = kSpecs[i];
    const auto eit = pit->find(std::string(spec.key));
    if (eit == pit->end()) fail(where, spec.key, "missing");
    const nlohmann::json& e = *eit;
    if (!e.is_object()) {
      fail(where, spec.key,
           std::string("must be an object {value, unit, min, max, source}, got ") + e.type_name());
    }
    for (const auto& [f, fv] : e.items()) {
      (void)fv;
      if (f != "value" && f != "unit" && f != "min" && f != "max" && f != "source") {
        fail(where, spec.key, "unknown field \"" + f + "\" (expected value, unit, min, max, source)");
      }
    }
    const double value = number_field(e, where, spec.key, "value");
    const std::string unit = string_field(e, where, spec.key, "unit");
    if (unit != spec.unit) {
      fail(where, spec.key, "unit \"" + unit + "\", expected \"" + std::string(spec.unit) + "\"");
    }
    ParamMeta meta;
    meta.min = number_field(e, where, spec.key, "min");
    meta.max = number_field(e, where, spec.key, "max");
    meta.source = string_field(e, where, spec.key, "source");
    check_entry(spec, value, meta, where);
    doc.values.*(spec.member) = value;
    doc.meta[i] = std::move(meta);
  }
  return doc;
}

static nlohmann::ordered_json params_to_json_ordered(const ParamsDocument& doc, std::string_view where) {
  nlohmann::ordered_json j;
  j["vehicle"] = doc.vehicle;
  j["description"] = doc.description;
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < kSpecs.size(); ++i) {
    const ParamSpec& spec = kSpecs[i];
    const double value = doc.values.*(spec.member);
    check_entry(spec, value, doc.meta[i], where);
    nlohmann::ordered_json e;
    e["value"] = value;
    e["unit"] = spec.unit;
    e["min"] = doc.meta[i].min;
    e["max"] = doc.meta[i].max;
    e["source"] = doc.meta[i].source;
    params[std::string(spec.key)] = std::move(e);
  }
  j["params"] = std::move(params);
  return j;
}

nlohmann::json params_to_json(const ParamsDocument& doc) {
  return nlohmann::json::parse(params_to_json_ordered(doc, "params").dump());
}

ParamsDocument load_params_document(const std::string& path) {
  sail::text::FileText f = sail::text::read_file_capped(path);
  if (f.open_failed) throw std::runtime_error(path + ": cannot open for reading");
  if (!f) throw std::runtime_error(path + ": " + f.problem);
  nlohmann::json j;
  try {
    j = sail::text::parse_json_document(f.text);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  return params_from_json(j, path);
}

VehicleParams load_params(const std::string& path) { return load_params_document(path).values; }

void save_params(const ParamsDocument& doc, const std::string& path) {
  const std::string text = params_to_json_ordered(doc, path).dump(2) + "\n";
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp + ": cannot open for writing");
    out << text;
    out.flush();
    if (!out) throw std::runtime_error(tmp + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(path + ": cannot rename " + tmp + " into place: " + ec.message());
  }
}

void save_params(const VehicleParams& params, const std::string& path, std::string_view changed_source) {
  ParamsDocument doc = default_document();
  const VehicleParams defaults = doc.values;
  doc.values = params;
  for (std::size_t i = 0; i < kSpecs.size(); ++i) {
    if (params.*(kSpecs[i].member) != defaults.*(kSpecs[i].member)) doc.meta[i].source = std::string(changed_source);
  }
  save_params(doc, path);
}

std::string default_params_path() { return std::string(SAIL_PARAMS_DIR) + "/rav4_2020_default.json"; }

}  // namespace sail::vehicle_model
