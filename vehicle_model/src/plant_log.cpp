#include "sail/vehicle_model/plant_log.hpp"

#include <cstdio>
#include <optional>

namespace sail::vehicle_model {

std::string_view plant_log_header() noexcept {
  return "t_s,mile_marker,s_m,v_mps,a_mps2,cmd_mps2,cruise,set_speed_mps,driver,lead_gap_m,lead_speed_mps,pilot_v_mps,"
         "lead_distance_can,fault";
}

std::string plant_log_line(const PlantState& s) {
  const auto g = [](double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  const auto opt = [&](const std::optional<double>& v) { return v ? g(*v) : std::string(); };
  std::string line = g(s.t_s) + ',' + g(s.mile_marker) + ',' + g(s.s_m) + ',' + g(s.v_mps) + ',' + g(s.a_mps2) + ',';
  line += g(s.applied_cmd_mps2) + ',' + std::string(to_string(s.cruise)) + ',' + g(s.set_speed_mps) + ',';
  line += (s.driver_driving ? "1," : "0,") + opt(s.lead_gap_m) + ',' + opt(s.lead_speed_mps) + ',' + opt(s.pilot_speed_mps);
  line += ',' + std::to_string(s.lead_distance_can) + ',' + s.cruise_fault + '\n';
  return line;
}

}  // namespace sail::vehicle_model
