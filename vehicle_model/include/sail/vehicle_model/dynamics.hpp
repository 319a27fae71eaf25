// RAV4 longitudinal dynamics: a pure step, templated on the scalar type T (double for the
// bench, a Ceres Jet for calibration, so calibration fits exactly the code the bench runs).
//
// Model (continuous time; u(t) = commanded acceleration, held from each call's time on):
//   delayed commands    u_p(t) = u(t - d),  u_b(t) = u(t - d - d_b)
//                       (d = actuator_dead_time_s, d_b = brake_activation_delay_s), read
//                       through CommandHistory's linear interpolation.
//   powertrain path     tau_p a_pt' = max(u_p, c) - a_pt          (c = coast_threshold <= 0)
//   brake path          tau_b a_br' = clamp(u_b - c, -b_max, 0) - a_br
//                       so commands in [c, 0] only coast (powertrain, no brake) and in
//                       steady state a_pt + a_br = u for u >= c - b_max.
//   propulsion limit    a_prop = min(a_pt, a_max(v)),  a_max(v) = min(traction, P / (m v))
//   speed               v' = a_prop + a_br - A - B v^2,
//                       A = g (c_rr cos(theta) + sin(theta)),  B = rho CdA / (2 m)
//   standstill          v >= 0 always (no reversing). At v = 0 the car stays put while
//                       a_prop + a_br - g sin(theta) <= g c_rr cos(theta) (rolling
//                       resistance acts as static friction; a braking car holds).
//   position            s' = v
//
// Exact discrete integration. One call integrates [t, t + dt]:
//   * The lags are integrated exactly: the delayed commands are split at every history
//     point and every threshold crossing (c, c - b_max) inside the step, and each piece has
//     a linear target, whose first-order response is closed form (exp(-L/tau)). The lag
//     states are therefore exact for any dt. The clamp min(a_pt, M(t)) is integrated
//     exactly too (its crossings are solved for), with M(t) linear over the step: its mean
//     is Simpson's rule on a_max at the start, middle and end of a second-order speed
//     prediction, its slope the end difference.
//   * The speed uses the exact solution of the Riccati equation v' = F - A - B v^2 with F
//     the exact mean of a_prop + a_br over the step (tanh / tan / 1/(1+Bv0 t) forms), plus
//     the first-order effect of the forcing's variation about F through the drag
//     (-2 B v int (f - F)(h - s) ds); the position is the Riccati solution's exact integral
//     plus the exact double integral of (f - F). With B = 0 (no aero) this is exact; with
//     constant forcing (coast-down, cruising, a steady command) it is exact; otherwise the
//     local error is of order B v f' dt^3 (f' = rate of change of the forcing).
//   * Stopping inside a step is the fixed point of "the solution with the mean forcing up
//     to the stop stops there" (exact when B = 0); moving off from standstill is found by
//     bisection on the forcing inside the step.
// Stated tolerance, tested (VmDynamics.StepSizeIndependence*: a scripted 60 s profile
// with a launch into the power limit, coasting, braking to a stop, holding on a grade and
// moving off, and 20 random 60 s profiles): dt = 1 ms, 10 ms and 50 ms agree within
// 1e-6 m/s in speed and 1e-5 m in position (measured: at most 8e-9 m/s and 5e-7 m over
// 50 random profiles). Held constant over a step: the grade (taken at s + v dt / 2 from
// grade_rad and grade_per_m; a grade that varies along the route adds an error of order
// g dgrade/ds v dt per step unless grade_per_m is given). Not resolved inside a step: a
// stop followed by a move-off within the same step (the move-off waits for the next step).
//
// Jets. Branches only test value_of(...) of scalars; the results on either side agree
// (continuity), so the derivatives are those of the branch taken. Threshold and clamp
// crossing times are computed in double: the integrands are continuous there, so first
// derivatives do not depend on them. History breakpoints keep their T dependence on the
// delays (t_k + d), so the derivative with respect to the dead time is exact.
#pragma once

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include "sail/vehicle_model/params.hpp"

