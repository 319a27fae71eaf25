#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sail/vehicle_model/params.hpp"

namespace sail::vehicle_model {
namespace {

struct ScratchDir {
  std::string path;
  ScratchDir() {
    char tmpl[] = "/tmp/sail_vm_params_XXXXXX";
    const char* p = mkdtemp(tmpl);
    if (!p) throw std::runtime_error("mkdtemp failed");
    path = p;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return path + "/" + name; }
};

nlohmann::json default_json() { return params_to_json(default_document()); }

// The message params_from_json gives for `j` (fails the test if it accepts it).
std::string error_of(const nlohmann::json& j, const std::string& where = "rav4.json") {
  try {
    (void)params_from_json(j, where);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << j.dump();
  return "";
}

void expect_same_values(const VehicleParams& a, const VehicleParams& b) {
  for (const auto& spec : param_specs()) {
    EXPECT_EQ(a.*(spec.member), b.*(spec.member)) << spec.key;
  }
}

TEST(VmParams, SpecsCoverEveryMemberOnce) {
  std::set<std::string_view> keys;
  std::vector<double VehicleParams::*> members;
  for (const auto& spec : param_specs()) {
    EXPECT_TRUE(keys.insert(spec.key).second) << spec.key;
    EXPECT_EQ(std::count(members.begin(), members.end(), spec.member), 0) << spec.key;
    members.push_back(spec.member);
    EXPECT_LE(spec.domain_min, spec.default_min) << spec.key;
    EXPECT_LE(spec.default_min, spec.default_value) << spec.key;
    EXPECT_LE(spec.default_value, spec.default_max) << spec.key;
    EXPECT_LE(spec.default_max, spec.domain_max) << spec.key;
    const std::string_view src = spec.default_source;
    EXPECT_TRUE(src.starts_with("opendbc: ") || src.starts_with("openpilot: ") || src.starts_with("panda safety: ") ||
                src.starts_with("estimate: "))
        << spec.key << ": " << src;
  }
  EXPECT_EQ(keys.size(), kVehicleParamCount);
  EXPECT_EQ(find_param_spec("mass_kg")->unit, "kg");
  EXPECT_EQ(find_param_spec("nope"), nullptr);
}

TEST(VmParams, DefaultsAreThePublishedFacts) {
  const VehicleParams p = documented_estimates();
  EXPECT_EQ(p.mass_kg, 1626.0);
  EXPECT_EQ(p.actuator_dead_time_s, 0.15);
  EXPECT_EQ(p.accel_cmd_min_mps2, -3.5);
  EXPECT_EQ(p.accel_cmd_max_mps2, 2.0);
  EXPECT_EQ(p.acc_control_timeout_s, 1.0);
  EXPECT_LT(p.coast_threshold_mps2, 0.0);
}

TEST(VmParams, DefaultFileAgreesWithDefaultParams) {
  const std::string path = default_params_path();
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  const ParamsDocument doc = load_params_document(path);
  expect_same_values(doc.values, default_params());
  const ParamsDocument def = default_document();
  EXPECT_EQ(doc.vehicle, def.vehicle);
  EXPECT_EQ(doc.description, def.description);
  for (std::size_t i = 0; i < kVehicleParamCount; ++i) {
    EXPECT_EQ(doc.meta[i].min, def.meta[i].min) << param_specs()[i].key;
    EXPECT_EQ(doc.meta[i].max, def.meta[i].max) << param_specs()[i].key;
    EXPECT_EQ(doc.meta[i].source, def.meta[i].source) << param_specs()[i].key;
  }
  expect_same_values(load_params(path), default_params());
}

TEST(VmParams, SaveThenLoadRoundTrips) {
  ScratchDir dir;
  ParamsDocument doc = default_document();
  doc.vehicle = "test car";
  doc.values.mass_kg = 1712.25;
  doc.values.powertrain_tau_s = 0.3333333333333333;
  doc.meta_of("mass_kg").source = "fit: test";
  const std::string path = dir.file("fit.json");
  save_params(doc, path);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const ParamsDocument back = load_params_document(path);
  expect_same_values(back.values, doc.values);
  EXPECT_EQ(back.vehicle, "test car");
  EXPECT_EQ(back.meta_of("mass_kg").source, "fit: test");
  EXPECT_EQ(back.meta_of("mass_kg").min, 1000.0);
}

TEST(VmParams, SaveValuesMarksChangedSources) {
  ScratchDir dir;
  VehicleParams p = default_params();
  p.mass_kg = 1700.0;
  const std::string path = dir.file("fit.json");
  save_params(p, path, "fit: sail-calibrate test");
  const ParamsDocument back = load_params_document(path);
  EXPECT_EQ(back.values.mass_kg, 1700.0);
  EXPECT_EQ(back.meta_of("mass_kg").source, "fit: sail-calibrate test");
  EXPECT_EQ(back.meta_of("brake_tau_s").source, default_document().meta_of("brake_tau_s").source);
}

TEST(VmParams, SaveRefusesValuesOutsideTheirRange) {
  ScratchDir dir;
  VehicleParams p = default_params();
  p.mass_kg = 99999.0;
  const std::string path = dir.file("bad.json");
  try {
    save_params(p, path);
    FAIL() << "saved";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), path + ": mass_kg: 99999 is outside its plausible range 1000..3000");
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(VmParams, ValueOutsidePlausibleRange) {
  auto j = default_json();
  j["params"]["mass_kg"]["value"] = 99999;
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: 99999 is outside its plausible range 1000..3000");
  j = default_json();
  j["params"]["actuator_dead_time_s"]["value"] = 0.01;
  EXPECT_EQ(error_of(j), "rav4.json: actuator_dead_time_s: 0.01 is outside its plausible range 0.05..0.5");
}

TEST(VmParams, ValueOutsideModelDomain) {
  auto j = default_json();
  j["params"]["powertrain_tau_s"]["value"] = 0;
  j["params"]["powertrain_tau_s"]["min"] = 0;
  EXPECT_EQ(error_of(j), "rav4.json: powertrain_tau_s: 0 is outside the model's domain 0.001..60 (s)");
}

TEST(VmParams, UnknownAndMissingKeys) {
  auto j = default_json();
  j["params"]["mass_lb"] = j["params"]["mass_kg"];
  EXPECT_EQ(error_of(j), "rav4.json: mass_lb: unknown key (not a vehicle coefficient)");
  j = default_json();
  j["params"].erase("brake_tau_s");
  EXPECT_EQ(error_of(j), "rav4.json: brake_tau_s: missing");
  j = default_json();
  j["colour"] = "red";
  EXPECT_EQ(error_of(j), "rav4.json: colour: unknown key (expected vehicle, description, params)");
  j = default_json();
  j.erase("params");
  EXPECT_EQ(error_of(j), "rav4.json: params: missing");
  j = default_json();
  j["params"]["mass_kg"]["comment"] = "x";
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: unknown field \"comment\" (expected value, unit, min, max, source)");
  j = default_json();
  j["params"]["mass_kg"].erase("source");
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: missing \"source\"");
  j = default_json();
  j["params"]["mass_kg"].erase("max");
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: missing \"max\"");
}

