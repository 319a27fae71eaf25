#include "sail/calibration/plant_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include <ceres/ceres.h>

#include "sail/vehicle_model/internal/dynamics.hpp"

namespace sail::calibration {

namespace {

constexpr int kCoef = static_cast<int>(kFittableCoefficients.size());
// Commands this long before a window's start are read by its first delayed commands: the
// model's largest dead time plus brake delay (2 s + 2 s), and a margin.
constexpr double kLookbackS = 4.5;

template <typename T>
T& coefficient(vehicle_model::VehicleParamsT<T>& p, int which) {
  switch (which) {
    case 0: return p.actuator_dead_time_s;
    case 1: return p.powertrain_tau_s;
    case 2: return p.brake_tau_s;
    case 3: return p.brake_activation_delay_s;
    case 4: return p.coast_threshold_mps2;
    case 5: return p.rolling_resistance;
    case 6: return p.drag_area_m2;
    case 7: return p.standstill_release_delay_s;
    case 8: return p.low_speed_gain;
    default: return p.low_speed_gain_fade_mps;
  }
}

// The standstill release delay is profiled, not fitted on Jets (kFittableCoefficients).
constexpr int kReleaseDelay = 7;

// A speed sensor that reads 0 below floor (the RAV4's SPEED does below about 0.37 m/s).
template <typename T>
T as_reported(const T& v, double floor) {
  return vehicle_model::value_of(v) < floor ? T(0.0) : v;
}

// One multiple-shooting window: the commands that act on it and the speeds it is fitted to.
// Its simulation starts at t_sim (warmup_s before the first sample, or the engagement)
// with the lags settled on the command then; by the first sample they have forgotten that
// guess, and the free starting speed absorbs what the guess did to the speed meanwhile.
struct Window {
  double t_sim = 0;
  double u_before = 0;                 // the command in force before commands[0]
  std::vector<CommandPoint> commands;  // from t_sim - kLookbackS (or the engagement) to the end
  std::vector<SpeedPoint> samples;     // the residuals' times and reported speeds
  double u_sim = 0;                    // the command in force at t_sim
  double v_guess = 0;                  // the reported speed nearest t_sim
  double max_step_s = 0.1;             // the simulation's longest step (the sample period)
  // Moves off from standstill: where, on the recording, a positive command with
  // RELEASE_STANDSTILL first reached the stopped car (StandstillHold holds it from there),
  // and where the first positive command did (held from there: without the release too).
  std::vector<double> releases, holds_from;
  double speed_floor = 0;              // the SPEED sensor's floor on this drive
  std::vector<PcmPoint> pcm;           // the recorded PCM_CRUISE over the window
};

// The commands as the PCM acts on them with the standstill hold of delay_s after each
// release: f(t, u) in time order, u held from t.
template <typename F>
void held_commands(const Window& w, double delay_s, F&& f) {
  auto held = [&](double t, double u) {
    for (std::size_t i = 0; i < w.releases.size(); ++i)
      if (t >= w.holds_from[i] && t < w.releases[i] + delay_s) return std::min(u, 0.0);
    return u;
  };
  std::size_t next_end = 0;  // releases in time order: emit the command in force at r + delay
  double u_raw = w.u_before;
  for (const CommandPoint& c : w.commands) {
    while (next_end < w.releases.size() && w.releases[next_end] + delay_s <= c.t_s) {
      const double te = w.releases[next_end] + delay_s;
      if (te > w.commands.front().t_s && delay_s > 0) f(te, held(te, u_raw));
      ++next_end;
    }
    u_raw = c.accel_mps2;
    f(c.t_s, held(c.t_s, u_raw));
  }
  for (; next_end < w.releases.size(); ++next_end)
    if (delay_s > 0) f(w.releases[next_end] + delay_s, u_raw);
}

// The command in force at t (the last at or before it), or `otherwise`.
double command_at(const std::vector<CommandPoint>& cmds, double t, double otherwise) {
  auto it = std::upper_bound(cmds.begin(), cmds.end(), t, [](double x, const CommandPoint& c) { return x < c.t_s; });
  return it == cmds.begin() ? otherwise : std::prev(it)->accel_mps2;
}

// The SPEED sensor's floor: where a drive reads exactly 0 and its smallest other reading
// is well above the signal's resolution (0.01 km/h), below that smallest reading it reads 0.
double speed_floor_of(const Drive& drive) {
  bool zero = false;
  double smallest = std::numeric_limits<double>::infinity();
  for (const DriveSegment& seg : drive.segments)
    for (const SpeedPoint& sp : seg.speeds) {
      if (sp.v_mps == 0) zero = true;
      else if (sp.v_mps > 0) smallest = std::min(smallest, sp.v_mps);
    }
  return zero && std::isfinite(smallest) && smallest > 0.1 ? smallest : 0.0;
}

std::vector<Window> make_windows(const Drive& drive, const PlantFitOptions& o) {
  std::vector<Window> out;
  const double floor = speed_floor_of(drive);
  for (const DriveSegment& seg : drive.segments) {
    if (seg.speeds.empty() || seg.commands.empty()) continue;
    // Residuals from the first instant a full warm-up fits in the stretch; window edges
    // every window_s from there; a last piece under half a window joins the one before.
    const double first = std::max(seg.start_s, seg.engaged_s + o.warmup_s);
    if (seg.end_s <= first) continue;
    std::vector<double> edges{first};
    while (seg.end_s - edges.back() >= 1.5 * o.window_s) edges.push_back(edges.back() + o.window_s);
    edges.push_back(seg.end_s);
    for (std::size_t w = 0; w + 1 < edges.size(); ++w) {
      Window win;
      double next = -std::numeric_limits<double>::infinity();
      for (const SpeedPoint& sp : seg.speeds) {
        if (sp.t_s < edges[w] || sp.t_s > edges[w + 1]) continue;
        if (sp.t_s + 1e-9 < next) continue;
        win.samples.push_back(sp);
        next = (win.samples.size() == 1 ? sp.t_s : next) + o.sample_period_s;
      }
      if (win.samples.size() < 5) continue;
      // Standstill, creep and moving off are not what the lags describe (and a stop inside
      // a step is resolved only to the step): windows that slow below min_speed_mps are
      // left out.
      const bool slow = o.min_speed_mps > 0 && std::any_of(seg.speeds.begin(), seg.speeds.end(), [&](const SpeedPoint& sp) {
        return sp.t_s >= edges[w] - o.warmup_s && sp.t_s <= edges[w + 1] && sp.v_mps < o.min_speed_mps;
      });
      if (slow) continue;
      win.t_sim = std::max(win.samples.front().t_s - o.warmup_s, seg.engaged_s);
      win.max_step_s = o.sample_period_s;
      const double from = win.t_sim - kLookbackS;
      const double to = win.samples.back().t_s;
      win.u_before = command_at(seg.commands, from, seg.commands.front().accel_mps2);
      for (const CommandPoint& c : seg.commands)
        if (c.t_s > from && c.t_s <= to) win.commands.push_back(c);
      win.u_sim = command_at(seg.commands, win.t_sim, win.u_before);
      // Releases from standstill: the recorded car stopped (SPEED 0) and a positive command
      // with RELEASE_STANDSTILL arrived.
      {
        auto sp = seg.speeds.begin();
        bool stopped = false, released = false;
        double first_positive = -1;
        for (const CommandPoint& c : seg.commands) {
          while (sp != seg.speeds.end() && sp->t_s <= c.t_s) {
            if (sp->v_mps > 0) stopped = false, released = false, first_positive = -1;
            else stopped = true;
            ++sp;
          }
          if (!stopped || released || !(c.accel_mps2 > 0)) continue;
          if (first_positive < 0) first_positive = c.t_s;
          if (c.release_standstill) {
            released = true;
            if (c.t_s > from && c.t_s <= to) win.releases.push_back(c.t_s), win.holds_from.push_back(first_positive);
          }
        }
      }
      win.speed_floor = floor;
      for (const PcmPoint& q : seg.pcm)
        if (q.t_s >= win.t_sim - 1.0 && q.t_s <= to) win.pcm.push_back(q);
      auto near = std::lower_bound(seg.speeds.begin(), seg.speeds.end(), win.t_sim,
                                   [](const SpeedPoint& sp, double t) { return sp.t_s < t; });
      win.v_guess = (near == seg.speeds.end() ? seg.speeds.back() : *near).v_mps;
      out.push_back(std::move(win));
    }
  }
  return out;
}

// Simulates a window from its speed v_sim and writes simulated minus reported speed per
// sample. Steps of at most one sample period: one dynamics call is exact for the lags at
// any length, but its speed carries an error of order dt^3 where the forcing varies.
// The window's commands are the ACC's: net accelerations the PCM compensates road load for
// (DynamicsInput::net_command), held at standstill like StandstillHold does.
template <typename T, typename Visit>
void run_window(const Window& w, const vehicle_model::VehicleParamsT<T>& p, const T& v_sim, Visit&& visit) {
  vehicle_model::DynamicsState<T> st;
  st.t = w.t_sim;
  st.v = vehicle_model::tmax(v_sim, T(0.0));
  st.history = vehicle_model::CommandHistory<T>(T(w.u_before));
  const double delay = vehicle_model::value_of(p.standstill_release_delay_s);
  double u0 = w.u_before;
  held_commands(w, delay, [&](double t, double u) {
    st.history.hold(t, T(u));
    if (t <= w.t_sim) u0 = u;
  });
  const T& c = p.coast_threshold_mps2;
  const T w0 = vehicle_model::pcm_gain(p, st.v) * T(u0) + vehicle_model::pcm_compensation(p, st.v);
  st.a_pt = vehicle_model::tmax(w0, c);
  st.a_br = vehicle_model::tmin(vehicle_model::tmax(T(w0 - c), T(-p.max_brake_decel_mps2)), T(0.0));
  vehicle_model::DynamicsInput<T> in;
  in.command_in_history = true;
  in.net_command = true;
  for (std::size_t k = 0; k < w.samples.size(); ++k) {
    const double target = w.samples[k].t_s;
    while (target - st.t > 1e-12) vehicle_model::advance(st, in, p, std::min(w.max_step_s, target - st.t));
    visit(k, st);
  }
}

// Simulates a window from its speed v_sim and writes simulated minus reported speed per
// sample (the simulated speed as the SPEED sensor would report it). Steps of at most one
// sample period: one dynamics call is exact for the lags at any length, but its speed
// carries an error of order dt^3 where the forcing varies.
template <typename T>
void window_residuals(const Window& w, const vehicle_model::VehicleParamsT<T>& p, const T& v_sim, T* residuals) {
  run_window(w, p, v_sim, [&](std::size_t k, const vehicle_model::DynamicsState<T>& st) {
    residuals[k] = as_reported(st.v, w.speed_floor) - T(w.samples[k].v_mps);
  });
}

struct WindowCost {
  const Window* window;
  vehicle_model::VehicleParams base;
  template <typename T>
  bool operator()(const T* coef, const T* init, T* residuals) const {
    vehicle_model::VehicleParamsT<T> p = vehicle_model::params_cast<T>(base);
    for (int i = 0; i < kCoef; ++i) coefficient(p, i) = coef[i];
    window_residuals(*window, p, init[0], residuals);
    return true;
  }
};

std::vector<int> fitted_indexes(const PlantFitOptions& o) {
  if (o.fit.empty()) throw std::invalid_argument("fit: no coefficient to fit");
  if (!(o.window_s > 0) || !std::isfinite(o.window_s))
    throw std::invalid_argument("fit: the window must be a positive number of seconds");
  if (!(o.warmup_s >= 0) || !std::isfinite(o.warmup_s))
    throw std::invalid_argument("fit: the warm-up must be a number of seconds >= 0");
  if (!(o.sample_period_s > 0) || !std::isfinite(o.sample_period_s))
    throw std::invalid_argument("fit: the sample period must be a positive number of seconds");
  // Else the window edges do not advance (edges.back() + 1e-20 == edges.back()) or the
  // simulation takes steps without end.
  char buf[200];
  if (o.sample_period_s < kMinSamplePeriodS) {
    std::snprintf(buf, sizeof buf, "fit: the sample period must be at least %g s, got %g s", kMinSamplePeriodS,
                  o.sample_period_s);
    throw std::invalid_argument(buf);
  }
  const double min_window = std::max(kMinWindowS, kMinWindowSamples * o.sample_period_s);
  if (o.window_s < min_window) {
    std::snprintf(buf, sizeof buf, "fit: the window must be at least %g s and %d sample periods (%g s at %g s), got %g s",
                  kMinWindowS, kMinWindowSamples, min_window, o.sample_period_s, o.window_s);
    throw std::invalid_argument(buf);
  }
  std::vector<int> idx;
  for (const std::string& key : o.fit) {
    const auto it = std::find(kFittableCoefficients.begin(), kFittableCoefficients.end(), key);
    if (it == kFittableCoefficients.end()) {
      std::string known;
      for (auto k : kFittableCoefficients) known += (known.empty() ? "" : ", ") + std::string(k);
      throw std::invalid_argument("fit: cannot fit \"" + key + "\" (fittable: " + known + ")");
    }
    const int i = static_cast<int>(it - kFittableCoefficients.begin());
    if (std::find(idx.begin(), idx.end(), i) != idx.end())
      throw std::invalid_argument("fit: \"" + key + "\" is listed twice");
    idx.push_back(i);
  }
  std::sort(idx.begin(), idx.end());
  return idx;
}

void check_windows(const std::vector<Window>& windows, const PlantFitOptions& o) {
  if (windows.empty()) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "fit: the drive has no window to fit (no engaged stretch that, after a %.3g s warm-up, has 5 speed "
                  "samples %.3g s apart",
                  o.warmup_s, o.sample_period_s);
    std::string msg = buf;
    if (o.min_speed_mps > 0) {
      std::snprintf(buf, sizeof buf, " without slowing below %.3g m/s", o.min_speed_mps);
      msg += buf;
    }
    throw std::invalid_argument(msg + ")");
  }
}