namespace sail::vehicle_model {

// The scalar part of a double or of a Ceres-Jet-like type (anything with a member `a`).
inline double value_of(double x) { return x; }
template <typename J>
  requires requires(const J& j) { j.a; }
double value_of(const J& j) {
  return value_of(j.a);
}

template <typename T>
T tmin(const T& a, const T& b) {
  return value_of(b) < value_of(a) ? b : a;
}
template <typename T>
T tmax(const T& a, const T& b) {
  return value_of(a) < value_of(b) ? b : a;
}

// The command u(t) as a piecewise-linear signal through (t, u) points, read by linear
// interpolation. hold(t, u) makes u jump at t and stay (zero-order hold, what a CAN
// command does): it stores (t, old) and (t, u), a vertical edge. push(t, u) adds a corner
// (linear from the previous point). Before the first point the signal is the first
// point's value (or `initial` when empty), after the last point the last value. Times
// must not decrease. A ring buffer; forget_before() drops what no later query needs.
template <typename T>
class CommandHistory {
 public:
  struct Point {
    double t;
    T u;
  };

  explicit CommandHistory(T initial = T(0.0)) : initial_(initial) {}

  void hold(double t, const T& u) {
    check_time(t);
    const T prev = last();
    if constexpr (std::is_same_v<T, double>) {
      if (n_ > 0 && u == prev) return;  // no change: nothing to store
    }
    if (n_ >= 2 && (*this)[n_ - 1].t == t && (*this)[n_ - 2].t == t) {
      back().u = u;  // a second command at the same instant replaces the first
      return;
    }
    if (n_ == 0 || (*this)[n_ - 1].t != t) append(t, prev);
    append(t, u);
  }

  void push(double t, const T& u) {
    check_time(t);
    if (n_ > 0 && (*this)[n_ - 1].t == t && !(n_ >= 2 && (*this)[n_ - 2].t == t)) {
      back().u = u;
      return;
    }
    append(t, u);
  }

  T at(const T& x) const {
    if (n_ == 0) return initial_;
    const std::size_t j = upper(value_of(x));
    if (j == 0) return (*this)[0].u;
    if (j == n_) return (*this)[n_ - 1].u;
    const Point& a = (*this)[j - 1];
    const Point& b = (*this)[j];
    return a.u + (b.u - a.u) * ((x - a.t) / (b.t - a.t));
  }

  // Calls f(length, u_start, slope) for each linear piece of the signal over [x0, x1],
  // in order; the lengths add up to x1 - x0 (x1 > x0).
  template <typename F>
  void pieces(const T& x0, const T& x1, F&& f) const {
    const double v1 = value_of(x1);
    std::size_t j = upper(value_of(x0));
    T xs = x0;
    T us = initial_;
    T slope = T(0.0);
    if (n_ > 0) {
      if (j == 0) {
        us = (*this)[0].u;
      } else if (j == n_) {
        us = (*this)[n_ - 1].u;
      } else {
        const Point& a = (*this)[j - 1];
        const Point& b = (*this)[j];
        slope = (b.u - a.u) / (b.t - a.t);
        us = a.u + slope * (x0 - a.t);
      }
    }
    while (j < n_ && (*this)[j].t < v1) {
      const double tj = (*this)[j].t;
      f(T(tj) - xs, us, slope);
      while (j + 1 < n_ && (*this)[j + 1].t == tj) ++j;  // across a vertical edge
      xs = T(tj);
      us = (*this)[j].u;
      ++j;
      slope = j < n_ ? T((*this)[j].u - us) / ((*this)[j].t - tj) : T(0.0);
    }
    f(x1 - xs, us, slope);
  }

  // Drops the points before the last one at or before t_min (queries at >= t_min are
  // unchanged).
  void forget_before(double t_min) {
    while (n_ >= 2 && (*this)[1].t <= t_min) {
      head_ = (head_ + 1) & mask_;
      --n_;
    }
  }

  std::size_t size() const { return n_; }
  const Point& operator[](std::size_t i) const { return buf_[(head_ + i) & mask_]; }
  T last() const { return n_ == 0 ? initial_ : (*this)[n_ - 1].u; }

 private:
  void check_time(double t) const {
    if (!std::isfinite(t)) throw std::invalid_argument("CommandHistory: time is not finite");
    if (n_ > 0 && t < (*this)[n_ - 1].t) throw std::invalid_argument("CommandHistory: time went backwards");
  }
  Point& back() { return buf_[(head_ + n_ - 1) & mask_]; }
  void append(double t, const T& u) {
    if (n_ == buf_.size()) {
      std::vector<Point> grown;
      grown.reserve(buf_.empty() ? 16 : 2 * buf_.size());
      for (std::size_t i = 0; i < n_; ++i) grown.push_back((*this)[i]);
      const std::size_t cap = grown.capacity();
      std::size_t pow2 = 16;
      while (pow2 < cap) pow2 *= 2;
      grown.resize(pow2, Point{0.0, T(0.0)});
      buf_ = std::move(grown);
      head_ = 0;
      mask_ = buf_.size() - 1;
    }
    buf_[(head_ + n_) & mask_] = Point{t, u};
    ++n_;
  }
  // First index with time > x.
  std::size_t upper(double x) const {
    std::size_t lo = 0, hi = n_;
    while (lo < hi) {
      const std::size_t mid = (lo + hi) / 2;
      if ((*this)[mid].t <= x) {
        lo = mid + 1;
      } else {
        hi = mid;
      }
    }
    return lo;
  }

