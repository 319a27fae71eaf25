// A 26-minute westbound run at 10 Hz like i24_morning, for the report.html tests.
#pragma once

#include <cmath>
#include <vector>

#include "sail/bench/report.hpp"
#include "synthetic.hpp"

namespace sail::bench::test {

inline std::vector<Sample> morning_like_run() {
  std::vector<Sample> out;
  double mm = 70.5, v = 18.0, v_gr = 17.8816;  // 40 mph
  for (int k = 0; k < 15600; ++k) {
    const double t = k / 10.0;
    if (k % 900 == 450) v_gr = (k / 900) % 2 ? 15.6464 : 20.1168;  // 35 / 45 mph every 90 s
    const double target = v_gr;
    v += std::clamp(0.8 * (target - v), -2.0, 1.5) * 0.1;
    mm -= v * 0.1 / 1609.344;
    Sample s = active_sample(k, v, v_gr);
    s.t_s = t;
    s.mile_marker = mm;
    s.ramp = target;
    s.pilot_v = v + 1.5 * std::sin(t / 20.0);
    s.lead_gap_m = 35.0 + 10.0 * std::sin(t / 30.0);
    s.lead_speed_mps = s.pilot_v;
    s.time_gap_s = s.lead_gap_m / v;
    s.cbf_active = (k % 3000) > 2900;
    s.mode = s.cbf_active ? ControlMode::cbf : ControlMode::nominal;
    s.engaged = k > 30;
    if (!s.engaged) s.mode = ControlMode::off;
    s.gantry = 74 - static_cast<int>((70.5 - mm) / 0.5);
    out.push_back(s);
  }
  return out;
}

// Westbound gantries every half mile like the feed's ids 41-74 (mm 53.19-70.33).
inline std::vector<Gantry> half_mile_gantries() {
  std::vector<Gantry> g;
  for (int id = 41; id <= 74; ++id) g.push_back(Gantry{.id = id, .mile_marker = 53.19 + (id - 41) * (70.33 - 53.19) / 33.0});
  return g;
}

}  // namespace sail::bench::test