// The multiple-shooting problem over `windows`, solved: the coefficients in `coef` (only
// those listed in `fitted` are freed; none: only the windows' own starting states are
// fitted) and each window's starting speed.
struct Solved {
  ceres::Solver::Summary summary;
  std::size_t residuals = 0;
  bool have_cov = false;
  std::array<double, kCoef * kCoef> cov{};
};

Solved solve(const std::vector<Window>& windows, const vehicle_model::VehicleParams& base, std::array<double, kCoef>& coef,
             const std::vector<int>& fitted, const PlantFitOptions& options, bool covariance_wanted) {
  std::vector<double> v_sim(windows.size());
  ceres::Problem problem;
  Solved out;
  for (std::size_t w = 0; w < windows.size(); ++w) {
    v_sim[w] = windows[w].v_guess;
    const int n = static_cast<int>(windows[w].samples.size());
    auto* cost = new ceres::AutoDiffCostFunction<WindowCost, ceres::DYNAMIC, kCoef, 1>(new WindowCost{&windows[w], base}, n);
    problem.AddResidualBlock(cost, nullptr, coef.data(), &v_sim[w]);
    problem.SetParameterLowerBound(&v_sim[w], 0, 0.0);
    out.residuals += static_cast<std::size_t>(n);
  }
  std::vector<int> jet_fitted = fitted;
  std::erase(jet_fitted, kReleaseDelay);
  if (jet_fitted.empty()) {
    problem.SetParameterBlockConstant(coef.data());
  } else {
    std::vector<int> constant;
    for (int i = 0; i < kCoef; ++i)
      if (std::find(jet_fitted.begin(), jet_fitted.end(), i) == jet_fitted.end()) constant.push_back(i);
    if (!constant.empty()) problem.SetManifold(coef.data(), new ceres::SubsetManifold(kCoef, constant));
    for (int i : fitted) {
      if (i == kReleaseDelay) continue;  // held on Jets; profiled
      const vehicle_model::ParamSpec* spec = vehicle_model::find_param_spec(kFittableCoefficients[static_cast<std::size_t>(i)]);
      problem.SetParameterLowerBound(coef.data(), i, spec->domain_min);
      problem.SetParameterUpperBound(coef.data(), i, spec->domain_max);
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;  // the windows' own blocks are eliminated
  so.max_num_iterations = options.max_iterations;
  so.num_threads = std::max(1, options.threads);
  so.logging_type = ceres::SILENT;
  ceres::Solve(so, &problem, &out.summary);

  if (covariance_wanted && !jet_fitted.empty()) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    // A pseudo-inverse: a coefficient the drive says nothing about (say the coast threshold
    // of a drive that never brakes) must not void the others' covariance.
    co.null_space_rank = -1;
    co.num_threads = so.num_threads;
    ceres::Covariance covariance(co);
    const std::vector<std::pair<const double*, const double*>> blocks{{coef.data(), coef.data()}};
    if (covariance.Compute(blocks, &problem))
      out.have_cov = covariance.GetCovarianceBlock(coef.data(), coef.data(), out.cov.data());
  }
  return out;
}

std::array<double, kCoef> coefficients_of(vehicle_model::VehicleParams p) {
  std::array<double, kCoef> c{};
  for (int i = 0; i < kCoef; ++i) c[static_cast<std::size_t>(i)] = coefficient(p, i);
  return c;
}

// Every third sample of each window: enough for the dead-time profile to find its valley.
std::vector<Window> thinned(const std::vector<Window>& windows, std::size_t every) {
  std::vector<Window> out = windows;
  for (Window& w : out) {
    std::vector<SpeedPoint> kept;
    for (std::size_t k = 0; k < w.samples.size(); k += every) kept.push_back(w.samples[k]);
    w.samples = std::move(kept);
  }
  return out;
}

double rms_of(const Solved& s) { return std::sqrt(2.0 * s.summary.final_cost / static_cast<double>(s.residuals)); }

// The release delay's profile: the windows that move off from standstill scored (their
// starting speeds fitted, the rest held) at each point of a 0.05 s grid over the plausible
// range; the best point, and the half-width of the points whose cost is within one residual
// variance of it (a 1-sd interval for one profiled parameter).
struct DelayProfile {
  bool identified = false;
  double best = 0, halfwidth = 0;
};

DelayProfile profile_release_delay(const std::vector<Window>& windows, const vehicle_model::VehicleParams& base,
                                   const std::array<double, kCoef>& coef, const PlantFitOptions& options, double lo,
                                   double hi, double sigma2) {
  std::vector<Window> moving_off;
  for (const Window& w : windows)
    if (!w.releases.empty()) moving_off.push_back(w);
  DelayProfile out;
  if (moving_off.empty()) return out;
  std::vector<std::pair<double, double>> costs;
  const int n = std::max(2, static_cast<int>(std::lround((hi - lo) / 0.05)) + 1);
  for (int k = 0; k < n; ++k) {
    std::array<double, kCoef> c = coef;
    c[kReleaseDelay] = lo + (hi - lo) * k / (n - 1);
    vehicle_model::VehicleParams p = base;
    coefficient(p, kReleaseDelay) = c[kReleaseDelay];
    costs.emplace_back(c[kReleaseDelay], 2.0 * solve(moving_off, p, c, {}, options, false).summary.final_cost);
  }
  const auto best = std::min_element(costs.begin(), costs.end(), [](auto& a, auto& b) { return a.second < b.second; });
  out.identified = true;
  out.best = best->first;
  double lo_in = best->first, hi_in = best->first;
  for (const auto& [d, c] : costs)
    if (c <= best->second + (std::isfinite(sigma2) ? sigma2 : 0.0)) lo_in = std::min(lo_in, d), hi_in = std::max(hi_in, d);
  out.halfwidth = std::max(0.5 * (hi_in - lo_in), 0.025);
  return out;
}

PlantFitResult fit_windows(const std::vector<Window>& windows, const vehicle_model::VehicleParams& initial,
                           const PlantFitOptions& options, const vehicle_model::ParamsDocument* initial_document) {
  const std::vector<int> fitted = fitted_indexes(options);
  check_windows(windows, options);

  vehicle_model::VehicleParams p0 = initial;
  std::array<double, kCoef> coef = coefficients_of(initial);
  // Where to start. A delay and a slower lag can stand in for each other, so the cost has
  // more than one valley in the dead time, and their basins are not nested (seen on a
  // closed-loop drive: from a 0.10 s or 0.20 s start the fit finds the car, from 0.12 s or
  // 0.15 s a dead time of 0 with a 30% slower powertrain and every deceleration braked, at
  // twice the residual). So the dead time is first profiled: held at each point of a grid
  // over its plausible range while the smooth coefficients (lags, road load) are fitted,
  // and the best point is the start.
  std::vector<int> smooth;  // without the dead time and the ones that switch paths or edges
  for (int i : fitted)
    if (i != 0 && i != 3 && i != 4 && i != kReleaseDelay) smooth.push_back(i);
  auto range_of = [&](int i) {
    const vehicle_model::ParamSpec* spec = vehicle_model::find_param_spec(kFittableCoefficients[static_cast<std::size_t>(i)]);
    if (initial_document) {
      const vehicle_model::ParamMeta& m = initial_document->meta_of(spec->key);
      return std::pair{m.min, m.max};
    }
    return std::pair{spec->default_min, spec->default_max};
  };
  const bool dead_time_fitted = std::find(fitted.begin(), fitted.end(), 0) != fitted.end();
  if (dead_time_fitted && options.dead_time_grid > 1) {
    const auto [lo, hi] = range_of(0);
    // The profile only has to find the right valley: every third residual and a few
    // iterations per point will do.
    PlantFitOptions profile = options;
    profile.max_iterations = std::min(options.max_iterations, 8);
    const std::vector<Window> sparse = thinned(windows, 3);
    double best_cost = std::numeric_limits<double>::infinity();
    std::array<double, kCoef> best = coef;
    for (int k = 0; k < options.dead_time_grid; ++k) {
      std::array<double, kCoef> start = coefficients_of(initial);
      start[0] = lo + (hi - lo) * k / (options.dead_time_grid - 1);
      const double cost = solve(sparse, initial, start, smooth, profile, false).summary.final_cost;
      if (cost < best_cost) best_cost = cost, best = start;
    }
    coef = best;
  }
  // The release delay shifts a move-off by whole seconds, which the dead time and lags
  // would otherwise bend to absorb: profiled at the start, before they are fitted.
  const bool delay_fitted = std::find(fitted.begin(), fitted.end(), kReleaseDelay) != fitted.end();
  auto profile_delay = [&](double sigma2) {
    vehicle_model::VehicleParams at = initial;
    for (int i : fitted) coefficient(at, i) = coef[static_cast<std::size_t>(i)];
    const auto [lo, hi] = range_of(kReleaseDelay);
    return profile_release_delay(windows, at, coef, options, lo, hi, sigma2);
  };
  if (delay_fitted) {
    const DelayProfile first = profile_delay(std::numeric_limits<double>::quiet_NaN());
    if (first.identified) coef[kReleaseDelay] = first.best;
  }
  // Then the coast threshold and the brake delay (they switch a command between the two
  // paths, and from a start far off pull the others into another valley) stay held while
  // the rest settle, and last everything is fitted together.
  std::vector<int> held_switches = smooth;
  if (dead_time_fitted) held_switches.push_back(0);
  std::sort(held_switches.begin(), held_switches.end());
  if (!held_switches.empty() && held_switches.size() < fitted.size()) solve(windows, initial, coef, held_switches, options, false);
  Solved solved = solve(windows, initial, coef, fitted, options, true);
  // The release delay, profiled with the rest held at their fit, and the rest refitted at
  // the delay found (the moving-off window's lags saw the old one).
  DelayProfile delay;
  if (delay_fitted) {
    const double dof0 = static_cast<double>(solved.residuals) - static_cast<double>(fitted.size() + windows.size());
    const double sigma2 = dof0 > 0 ? 2.0 * solved.summary.final_cost / dof0 : std::numeric_limits<double>::quiet_NaN();
    delay = profile_delay(sigma2);
    if (delay.identified && delay.best != coef[kReleaseDelay]) {
      coef[kReleaseDelay] = delay.best;
      solved = solve(windows, initial, coef, fitted, options, true);
    }
  }
  const ceres::Solver::Summary& summary = solved.summary;
  const std::size_t n_residuals = solved.residuals;

  PlantFitResult out;
  out.windows = windows.size();
  out.residuals = n_residuals;
  out.speed_floor_mps = windows.front().speed_floor;
  {
    // The initial coefficients scored like speed_rms: each window's own start fitted.
    std::array<double, kCoef> held = coefficients_of(initial);
    out.rms_initial_mps = rms_of(solve(windows, initial, held, {}, options, false));
  }
  out.rms_fitted_mps = rms_of(solved);
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.report = summary.BriefReport();
  out.params = initial;
  for (int i : fitted) coefficient(out.params, i) = coef[static_cast<std::size_t>(i)];
  const bool have_cov = solved.have_cov;
  const auto& cov = solved.cov;

  const double dof = static_cast<double>(n_residuals) - static_cast<double>(fitted.size() + windows.size());
  const double sigma2 = dof > 0 ? 2.0 * summary.final_cost / dof : std::numeric_limits<double>::quiet_NaN();

  for (int i : fitted) {
    const std::string_view key = kFittableCoefficients[static_cast<std::size_t>(i)];
    const vehicle_model::ParamSpec* spec = vehicle_model::find_param_spec(key);
    FittedCoefficient f;
    f.key = std::string(key);
    f.unit = std::string(spec->unit);
    f.initial = coefficient(p0, i);
    f.fitted = coef[static_cast<std::size_t>(i)];
    if (i == kReleaseDelay) {
      f.stddev = delay.identified ? delay.halfwidth : std::numeric_limits<double>::quiet_NaN();
    } else {
      const double var = cov[static_cast<std::size_t>(i * kCoef + i)];
      f.stddev = have_cov && var >= 0 ? std::sqrt(var * sigma2) : std::numeric_limits<double>::quiet_NaN();
    }
    const auto [pmin, pmax] = range_of(i);
    f.plausible_min = pmin;
    f.plausible_max = pmax;
    const double span = spec->domain_max - spec->domain_min;
    f.at_domain_bound = f.fitted - spec->domain_min <= 1e-9 * span || spec->domain_max - f.fitted <= 1e-9 * span;
    out.coefficients.push_back(std::move(f));
  }
  // Ceres' CONVERGENCE says the steps got small, not that the drive pins anything down.
  if (summary.termination_type == ceres::CONVERGENCE) {
    const bool any_known = std::any_of(out.coefficients.begin(), out.coefficients.end(),
                                       [](const FittedCoefficient& c) { return std::isfinite(c.stddev); });
    if (!(dof > 0))
      out.not_identified = std::to_string(n_residuals) + " speed residuals for " + std::to_string(fitted.size()) +
                           " coefficients and " + std::to_string(windows.size()) +
                           " starting speeds: none left to measure the spread with";
    else if (!have_cov)
      out.not_identified = "the covariance could not be computed (the drive does not separate the coefficients)";
    else if (!any_known)
      out.not_identified = "no coefficient has a finite standard deviation";
    out.converged = out.not_identified.empty();
  }
  return out;
}

}  // namespace

