#include "sail/vehicle_model/acc_gains.hpp"
#include "sail/text/json_document.hpp"

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace sail::vehicle_model {

AccGains parse_acc_gains(const std::string& text, const std::string& source) {
  using nlohmann::json;
  auto fail = [&](const std::string& key, const std::string& what) {
    throw std::invalid_argument(source + ": " + (key.empty() ? "" : key + ": ") + what);
  };
  json j;
  try {
    j = sail::text::parse_json_document(text);
  } catch (const std::invalid_argument& e) {
    fail("", e.what());
  }
  if (!j.is_object()) fail("", "expected an object");
  static const std::set<std::string> kTop = {"format", "model", "form", "gains", "stddev", "fit", "source", "description"};
  for (const auto& [k, v] : j.items())
    if (!kTop.count(k)) fail(k, "unknown key (expected format, model, form, gains, stddev, fit, source, description)");
  if (j.contains("format") && j["format"] != "sail.acc_gains/1") fail("format", "expected \"sail.acc_gains/1\"");
  if (j.contains("model") && j["model"] != "gunter_linear")
    fail("model", "expected \"gunter_linear\" (the traffic's ACC driver model), got " + j["model"].dump());
  if (!j.contains("gains")) fail("gains", "missing (an object with k1, k2, tau_s and min_gap_m)");
  const json& g = j["gains"];
  if (!g.is_object()) fail("gains", "expected an object");
  for (const auto& [k, v] : g.items())
    if (k != "k1" && k != "k2" && k != "tau_s" && k != "min_gap_m")
      fail("gains." + k, "unknown key (expected k1, k2, tau_s, min_gap_m)");
  AccGains out;
  auto number = [&](const char* key, double& into, double lo, double hi, bool required) {
    if (!g.contains(key)) {
      if (required) fail(std::string("gains.") + key, "missing");
      return;
    }
    const json& v = g[key];
    char range[64];
    std::snprintf(range, sizeof range, "%g..%g", lo, hi);
    if (!v.is_number() || !(v.get<double>() >= lo && v.get<double>() <= hi))
      fail(std::string("gains.") + key, std::string("expected a number ") + range + ", got " + v.dump());
    into = v.get<double>();
  };
  number("k1", out.k1, 0, 5, true);
  number("k2", out.k2, 0, 5, true);
  number("tau_s", out.tau_s, 0.1, 10, true);
  number("min_gap_m", out.min_gap_m, 0, 50, false);
  if (j.contains("source")) {
    if (!j["source"].is_string()) fail("source", "expected a string");
    out.source = j["source"].get<std::string>();
  }
  return out;
}

AccGains load_acc_gains(const std::string& path) {
  sail::text::FileText f = sail::text::read_file_capped(path);
  if (f.open_failed) throw std::invalid_argument(path + ": cannot open");
  if (!f) throw std::invalid_argument(path + ": " + f.problem);
  return parse_acc_gains(f.text, path);
}

void apply(const AccGains& g, LinearParams& p) {
  p.k1 = g.k1;
  p.k2 = g.k2;
  p.tau_s = g.tau_s;
  p.min_gap_m = g.min_gap_m;
}

}  // namespace sail::vehicle_model