TEST(VmParams, WrongTypes) {
  auto j = default_json();
  j["params"]["mass_kg"]["value"] = "1626";
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: \"value\" must be a number, got string");
  j = default_json();
  j["params"]["mass_kg"]["value"] = true;
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: \"value\" must be a number, got boolean");
  j = default_json();
  j["params"]["mass_kg"]["unit"] = 3;
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: \"unit\" must be a string, got number");
  j = default_json();
  j["params"]["mass_kg"] = 1626;
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: must be an object {value, unit, min, max, source}, got number");
  j = default_json();
  j["params"] = nlohmann::json::array();
  EXPECT_EQ(error_of(j), "rav4.json: params: must be an object, got array");
  j = default_json();
  j["vehicle"] = 7;
  EXPECT_EQ(error_of(j), "rav4.json: vehicle: must be a string, got number");
  EXPECT_EQ(error_of(nlohmann::json::array()), "rav4.json: expected a JSON object, got array");
}

TEST(VmParams, UnitRangeAndSourceChecks) {
  auto j = default_json();
  j["params"]["mass_kg"]["unit"] = "lb";
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: unit \"lb\", expected \"kg\"");
  j = default_json();
  j["params"]["mass_kg"]["min"] = 3000;
  j["params"]["mass_kg"]["max"] = 1000;
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: min 3000 > max 1000");
  j = default_json();
  j["params"]["mass_kg"]["source"] = "";
  EXPECT_EQ(error_of(j), "rav4.json: mass_kg: \"source\" must not be empty");
}