double speed_rms(const Drive& drive, const vehicle_model::VehicleParams& params, const PlantFitOptions& options) {
  fitted_indexes(options);  // the same option checks as a fit
  const std::vector<Window> windows = make_windows(drive, options);
  check_windows(windows, options);
  std::array<double, kCoef> coef = coefficients_of(params);
  return rms_of(solve(windows, params, coef, {}, options, false));
}

PlantFitResult fit_plant(const Drive& drive, const vehicle_model::VehicleParams& initial, const PlantFitOptions& options,
                         const vehicle_model::ParamsDocument* initial_document) {
  fitted_indexes(options);
  return fit_windows(make_windows(drive, options), initial, options, initial_document);
}

std::vector<WindowTrace> trace_windows(const Drive& drive, const vehicle_model::VehicleParams& params,
                                       const PlantFitOptions& options) {
  fitted_indexes(options);
  const std::vector<Window> windows = make_windows(drive, options);
  check_windows(windows, options);
  std::vector<WindowTrace> out;
  for (const Window& w : windows) {
    // The window's own starting speed, fitted as in a score.
    std::array<double, kCoef> coef = coefficients_of(params);
    std::vector<Window> one{w};
    ceres::Problem problem;
    double v0 = w.v_guess;
    const int n = static_cast<int>(w.samples.size());
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<WindowCost, ceres::DYNAMIC, kCoef, 1>(new WindowCost{&one[0], params}, n),
        nullptr, coef.data(), &v0);
    problem.SetParameterBlockConstant(coef.data());
    problem.SetParameterLowerBound(&v0, 0, 0.0);
    ceres::Solver::Options so;
    so.logging_type = ceres::SILENT;
    so.max_num_iterations = options.max_iterations;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);

    WindowTrace tr;
    tr.t_first_s = w.samples.front().t_s;
    tr.t_last_s = w.samples.back().t_s;
    const double delay = params.standstill_release_delay_s;
    std::vector<std::pair<double, double>> cmds;  // (t, held command), for the command in force
    held_commands(w, delay, [&](double t, double u) { cmds.emplace_back(t, u); });
    std::size_t ci = 0, pi = 0;
    double u_now = w.u_before, ss = 0;
    run_window(w, params, v0, [&](std::size_t k, const vehicle_model::DynamicsState<double>& st) {
      WindowTrace::Sample s;
      s.t_s = w.samples[k].t_s;
      s.v_meas_mps = w.samples[k].v_mps;
      s.v_sim_mps = as_reported(st.v, w.speed_floor);
      s.a_sim_mps2 = st.a;
      while (ci < cmds.size() && cmds[ci].first <= s.t_s) u_now = cmds[ci++].second;
      s.cmd_mps2 = u_now;
      s.accel_net_sim_mps2 = std::min(st.a_pt, vehicle_model::max_accel(params, st.v)) + st.a_br;
      s.braking_sim = st.a_br < -0.01;
      while (pi < w.pcm.size() && w.pcm[pi].t_s <= s.t_s) ++pi;
      if (pi > 0) {
        s.has_pcm = true;
        s.accel_net_rec_mps2 = w.pcm[pi - 1].accel_net_mps2;
        s.braking_rec = w.pcm[pi - 1].acc_braking;
      }
      const double r = s.v_sim_mps - s.v_meas_mps;
      ss += r * r;
      tr.samples.push_back(s);
    });
    tr.rms_mps = std::sqrt(ss / static_cast<double>(std::max<std::size_t>(1, tr.samples.size())));
    out.push_back(std::move(tr));
  }
  return out;
}

