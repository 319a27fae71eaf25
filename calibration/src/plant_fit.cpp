#include "sail/calibration/plant_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include <ceres/ceres.h>

#include "sail/vehicle_model/dynamics.hpp"

namespace sail::cal {

namespace {

constexpr int kCoef = static_cast<int>(kFittableCoefficients.size());
// Commands this long before a window's start are read by its first delayed commands: the
// model's largest dead time plus brake delay (2 s + 2 s), and a margin.
constexpr double kLookbackS = 4.5;

template <typename T>
T& coefficient(vm::VehicleParamsT<T>& p, int which) {
  switch (which) {
    case 0: return p.actuator_dead_time_s;
    case 1: return p.powertrain_tau_s;
    case 2: return p.brake_tau_s;
    case 3: return p.brake_activation_delay_s;
    case 4: return p.coast_threshold_mps2;
    case 5: return p.rolling_resistance;
    default: return p.drag_area_m2;
  }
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
};

// The command in force at t (the last at or before it), or `otherwise`.
double command_at(const std::vector<CommandPoint>& cmds, double t, double otherwise) {
  auto it = std::upper_bound(cmds.begin(), cmds.end(), t, [](double x, const CommandPoint& c) { return x < c.t_s; });
  return it == cmds.begin() ? otherwise : std::prev(it)->accel_mps2;
}

std::vector<Window> make_windows(const Drive& drive, const PlantFitOptions& o) {
  std::vector<Window> out;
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
      const bool slow = std::any_of(seg.speeds.begin(), seg.speeds.end(), [&](const SpeedPoint& sp) {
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
template <typename T>
void window_residuals(const Window& w, const vm::VehicleParamsT<T>& p, const T& v_sim, T* residuals) {
  vm::DynamicsState<T> st;
  st.t = w.t_sim;
  st.v = vm::tmax(v_sim, T(0.0));
  st.history = vm::CommandHistory<T>(T(w.u_before));
  for (const CommandPoint& c : w.commands) st.history.hold(c.t_s, T(c.accel_mps2));
  const T u0(w.u_sim);
  const T& c = p.coast_threshold_mps2;
  st.a_pt = vm::tmax(u0, c);
  st.a_br = vm::tmin(vm::tmax(T(u0 - c), T(-p.max_brake_decel_mps2)), T(0.0));
  vm::DynamicsInput<T> in;
  in.command_in_history = true;
  for (std::size_t k = 0; k < w.samples.size(); ++k) {
    const double target = w.samples[k].t_s;
    while (target - st.t > 1e-12) vm::advance(st, in, p, std::min(w.max_step_s, target - st.t));
    residuals[k] = st.v - T(w.samples[k].v_mps);
  }
}

struct WindowCost {
  const Window* window;
  vm::VehicleParams base;
  template <typename T>
  bool operator()(const T* coef, const T* init, T* residuals) const {
    vm::VehicleParamsT<T> p = vm::params_cast<T>(base);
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
                  "samples %.3g s apart without slowing below %.3g m/s)",
                  o.warmup_s, o.sample_period_s, o.min_speed_mps);
    throw std::invalid_argument(buf);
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

Solved solve(const std::vector<Window>& windows, const vm::VehicleParams& base, std::array<double, kCoef>& coef,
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
  if (fitted.empty()) {
    problem.SetParameterBlockConstant(coef.data());
  } else {
    std::vector<int> constant;
    for (int i = 0; i < kCoef; ++i)
      if (std::find(fitted.begin(), fitted.end(), i) == fitted.end()) constant.push_back(i);
    if (!constant.empty()) problem.SetManifold(coef.data(), new ceres::SubsetManifold(kCoef, constant));
    for (int i : fitted) {
      const vm::ParamSpec* spec = vm::find_param_spec(kFittableCoefficients[static_cast<std::size_t>(i)]);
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

  if (covariance_wanted && !fitted.empty()) {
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

std::array<double, kCoef> coefficients_of(vm::VehicleParams p) {
  std::array<double, kCoef> c{};
  for (int i = 0; i < kCoef; ++i) c[static_cast<std::size_t>(i)] = coefficient(p, i);
  return c;
}

}  // namespace

double speed_rms(const Drive& drive, const vm::VehicleParams& params, const PlantFitOptions& options) {
  fitted_indexes(options);  // the same option checks as a fit
  const std::vector<Window> windows = make_windows(drive, options);
  check_windows(windows, options);
  std::array<double, kCoef> coef = coefficients_of(params);
  const Solved s = solve(windows, params, coef, {}, options, false);
  return std::sqrt(2.0 * s.summary.final_cost / static_cast<double>(s.residuals));
}

PlantFitResult fit_plant(const Drive& drive, const vm::VehicleParams& initial, const PlantFitOptions& options,
                         const vm::ParamsDocument* initial_document) {
  const std::vector<int> fitted = fitted_indexes(options);
  const std::vector<Window> windows = make_windows(drive, options);
  check_windows(windows, options);

  vm::VehicleParams p0 = initial;
  std::array<double, kCoef> coef = coefficients_of(initial);
  // Where to start. A delay and a slower lag can stand in for each other, so the cost has
  // more than one valley in the dead time, and their basins are not nested (seen on a
  // closed-loop drive: from a 0.10 s or 0.20 s start the fit finds the car, from 0.12 s or
  // 0.15 s a dead time of 0 with a 30% slower powertrain and every deceleration braked, at
  // twice the residual). So the dead time is first profiled: held at each point of a grid
  // over its plausible range while the smooth coefficients (lags, road load) are fitted,
  // and the best point is the start.
  std::vector<int> smooth;  // without the dead time and the two that switch paths
  for (int i : fitted)
    if (i != 0 && i != 3 && i != 4) smooth.push_back(i);
  const bool dead_time_fitted = std::find(fitted.begin(), fitted.end(), 0) != fitted.end();
  if (dead_time_fitted && options.dead_time_grid > 1) {
    const vm::ParamSpec* dead_spec = vm::find_param_spec(kFittableCoefficients[0]);
    const double lo = initial_document ? initial_document->meta_of(dead_spec->key).min : dead_spec->default_min;
    const double hi = initial_document ? initial_document->meta_of(dead_spec->key).max : dead_spec->default_max;
    // The profile only has to find the right valley: every third residual and a few
    // iterations per point will do.
    PlantFitOptions profile = options;
    profile.sample_period_s = 3 * options.sample_period_s;
    profile.max_iterations = std::min(options.max_iterations, 8);
    const std::vector<Window> sparse = make_windows(drive, profile);
    const std::vector<Window>& pw = sparse.empty() ? windows : sparse;
    double best_cost = std::numeric_limits<double>::infinity();
    std::array<double, kCoef> best = coef;
    for (int k = 0; k < options.dead_time_grid; ++k) {
      std::array<double, kCoef> start = coefficients_of(initial);
      start[0] = lo + (hi - lo) * k / (options.dead_time_grid - 1);
      const double cost = solve(pw, initial, start, smooth, profile, false).summary.final_cost;
      if (cost < best_cost) best_cost = cost, best = start;
    }
    coef = best;
  }
  // Then the coast threshold and the brake delay (they switch a command between the two
  // paths, and from a start far off pull the others into another valley) stay held while
  // the rest settle, and last everything is fitted together.
  std::vector<int> held_switches = smooth;
  if (dead_time_fitted) held_switches.push_back(0);
  std::sort(held_switches.begin(), held_switches.end());
  if (!held_switches.empty() && held_switches.size() < fitted.size()) solve(windows, initial, coef, held_switches, options, false);
  const Solved solved = solve(windows, initial, coef, fitted, options, true);
  const ceres::Solver::Summary& summary = solved.summary;
  const std::size_t n_residuals = solved.residuals;

  PlantFitResult out;
  out.windows = windows.size();
  out.residuals = n_residuals;
  {
    // The initial coefficients scored like speed_rms: each window's own start fitted.
    std::array<double, kCoef> held = coefficients_of(initial);
    const Solved s0 = solve(windows, initial, held, {}, options, false);
    out.rms_initial_mps = std::sqrt(2.0 * s0.summary.final_cost / static_cast<double>(s0.residuals));
  }
  out.rms_fitted_mps = std::sqrt(2.0 * summary.final_cost / static_cast<double>(n_residuals));
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.report = summary.BriefReport();
  out.params = initial;
  for (int i : fitted) coefficient(out.params, i) = coef[static_cast<std::size_t>(i)];
  const bool have_cov = solved.have_cov;
  const auto& cov = solved.cov;

  const double dof = static_cast<double>(n_residuals) - static_cast<double>(fitted.size() + windows.size());
  const double sigma2 = dof > 0 ? 2.0 * summary.final_cost / dof : std::numeric_limits<double>::quiet_NaN();

  for (int i : fitted) {
    const std::string_view key = kFittableCoefficients[static_cast<std::size_t>(i)];
    const vm::ParamSpec* spec = vm::find_param_spec(key);
    FittedCoefficient f;
    f.key = std::string(key);
    f.unit = std::string(spec->unit);
    f.initial = coefficient(p0, i);
    f.fitted = coef[static_cast<std::size_t>(i)];
    const double var = cov[static_cast<std::size_t>(i * kCoef + i)];
    f.stddev = have_cov && var >= 0 ? std::sqrt(var * sigma2) : std::numeric_limits<double>::quiet_NaN();
    if (initial_document) {
      f.plausible_min = initial_document->meta_of(key).min;
      f.plausible_max = initial_document->meta_of(key).max;
    } else {
      f.plausible_min = spec->default_min;
      f.plausible_max = spec->default_max;
    }
    const double span = spec->domain_max - spec->domain_min;
    f.at_domain_bound = f.fitted - spec->domain_min <= 1e-9 * span || spec->domain_max - f.fitted <= 1e-9 * span;
    out.coefficients.push_back(std::move(f));
  }
  return out;
}

}  // namespace sail::cal
