// The templated implementation of sail/vehicle_model/dynamics.hpp (the model and its
// integration are described there). Not part of the documented API: included by
// src/dynamics.cpp, which compiles the double instantiations, and by code that runs the
// dynamics on another scalar type (calibration's Ceres Jets), so every scalar type runs
// exactly this code.
#pragma once

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "sail/vehicle_model/dynamics.hpp"
#include "sail/vehicle_model/params.hpp"

namespace sail::vehicle_model {

namespace internal {

template <typename T>
struct Integrals {
  T i1{};  // integral of f over the span so far
  T i2{};  // integral over the span of (integral of f from the span start)
  void add(const T& len, const T& j1, const T& j2) {
    i2 = i2 + i1 * len + j2;
    i1 = i1 + j1;
  }
};

// Exact response of tau a' = g0 + r sigma - a over [0, L] from a(0) = a0.
template <typename T>
struct LagPiece {
  T a_end, j1, j2;
};

template <typename T>
LagPiece<T> lag_piece(const T& a0, const T& g0, const T& r, const T& len, const T& tau) {
  using std::exp;
  const T e = exp(-len / tau);
  const T one_minus_e = 1.0 - e;
  const T c = a0 - g0 + r * tau;
  const T len2 = len * len;
  LagPiece<T> out;
  out.a_end = g0 + r * (len - tau) + c * e;
  out.j1 = g0 * len + r * (0.5 * len2 - tau * len) + c * tau * one_minus_e;
  out.j2 = 0.5 * g0 * len2 + r * (len2 * len / 6.0 - 0.5 * tau * len2) + c * tau * (len - tau * one_minus_e);
  return out;
}

// Roots of a(sigma) - (m0 + m1 sigma) on (0, len) for the lag response a(sigma) = g0 +
// r (sigma - tau) + (a0 - g0 + r tau) exp(-sigma/tau) (a_end = a(len)), in double,
// ascending; returns how many (0..2) and whether a <= the limit on the first part (the
// side flips at each root).
int clamp_crossings(double a0, double a_end, double g0, double r, double len, double tau, double m0,
                    double m1, double out[2], bool& first_below);

template <typename T>
struct PathsResult {
  T a_pt, a_br;
  Integrals<T> f;  // of a_prop + a_br
};

// The propulsion limit over a step, linear in time: M(t) = m0 + m1 (t - t_ref).
template <typename T>
struct Limit {
  T m0;
  T m1;
  double t_ref;
};

// Adds the integrals of min(a(sigma), mA + m1 sigma) over a lag piece.
template <typename T>
void add_pt_piece(const T& a0, const T& g0, const T& r, const T& len, const T& tau, const T& ma, const T& m1,
                  const LagPiece<T>& full, Integrals<T>& acc) {
  double roots[2];
  bool below = true;
  const int nr = clamp_crossings(value_of(a0), value_of(full.a_end), value_of(g0), value_of(r), value_of(len),
                                 value_of(tau), value_of(ma), value_of(m1), roots, below);
  auto add_limit = [&](const T& start, const T& l) {
    const T m_s = ma + m1 * start;
    const T l2 = l * l;
    acc.add(l, T(m_s * l + 0.5 * m1 * l2), T(0.5 * m_s * l2 + m1 * l2 * l / 6.0));
  };
  if (nr == 0) {
    if (below) {
      acc.add(len, full.j1, full.j2);
    } else {
      add_limit(T(0.0), len);
    }
    return;
  }
  T start = T(0.0);
  for (int k = 0; k <= nr; ++k) {
    const T end = k < nr ? T(roots[k]) : len;
    const T l = end - start;
    if (value_of(l) > 0.0) {
      if (below) {
        const T a_s = value_of(start) > 0.0 ? lag_piece(a0, g0, r, start, tau).a_end : a0;
        const LagPiece<T> part = lag_piece(a_s, T(g0 + r * start), r, l, tau);
        acc.add(l, part.j1, part.j2);
      } else {
        add_limit(start, l);
      }
    }
    below = !below;
    start = end;
  }
}

inline constexpr double kSliverS = 1e-12;  // s: command pieces shorter than this are rounding

// Splits a command piece at the target map's breakpoints and runs the lag over each part.
// kind 0: powertrain (target max(u, c), output clamped at the limit, which is ma at the
// piece start and has slope m1); kind 1: brake (target clamp(u - c, -bmax, 0)).
template <typename T>
void run_path_piece(int kind, const T& len, const T& u0, const T& slope, const VehicleParamsT<T>& p,
                    const T& ma, const T& m1, T& a, Integrals<T>& acc) {
  // A command edge that lands on the step's delayed window boundary (a command changed on
  // the step grid, like the driver model's every 10 ms) falls just inside it after
  // rounding: a sliver of ~1e-17 s whose lag response is below double resolution. Skipping
  // it halves the work of such steps and changes no state beyond ~1e-15 relative.
  if (!(value_of(len) > kSliverS)) return;
  const T& c = p.coast_threshold_mps2;
  const T bmin = c - p.max_brake_decel_mps2;  // below this u the brake target saturates
  double cuts[2];
  int nc = 0;
  const double sv = value_of(slope), uv = value_of(u0), lv = value_of(len);
  if (sv != 0.0) {
    const double b[2] = {value_of(c), value_of(bmin)};
    for (int i = 0; i < (kind == 0 ? 1 : 2); ++i) {
      const double sigma = (b[i] - uv) / sv;
      if (sigma > 0.0 && sigma < lv) cuts[nc++] = sigma;
    }
    if (nc == 2 && cuts[1] < cuts[0]) std::swap(cuts[0], cuts[1]);
  }
  const T& tau = kind == 0 ? p.powertrain_tau_s : p.brake_tau_s;
  T start = T(0.0);
  for (int k = 0; k <= nc; ++k) {
    const T end = k < nc ? T(cuts[k]) : len;
    const T l = end - start;
    if (value_of(l) > 0.0) {
      const T u_s = u0 + slope * start;
      const double u_mid = uv + sv * 0.5 * (value_of(start) + value_of(end));
      T g0, r;
      if (kind == 0) {
        if (u_mid > value_of(c)) {
          g0 = u_s;
          r = slope;
        } else {
          g0 = c;
          r = T(0.0);
        }
      } else {
        if (u_mid < value_of(bmin)) {
          g0 = -p.max_brake_decel_mps2;
          r = T(0.0);
        } else if (u_mid < value_of(c)) {
          g0 = u_s - c;
          r = slope;
        } else {
          g0 = T(0.0);
          r = T(0.0);
        }
      }
      if constexpr (std::is_same_v<T, double>) {
        // A released brake with no brake target (every command above the coast threshold,
        // most of a highway drive) stays at zero: no exp for a lag that has nothing to do.
        if (kind == 1 && a == 0.0 && g0 == 0.0 && r == 0.0) {
          acc.add(l, 0.0, 0.0);
          start = end;
          continue;
        }
      }
      const LagPiece<T> full = lag_piece(a, g0, r, l, tau);
      if (kind == 0) {
        add_pt_piece(a, g0, r, l, tau, T(ma + m1 * start), m1, full, acc);
      } else {
        acc.add(l, full.j1, full.j2);
      }
      a = full.a_end;
    }
    start = end;
  }
}

// What the PCM makes of a cruise command over a step: gain * u + m0 + m1 (t - t_ref), the
// low-speed gain held over the step and the road-load compensation linear in time (gain 1
// and no offset for a driver's pedal command).
template <typename T>
struct CommandMap {
  T gain = T(1.0);
  T m0 = T(0.0);
  T m1 = T(0.0);
  double t_ref = 0.0;
  bool identity() const { return value_of(gain) == 1.0 && value_of(m0) == 0.0 && value_of(m1) == 0.0; }
};

// Runs both paths over [ta, tb] from the given lag states, the delayed command mapped by
// `map`.
template <typename T>
PathsResult<T> propagate(const CommandHistory<T>& h, const VehicleParamsT<T>& p, double ta, double tb,
                         const T& a_pt0, const T& a_br0, const Limit<T>& lim, const CommandMap<T>& map) {
  PathsResult<T> r{a_pt0, a_br0, {}};
  const T d_pt = p.actuator_dead_time_s;
  const T d_br = p.actuator_dead_time_s + p.brake_activation_delay_s;
  const bool mapped = !map.identity();
  T offset = T(ta - lim.t_ref);  // of the current piece's start from the limit's reference
  T c_off = T(ta - map.t_ref);   // and from the map's
  h.pieces(T(ta) - d_pt, T(tb) - d_pt, [&](const T& len, const T& u0, const T& slope) {
    if (mapped) {
      run_path_piece(0, len, T(map.gain * u0 + map.m0 + map.m1 * c_off), T(map.gain * slope + map.m1), p,
                     T(lim.m0 + lim.m1 * offset), lim.m1, r.a_pt, r.f);
      c_off = c_off + len;
    } else {
      run_path_piece(0, len, u0, slope, p, T(lim.m0 + lim.m1 * offset), lim.m1, r.a_pt, r.f);
    }
    offset = offset + len;
  });
  Integrals<T> br;
  const T zero = T(0.0);
  c_off = T(ta - map.t_ref);
  h.pieces(T(ta) - d_br, T(tb) - d_br, [&](const T& len, const T& u0, const T& slope) {
    if (mapped) {
      run_path_piece(1, len, T(map.gain * u0 + map.m0 + map.m1 * c_off), T(map.gain * slope + map.m1), p, zero, zero,
                     r.a_br, br);
      c_off = c_off + len;
    } else {
      run_path_piece(1, len, u0, slope, p, zero, zero, r.a_br, br);
    }
  });
  r.f.i1 = r.f.i1 + br.i1;
  r.f.i2 = r.f.i2 + br.i2;
  return r;
}

// exp(z) - 1 and log(1 + y) by their Taylor series through the sixth power, for
// |z|, |y| <= kSeriesMax: the first omitted term is below 2e-20 of the result.
inline constexpr double kSeriesMax = 2e-3;
template <typename T>
T expm1_series(const T& z) {
  const T z2 = z * z;
  return z * ((1.0 + z * (1.0 / 2)) + z2 * ((1.0 / 6 + z * (1.0 / 24)) + z2 * (1.0 / 120 + z * (1.0 / 720))));
}
template <typename T>
T log1p_series(const T& y) {
  const T y2 = y * y;
  return y * ((1.0 + y * (-1.0 / 2)) + y2 * ((1.0 / 3 + y * (-1.0 / 4)) + y2 * (1.0 / 5 + y * (-1.0 / 6))));
}

// Exact solution of v' = k - b v^2 over [0, h] from v0 >= 0, stopping at v = 0.
template <typename T>
struct Riccati {
  T v;
  T dist;
  bool stopped = false;
  double t_stop = 0.0;
};

template <typename T>
Riccati<T> riccati(const T& v0, const T& k, const T& b, double h) {
  using std::atan;
  using std::cos;
  using std::expm1;
  using std::log;
  using std::log1p;
  using std::sin;
  using std::sqrt;
  using std::tan;
  Riccati<T> r{v0, T(0.0)};
  const double kv = value_of(k), bv = value_of(b), v0v = value_of(v0);
  if (bv == 0.0) {
    if (kv < 0.0 && v0v + kv * h <= 0.0) {
      const T ts = -v0 / k;
      r.v = T(0.0);
      r.dist = 0.5 * v0 * ts;
      r.stopped = true;
      r.t_stop = value_of(ts);
    } else {
      r.v = v0 + k * h;
      r.dist = v0 * h + 0.5 * k * h * h;
    }
    return r;
  }
  if (kv > 0.0) {
    // With e = exp(-2x) - 1 (expm1, exact near 0): tanh x = -e / (2 + e) and
    // log(cosh x + w sinh x) = x + log1p(e (1 - w) / 2): two calls instead of four, and
    // no cancellation for the small x of a 10 ms step.
    // The speed of the next step waits on this one: sqrt(k) once, scaled by sqrt(b) and
    // its reciprocal (which depend on the params only, computed off that path), instead
    // of a division and two square roots one after the other.
    const T sqrt_k = sqrt(k);
    const T sqrt_b = sqrt(b);
    const T c = sqrt_k * (1.0 / sqrt_b);  // sqrt(k / b)
    const T q = sqrt_k * sqrt_b;          // sqrt(k b)
    const T x = q * h;
    const T w = v0 / c;
    // For the small arguments of a plant step (|2x| and |y| about 1e-4) the Taylor series
    // to the sixth power leave a truncation error near 1e-20 relative, far below double
    // resolution, and cost a few multiply-adds instead of two libm calls.
    const T z = -2.0 * x;
    const T em = std::fabs(value_of(z)) <= kSeriesMax ? expm1_series(z) : T(expm1(z));
    // v = c (v0 + c th) / (c + v0 th) with th = -em / d, d = 2 + em: both over d, one
    // division instead of two in a row.
    const T d = 2.0 + em;
    r.v = c * (v0 * d - c * em) / (c * d - v0 * em);
    const T y = 0.5 * em * (1.0 - w);
    r.dist = (x + (std::fabs(value_of(y)) <= kSeriesMax ? log1p_series(y) : T(log1p(y)))) / b;
    return r;
  }
  if (kv == 0.0) {
    const T z = 1.0 + b * v0 * h;
    r.v = v0 / z;
    r.dist = log(z) / b;
    return r;
  }
  const T kk = -k;
  const T c = sqrt(kk / b);
  const T q = sqrt(kk * b);
  const T w = v0 / c;
  const T x = q * h;
  // The car stops inside the step when q h >= atan(w), i.e. (q h < pi / 2) tan(q h) >= w:
  // atan is only needed for the stop time.
  const bool short_step = value_of(x) < 1.5;
  T tn = short_step ? T(tan(x)) : T(0.0);
  if (!short_step || value_of(tn) >= value_of(w) || v0v <= 0.0) {
    const T phi = atan(w);  // q * t_stop
    if (value_of(x) >= value_of(phi) || v0v <= 0.0) {
      r.v = T(0.0);
      r.dist = -log(cos(phi)) / b;
      r.stopped = true;
      r.t_stop = value_of(phi / q);
      return r;
    }
    if (!short_step) tn = tan(x);
  }
  r.v = c * (v0 - c * tn) / (c + v0 * tn);
  r.dist = log(cos(x) + w * sin(x)) / b;
  return r;
}

}  // namespace internal

template <typename T>
T max_accel(const VehicleParamsT<T>& p, const T& v) {
  if (value_of(v) * value_of(p.mass_kg) * value_of(p.traction_limit_mps2) <= value_of(p.drivetrain_power_w)) {
    return p.traction_limit_mps2;
  }
  return p.drivetrain_power_w / (p.mass_kg * v);
}

template <typename T>
T road_load_accel(const VehicleParamsT<T>& p, const T& v, const T& grade_rad) {
  using std::cos;
  using std::sin;
  const T b = 0.5 * p.air_density_kgpm3 * p.drag_area_m2 / p.mass_kg;
  if (value_of(grade_rad) == 0.0) return p.gravity_mps2 * p.rolling_resistance + b * v * v;  // flat: exact
  return p.gravity_mps2 * (p.rolling_resistance * cos(grade_rad) + sin(grade_rad)) + b * v * v;
}

template <typename T>
T pcm_compensation(const VehicleParamsT<T>& p, const T& v) {
  if (value_of(p.road_load_compensation) == 0.0) return T(0.0);
  return p.road_load_compensation * road_load_accel(p, v, T(0.0));
}

template <typename T>
T pcm_gain(const VehicleParamsT<T>& p, const T& v) {
  if (!(value_of(v) < value_of(p.low_speed_gain_fade_mps))) return T(1.0);
  if constexpr (std::is_same_v<T, double>) {
    if (p.low_speed_gain == 0.0) return 1.0;  // (a Jet keeps the gain's derivative at 0)
  }
  return 1.0 + p.low_speed_gain * (1.0 - v / p.low_speed_gain_fade_mps);
}

template <typename T>
DynamicsState<T> make_state(const VehicleParamsT<T>& p, T v0, T cmd0, T s0, double t0, bool net_command) {
  DynamicsState<T> st;
  st.t = t0;
  st.s = s0;
  st.v = tmax(v0, T(0.0));
  st.history = CommandHistory<T>(cmd0);
  st.history.hold(t0, cmd0);
  const T& c = p.coast_threshold_mps2;
  const T w0 = net_command ? T(pcm_gain(p, st.v) * cmd0 + pcm_compensation(p, st.v)) : cmd0;
  st.a_pt = tmax(w0, c);
  st.a_br = tmin(tmax(T(w0 - c), T(-p.max_brake_decel_mps2)), T(0.0));
  const T f = tmin(st.a_pt, max_accel(p, st.v)) + st.a_br;
  if (value_of(st.v) > 0.0) {
    st.a = f - road_load_accel(p, st.v, T(0.0));
  } else {
    const T net = f - p.gravity_mps2 * p.rolling_resistance;
    st.a = value_of(net) > 0.0 ? net : T(0.0);
  }
  return st;
}

template <typename T>
void advance(DynamicsState<T>& st, const DynamicsInput<T>& in, const VehicleParamsT<T>& p, double dt) {
  using std::cos;
  using std::sin;
  if (!(dt >= 0.0) || !std::isfinite(dt)) throw std::invalid_argument("dynamics step: dt must be >= 0 and finite");
  if (dt == 0.0) return;
  if (!in.command_in_history) st.history.hold(st.t, in.accel_cmd);
  const double t0 = st.t;
  const double h = dt;
  const T v0 = st.v;
  const T g = p.gravity_mps2;
  const T theta = in.grade_rad + in.grade_per_m * (0.5 * h * v0);
  // A flat road (the I-24 table has no grade) skips sin and cos: exact, and a tenth of a step.
  const bool flat = value_of(theta) == 0.0;
  const T sin_g = flat ? T(0.0) : T(g * sin(theta));                                  // grade part of A
  const T roll = flat ? T(g * p.rolling_resistance) : T(g * p.rolling_resistance * cos(theta));  // rolling part of A
  const T a_coef = roll + sin_g;
  const T b_coef = 0.5 * p.air_density_kgpm3 * p.drag_area_m2 / p.mass_kg;
  const bool moving = value_of(v0) > 0.0;

  // The propulsion limit along the step: the speed is predicted to second order from the
  // net acceleration and its rate at t0 (v0 + a t + j t^2 / 2), the limit's mean over the
  // step is Simpson's rule on a_max at t0, mid-step and end, and its slope comes from the
  // end values, so where a_pt meets the falling power limit the crossing is placed well.
  const T m_start = max_accel(p, v0);
  const bool clamped = value_of(st.a_pt) > value_of(m_start);
  const T f0 = (clamped ? m_start : st.a_pt) + st.a_br;
  T a_now = moving ? T(f0 - a_coef - b_coef * v0 * v0) : T(f0 - a_coef);
  if (!moving && value_of(a_now) < 0.0) a_now = T(0.0);
  // The PCM's road-load compensation over the step, linear in time from its value and rate
  // at t0 (exact to first order; the speed it follows changes by a_now dt over the step).
  // The low-speed gain is held at its value at t0: it moves by low_speed_gain a dt / fade
  // over a step, a few parts in 1e4 on the bench's 10 ms.
  internal::CommandMap<T> comp;
  comp.t_ref = t0;
  if (in.net_command) {
    comp.gain = pcm_gain(p, v0);
    if (value_of(p.road_load_compensation) != 0.0) {
      comp.m0 = pcm_compensation(p, v0);
      if (moving) comp.m1 = p.road_load_compensation * 2.0 * b_coef * v0 * a_now;
    }
  }
  T jerk = T(0.0);
  if (moving) {
    const T& c = p.coast_threshold_mps2;
    const T u_pt = comp.gain * st.history.at(T(t0) - p.actuator_dead_time_s) + comp.m0;
    const T u_br = comp.gain * st.history.at(T(t0) - p.actuator_dead_time_s - p.brake_activation_delay_s) + comp.m0;
    const T tgt_br = tmin(tmax(T(u_br - c), T(-p.max_brake_decel_mps2)), T(0.0));
    const bool power = value_of(v0) * value_of(p.mass_kg) * value_of(p.traction_limit_mps2) >
                       value_of(p.drivetrain_power_w);
    const T d_prop = clamped ? (power ? T(-m_start / v0 * a_now) : T(0.0))
                             : T((tmax(u_pt, c) - st.a_pt) / p.powertrain_tau_s);
    jerk = d_prop + (tgt_br - st.a_br) / p.brake_tau_s - 2.0 * b_coef * v0 * a_now;
  }
  const T v_mid = tmax(T(v0 + 0.5 * h * a_now + 0.125 * h * h * jerk), T(0.0));
  const T v_end = tmax(T(v0 + h * a_now + 0.5 * h * h * jerk), T(0.0));
  const T m_mid = max_accel(p, v_mid);
  const T m_end = max_accel(p, v_end);
  const internal::Limit<T> m_lim{T((m_start + 4.0 * m_mid + m_end) / 6.0), T((m_end - m_start) / h), t0 + 0.5 * h};

  const auto full = internal::propagate(st.history, p, t0, t0 + h, st.a_pt, st.a_br, m_lim, comp);

  T v1 = v0;
  T s1 = st.s;
  // Integrates the motion over [t0 + tau0, t0 + h] from speed vs with the forcing
  // integrals `fi` of that span.
  auto move = [&](double tau0, const T& vs, const internal::Integrals<T>& fi, const T& as_pt, const T& as_br) {
    const double span = h - tau0;
    const T fbar = fi.i1 / span;
    auto ric = internal::riccati(vs, T(fbar - a_coef), b_coef, span);
    T corr = fi.i2 - 0.5 * fbar * span * span;
    if (ric.stopped && ric.t_stop > 0.0 && ric.t_stop < span) {
      // Stops inside the span: iterate the stop time to the fixed point of "the solution
      // with the mean forcing up to the stop stops there" (exact when B = 0).
      corr = T(0.0);
      double ts = ric.t_stop;
      for (int it = 0; it < 12; ++it) {
        const auto part = internal::propagate(st.history, p, t0 + tau0, t0 + tau0 + ts, as_pt, as_br, m_lim, comp);
        const T fb = part.f.i1 / ts;
        const auto r2 = internal::riccati(vs, T(fb - a_coef), b_coef, span);
        if (!r2.stopped || !(r2.t_stop > 0.0)) break;
        ric = r2;
        corr = part.f.i2 - 0.5 * fb * ts * ts;
        const bool done = std::fabs(r2.t_stop - ts) <= 1e-14 * span;
        ts = r2.t_stop;
        if (done) break;
      }
    } else if (ric.stopped) {
      corr = T(0.0);
    }
    if (ric.stopped) {
      v1 = T(0.0);
    } else {
      // First-order effect of the forcing's variation about its mean through the drag:
      // dv(h) = -2 B v_mean * integral (f - F)(h - sigma) d sigma, and that integral is corr.
      v1 = tmax(T(ric.v - b_coef * (vs + ric.v) * corr), T(0.0));
    }
    const T ds = ric.dist + corr;
    s1 = value_of(ds) > 0.0 ? T(st.s + ds) : st.s;
  };

  if (moving) {
    move(0.0, v0, full.f, st.a_pt, st.a_br);
  } else {
    // Standstill: held while the forcing does not beat grade plus static rolling resistance.
    auto excess = [&](const T& a_pt, const T& a_br, const T& m) {
      return value_of(T(tmin(a_pt, m) + a_br - sin_g - roll));
    };
    auto limit_at = [&](double t) { return T(m_lim.m0 + m_lim.m1 * (t - m_lim.t_ref)); };
    const double ex0 = excess(st.a_pt, st.a_br, max_accel(p, T(0.0)));
    const double ex1 = excess(full.a_pt, full.a_br, limit_at(t0 + h));
    if (ex1 > 0.0) {
      double go = 0.0;
      if (!(ex0 > 0.0)) {
        double lo = 0.0, hi = h;
        for (int i = 0; i < 60 && hi - lo > 1e-12 * h; ++i) {
          const double mid = 0.5 * (lo + hi);
          const auto pm = internal::propagate(st.history, p, t0, t0 + mid, st.a_pt, st.a_br, m_lim, comp);
          if (excess(pm.a_pt, pm.a_br, limit_at(t0 + mid)) > 0.0) {
            hi = mid;
          } else {
            lo = mid;
          }
        }
        go = hi;
      }
      if (go < h) {
        if (go > 0.0) {
          const auto pre = internal::propagate(st.history, p, t0, t0 + go, st.a_pt, st.a_br, m_lim, comp);
          const auto post = internal::propagate(st.history, p, t0 + go, t0 + h, pre.a_pt, pre.a_br, m_lim, comp);
          move(go, T(0.0), post.f, pre.a_pt, pre.a_br);
        } else {
          move(0.0, T(0.0), full.f, st.a_pt, st.a_br);
        }
      }
    }
  }

  st.t = t0 + h;
  st.s = s1;
  st.v = v1;
  st.a_pt = full.a_pt;
  st.a_br = full.a_br;
  const T f1 = tmin(st.a_pt, max_accel(p, v1)) + st.a_br;
  if (value_of(v1) > 0.0) {
    st.a = f1 - a_coef - b_coef * v1 * v1;
  } else {
    const T net = f1 - a_coef;
    st.a = value_of(net) > 0.0 ? net : T(0.0);
  }
  st.history.forget_before(st.t - value_of(p.actuator_dead_time_s + p.brake_activation_delay_s) - 1.0);
}

}  // namespace sail::vehicle_model
