#include "sail/vehicle_model/internal/dynamics.hpp"

#include <algorithm>
#include <cmath>

namespace sail::vehicle_model {

namespace internal {

int clamp_crossings(double a0, double a_end, double g0, double r, double len, double tau, double m0,
                    double m1, double out[2], bool& first_below) {
  first_below = true;
  if (!(len > 0.0)) return 0;
  if (r == 0.0) {
    // A constant target: the response runs monotonically from a0 towards g0, so when both
    // lie on one side of the linear limit at both ends there is no crossing. The common
    // case (cruising well under the power limit), decided without the log below.
    const double lo_a = std::min(a0, g0), hi_a = std::max(a0, g0);
    const double m_lo = std::min(m0, m0 + m1 * len), m_hi = std::max(m0, m0 + m1 * len);
    if (hi_a < m_lo) return 0;
    if (lo_a > m_hi) {
      first_below = false;
      return 0;
    }
  }
  const double c = a0 - g0 + r * tau;
  // Monotone unless the ramp and the exponential pull in opposite directions.
  double se = -1.0;
  const double rr = r - m1;  // slope of a - limit, apart from the exponential
  if (c != 0.0 && rr != 0.0) {
    const double q = rr * tau / c;
    if (q > 0.0 && q < 1.0) {
      const double x = -tau * std::log(q);
      if (x > 0.0 && x < len) se = x;
    }
  }
  const double f0 = a0 - m0;
  const double f1 = a_end - (m0 + m1 * len);
  if (se < 0.0) {
    // Monotone: at most one crossing, decided by the end values alone (no exp needed).
    if (!((f0 < 0.0 && f1 > 0.0) || (f0 > 0.0 && f1 < 0.0))) {
      first_below = (f0 + f1) <= 0.0 ? true : false;
      if (f0 == 0.0) first_below = f1 <= 0.0;
      if (f1 == 0.0) first_below = f0 <= 0.0;
      return 0;
    }
  }
  auto f = [&](double s) { return g0 + r * (s - tau) + c * std::exp(-s / tau) - (m0 + m1 * s); };
  auto fp = [&](double s) { return rr - (c / tau) * std::exp(-s / tau); };
  double pts[3];
  double vals[3];
  int np = 0;
  pts[np] = 0.0;
  vals[np++] = f0;
  if (se >= 0.0) {
    pts[np] = se;
    vals[np++] = f(se);
  }
  pts[np] = len;
  vals[np++] = f1;
  int n = 0;
  for (int i = 0; i + 1 < np; ++i) {
    double lo = pts[i], hi = pts[i + 1];
    double flo = vals[i];
    const double fhi = vals[i + 1];
    if (!((flo < 0.0 && fhi > 0.0) || (flo > 0.0 && fhi < 0.0))) continue;
    double x = 0.5 * (lo + hi);
    for (int it = 0; it < 100; ++it) {
      const double fx = f(x);
      if (fx == 0.0) break;
      if ((fx < 0.0) == (flo < 0.0)) {
        lo = x;
        flo = fx;
      } else {
        hi = x;
      }
      const double d = fp(x);
      double xn = d != 0.0 ? x - fx / d : 0.5 * (lo + hi);
      if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
      const bool done = std::fabs(xn - x) <= 1e-15 * std::max(1.0, std::fabs(x)) || hi - lo <= 1e-15 * len;
      x = xn;
      if (done) break;
    }
    if (x > 0.0 && x < len) out[n++] = x;
  }
  // The side of the first part (before the first root).
  if (f0 != 0.0) {
    first_below = f0 < 0.0;
  } else {
    first_below = f(0.5 * (n > 0 ? out[0] : pts[1])) <= 0.0;
  }
  return n;
}

}  // namespace internal

template DynamicsState<double> make_state<double>(const VehicleParams&, double, double, double, double, bool);
template double pcm_compensation<double>(const VehicleParams&, const double&);
template double pcm_gain<double>(const VehicleParams&, const double&);
template double max_accel<double>(const VehicleParams&, const double&);
template double road_load_accel<double>(const VehicleParams&, const double&, const double&);
template void advance<double>(DynamicsState<double>&, const DynamicsInput<double>&, const VehicleParams&, double);

}  // namespace sail::vehicle_model