CrossValidation cross_validate(const Drive& drive, const vehicle_model::VehicleParams& initial, int folds,
                               const PlantFitOptions& options, const vehicle_model::ParamsDocument* initial_document,
                               void (*progress)(int, int)) {
  fitted_indexes(options);
  const std::vector<Window> windows = make_windows(drive, options);
  check_windows(windows, options);
  if (folds < 2) throw std::invalid_argument("cross-validation: at least 2 folds");
  if (windows.size() < static_cast<std::size_t>(folds)) {
    throw std::invalid_argument("cross-validation: " + std::to_string(folds) + " folds need at least as many windows; the drive has " +
                                std::to_string(windows.size()) + " (shorten --window)");
  }
  CrossValidation cv;
  cv.windows = windows.size();
  if (progress) progress(0, folds);
  const PlantFitResult whole = fit_windows(windows, initial, options, initial_document);
  cv.rms_in_sample_mps = whole.rms_fitted_mps;
  double ss = 0;
  std::size_t n = 0;
  for (int f = 0; f < folds; ++f) {
    if (progress) progress(f + 1, folds);
    std::vector<Window> train, test;
    FoldResult fr;
    for (std::size_t i = 0; i < windows.size(); ++i) {
      if (static_cast<int>(i % static_cast<std::size_t>(folds)) == f) {
        test.push_back(windows[i]);
        fr.held_out.push_back(i);
      } else {
        train.push_back(windows[i]);
      }
    }
    // Two starts, the initial params and the whole drive's fit, and the one that explains
    // the training windows better is kept: with fewer windows a fit from the estimates can
    // end in another valley (seen: a fold's training RMS three times the whole drive's),
    // and which start found the better optimum of the training data says nothing of the
    // held-out windows.
    PlantFitResult r = fit_windows(train, initial, options, initial_document);
    PlantFitResult again = fit_windows(train, whole.params, options, initial_document);
    if (again.rms_fitted_mps < r.rms_fitted_mps) {
      for (std::size_t i = 0; i < again.coefficients.size(); ++i) again.coefficients[i].initial = r.coefficients[i].initial;
      r = std::move(again);
    }
    fr.rms_train_mps = r.rms_fitted_mps;
    fr.coefficients = r.coefficients;
    std::array<double, kCoef> coef = coefficients_of(r.params);
    const Solved s = solve(test, r.params, coef, {}, options, false);
    fr.rms_held_out_mps = rms_of(s);
    ss += 2.0 * s.summary.final_cost;
    n += s.residuals;
    cv.folds.push_back(std::move(fr));
  }
  cv.rms_held_out_mps = std::sqrt(ss / static_cast<double>(n));
  return cv;
}

}  // namespace sail::calibration