TEST(VmParams, FileErrors) {
  ScratchDir dir;
  const std::string missing = dir.file("none.json");
  try {
    (void)load_params(missing);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": cannot open for reading");
  }
  const std::string bad = dir.file("bad.json");
  std::ofstream(bad) << "{\"params\": ";
  try {
    (void)load_params(bad);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), bad + ": line 1, column 12: not valid JSON: syntax error while parsing value - "
                                           "unexpected end of input; expected '[', '{', or a literal");
  }
  const std::string wrong = dir.file("rav4.json");
  auto j = default_json();
  j["params"]["mass_kg"]["value"] = 99999;
  std::ofstream(wrong) << j.dump(2);
  try {
    (void)load_params(wrong);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), wrong + ": mass_kg: 99999 is outside its plausible range 1000..3000");
  }
}

TEST(VmParams, SetParamSetsOneCoefficientByKey) {
  VehicleParams p = default_params();
  set_param(p, "powertrain_tau_s", 2.5, "--set-param");  // past the default file's 0.1..2 on purpose
  EXPECT_EQ(p.powertrain_tau_s, 2.5);
  set_param(p, "coast_threshold_mps2", -1.0, "--set-param");
  EXPECT_EQ(p.coast_threshold_mps2, -1.0);
  // Everything else is untouched.
  VehicleParams expect = default_params();
  expect.powertrain_tau_s = 2.5;
  expect.coast_threshold_mps2 = -1.0;
  for (const auto& spec : param_specs()) EXPECT_EQ(p.*(spec.member), expect.*(spec.member)) << spec.key;
}

TEST(VmParams, SetParamRefusesUnknownKeysAndValuesOutsideTheDomain) {
  VehicleParams p = default_params();
  const VehicleParams before = p;
  auto message = [&](std::string_view key, double value) {
    try {
      set_param(p, key, value, "m.json: variations[0].set_params");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("powertrain_tau_s", 0.0),
            "m.json: variations[0].set_params: powertrain_tau_s: 0 is outside the model's domain 0.001..60 (s)");
  EXPECT_EQ(message("coast_threshold_mps2", 0.5),
            "m.json: variations[0].set_params: coast_threshold_mps2: 0.5 is outside the model's domain -3.5..0 (m/s^2)");
  EXPECT_EQ(message("mass_kg", std::nan("")), "m.json: variations[0].set_params: mass_kg: value must be finite");
  const std::string unknown = message("tau", 1.0);
  EXPECT_EQ(unknown.rfind("m.json: variations[0].set_params: unknown coefficient \"tau\" (known: mass_kg, "
                          "actuator_dead_time_s, ", 0),
            0u)
      << unknown;
  EXPECT_NE(unknown.find(", low_speed_gain, low_speed_gain_fade_mps)"), std::string::npos) << unknown;
  // A refused value changes nothing.
  for (const auto& spec : param_specs()) EXPECT_EQ(p.*(spec.member), before.*(spec.member)) << spec.key;
}

TEST(VmParams, CastConvertsEveryMember) {
  VehicleParams p = default_params();
  const auto f = params_cast<float>(p);
  EXPECT_FLOAT_EQ(f.mass_kg, 1626.0f);
  EXPECT_FLOAT_EQ(f.cruise_min_engage_speed_mps, static_cast<float>(p.cruise_min_engage_speed_mps));
  const auto back = params_cast<double>(params_cast<long double>(p));
  expect_same_values(back, p);
}

}  // namespace
}  // namespace sail::vehicle_model
