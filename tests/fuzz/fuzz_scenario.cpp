// The scenario parser (parse_scenario) on arbitrary bytes. Invariants: refused with a
// ScenarioError naming the source, nothing else thrown; an accepted scenario has its
// documented ranges (duration 1..86400 s, start mile marker 53..70.5, a name).
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

#include "sail/vehicle_model/scenario.hpp"

using namespace sail::vehicle_model;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Scenario s;
  try {
    s = parse_scenario(text, "fuzz.json");
  } catch (const ScenarioError& e) {
    if (std::string_view(e.what()).rfind("fuzz.json", 0) != 0) __builtin_trap();
    return 0;
  }
  if (!(s.duration_s >= 1 && s.duration_s <= 86400)) __builtin_trap();
  if (!(s.start_mile_marker >= 53.0 && s.start_mile_marker <= 70.5)) __builtin_trap();
  if (!std::isfinite(s.start_speed_mps) || s.start_speed_mps < 0) __builtin_trap();
  return 0;
}
