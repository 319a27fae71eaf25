// Synthetic 10 Hz series with known answers for the bench's analysis tests.
#pragma once

#include <cmath>
#include <vector>

#include "sail/bench/timeseries.hpp"

namespace sail::bench::test {

inline constexpr double kDt = 0.1;

// An engaged, in-corridor sample at index k (t = k * 0.1 s, exact in decimal thanks to
// k / 10.0), moving west at speed v from mm 70.
inline Sample active_sample(int k, double v, double v_gr) {
  Sample s;
  s.t_s = k / 10.0;
  s.mile_marker = 70.0 - k * 0.001;
  s.v = v;
  s.v_gr = v_gr;
  s.ramp = v_gr;
  s.u_nom = 0.8 * (v_gr - v);
  s.u_safe = INFINITY;
  s.u_cmd = s.u_nom;
  s.mode = ControlMode::nominal;
  s.gantry = 60;
  s.engaged = true;
  s.in_corridor = true;
  return s;
}

// A step of v_gr from `from` to `to` at sample `step_at`, the speed reaching `to` along a
// linear ramp of `ramp_s` seconds starting at the step; n samples in all.
inline std::vector<Sample> linear_step(double from, double to, int step_at, double ramp_s, int n) {
  std::vector<Sample> out;
  for (int k = 0; k < n; ++k) {
    const double t_since = (k - step_at) / 10.0;
    double v = from;
    if (k >= step_at) v = t_since >= ramp_s ? to : from + (to - from) * (t_since / ramp_s);
    out.push_back(active_sample(k, v, k >= step_at ? to : from));
  }
  return out;
}

}  // namespace sail::bench::test