  std::vector<Point> buf_;
  std::size_t head_ = 0, n_ = 0, mask_ = 0;
  T initial_;
};

template <typename T>
struct DynamicsState {
  double t = 0.0;  // s, time of the state
  T s{};           // m, route position
  T v{};           // m/s, >= 0
  T a_pt{};        // m/s^2, powertrain lag state (before the propulsion limit)
  T a_br{};        // m/s^2, brake lag state (<= 0)
  T a{};           // m/s^2, net acceleration at t (output: what an accelerometer reads)
  CommandHistory<T> history;
};

template <typename T>
struct DynamicsInput {
  T accel_cmd{};    // m/s^2, applied from the state's t on (ACC or the driver model)
  T grade_rad{};    // road grade at s (positive uphill)
  T grade_per_m{};  // d grade / ds (1/m), optional: the step uses the mid-step grade
  // When true, accel_cmd is ignored: the caller has already written the command into
  // st.history (hold() at the CAN frames' own timestamps, or push() for ramps).
  bool command_in_history = false;
  // True when the cruise drives: the command is the net acceleration the PCM aims for, and
  // it adds road_load_compensation times the flat road load (rolling + aero at the current
  // speed) to it. False for a driver's pedal command (a propulsion force per mass).
  bool net_command = false;
};

// A state at rest in the dynamics' sense: speed v0 with the command cmd0 held for ever
// (lag states at their targets).
// net_command: cmd0 is a cruise command (see DynamicsInput::net_command).
template <typename T>
DynamicsState<T> make_state(const VehicleParamsT<T>& p, T v0, T cmd0 = T(0.0), T s0 = T(0.0), double t0 = 0.0,
                            bool net_command = false);

// The PCM's road-load compensation at speed v: road_load_compensation times the flat road
// load (g c_rr + rho CdA v^2 / (2 m)); what it adds to a cruise command.
template <typename T>
T pcm_compensation(const VehicleParamsT<T>& p, const T& v);

// The PCM's gain on a cruise command at speed v: 1 + low_speed_gain (1 - v / fade) below
// the fade speed, 1 above it.
template <typename T>
T pcm_gain(const VehicleParamsT<T>& p, const T& v);

// min(traction, P / (m v)).
template <typename T>
T max_accel(const VehicleParamsT<T>& p, const T& v);

// (rolling + aero + grade) / m for a moving car: what a driver must command to hold v.
template <typename T>
T road_load_accel(const VehicleParamsT<T>& p, const T& v, const T& grade_rad);

// Advances `st` by dt (> 0; dt == 0 leaves it unchanged), applying in.accel_cmd from st.t.
template <typename T>
void advance(DynamicsState<T>& st, const DynamicsInput<T>& in, const VehicleParamsT<T>& p, double dt);

// The pure form: returns the state dt later (pass the state by std::move to reuse its
// history buffer).
template <typename T>
DynamicsState<T> step(DynamicsState<T> st, const DynamicsInput<T>& in, const VehicleParamsT<T>& p, double dt) {
  advance(st, in, p, dt);
  return st;
}

// The double instantiations are compiled once, in src/dynamics.cpp. Other scalar types
// (Ceres Jets) include sail/vehicle_model/internal/dynamics.hpp for the definitions.
extern template DynamicsState<double> make_state<double>(const VehicleParams&, double, double, double, double, bool);
extern template double pcm_compensation<double>(const VehicleParams&, const double&);
extern template double pcm_gain<double>(const VehicleParams&, const double&);
extern template double max_accel<double>(const VehicleParams&, const double&);
extern template double road_load_accel<double>(const VehicleParams&, const double&, const double&);
extern template void advance<double>(DynamicsState<double>&, const DynamicsInput<double>&, const VehicleParams&,
                                     double);

}  // namespace sail::vehicle_model
