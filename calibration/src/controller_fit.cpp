#include "sail/calibration/controller_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <nlohmann/json.hpp>

#include "sail/can/log_bad_lines.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/dbc.hpp"
#include "sail/can/integrity.hpp"
#include "sail/can/log.hpp"
#include "sail/firmware/embedded.hpp"
#include "sail/firmware/lead.hpp"
#include "sail/vehicle_model/car_can.hpp"

namespace sail::calibration {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kKmhToMps = 1.0 / 3.6;

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

const can::CompiledMessage* must(const can::Codec& c, std::uint32_t id) {
  const auto* m = c.find(id, false);
  if (!m) throw std::logic_error("DBC has no message " + std::to_string(id));
  return m;
}
int must(const can::CompiledMessage* m, std::string_view signal) {
  const int i = m->index_of(signal);
  if (i < 0) throw std::logic_error("DBC has no signal " + std::string(signal));
  return i;
}
bool checksum_ok(const can::Frame& f) { return f.len > 0 && f.data[f.len - 1] == can::toyota_checksum(f); }

// The telemetry messages of dbc/sail_firmware.dbc.
struct TelemetryPlan {
  can::Codec codec{can::parse_dbc_text(dbc::sail_firmware_text(), dbc::kSailFirmwareName)};
  const can::CompiledMessage *state = must(codec, 0x6F0), *speed = must(codec, 0x6F1), *accel = must(codec, 0x6F2);
  int cbf = must(state, "CBF_ACTIVE"), allowed = must(state, "CONTROLS_ALLOWED"), why = must(state, "WHY_ENGAGE");
  int v = must(speed, "V"), v_gr = must(speed, "V_GR"), ramp = must(speed, "RAMP"), lead_speed = must(speed, "LEAD_SPEED");
  int u_nom = must(accel, "U_NOM"), u_safe = must(accel, "U_SAFE"), u_cmd = must(accel, "U_CMD"),
      gap = must(accel, "LEAD_GAP");
};
const TelemetryPlan& telemetry_plan() {
  static const TelemetryPlan p;
  return p;
}

// The car's messages the stock-ACC view reads (the project DBC).
struct CarPlan {
  std::shared_ptr<const can::Codec> codec = vehicle_model::project_codec();
  const can::CompiledMessage *acc = must(*codec, 0x343), *speed = must(*codec, 0xB4), *pcm = must(*codec, 0x1D2),
                             *brake = must(*codec, 0x226), *dsu = must(*codec, 0x365), *track0 = must(*codec, 0x180);
  int accel_cmd = must(acc, "ACCEL_CMD"), v = must(speed, "SPEED"), active = must(pcm, "CRUISE_ACTIVE"),
      gas_released = must(pcm, "GAS_RELEASED"), brake_pressed = must(brake, "BRAKE_PRESSED"),
      lead = must(dsu, "LEAD_DISTANCE");
  int long_dist = must(track0, "LONG_DIST"), lat_dist = must(track0, "LAT_DIST"), rel_speed = must(track0, "REL_SPEED"),
      valid = must(track0, "VALID");
  std::array<const can::CompiledMessage*, 16> tracks{};
  CarPlan() {
    for (std::uint32_t i = 0; i < 16; ++i) {
      tracks[i] = must(*codec, 0x180 + i);
      // Every track message has the layout of TRACK_A_0.
      if (tracks[i]->index_of("LONG_DIST") != long_dist || tracks[i]->index_of("REL_SPEED") != rel_speed ||
          tracks[i]->index_of("LAT_DIST") != lat_dist || tracks[i]->index_of("VALID") != valid)
        throw std::logic_error("project DBC: TRACK_A_" + std::to_string(i) + " differs from TRACK_A_0");
    }
  }
  static bool summed(const can::CompiledMessage* m) { return m->index_of("CHECKSUM") >= 0; }
};
const CarPlan& car_plan() {
  static const CarPlan p;
  return p;
}

double rms(double sum_sq, std::size_t n) { return n ? std::sqrt(sum_sq / static_cast<double>(n)) : kNaN; }

FittedGain not_identified(std::string key, std::string unit, std::string why, std::size_t samples = 0) {
  FittedGain g;
  g.key = std::move(key);
  g.unit = std::move(unit);
  g.samples = samples;
  g.why_not = std::move(why);
  return g;
}
FittedGain identified(std::string key, std::string unit, double value, double sd, std::size_t samples) {
  FittedGain g;
  g.key = std::move(key);
  g.unit = std::move(unit);
  g.identified = true;
  g.value = value;
  g.stddev = sd;
  g.samples = samples;
  return g;
}

const FittedGain& find_gain(const std::vector<FittedGain>& gains, const std::string& key) {
  for (const auto& g : gains)
    if (g.key == key) return g;
  throw std::out_of_range("no gain " + key);
}

double stddev_of(const std::vector<double>& x) {
  if (x.size() < 2) return 0;
  double m = 0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

// ---- the firmware's command: min(u_nom, u_safe)

struct CommandCost {
  const FirmwareSample* s;
  bool with_cbf;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    const T u_nom = p[0] * T(s->ramp_mps - s->v_mps);
    T u = u_nom;
    if (with_cbf && std::isfinite(s->lead_gap_m)) {
      const T& k = p[1];
      const T& t_min = p[2];
      const T& s_min = p[3];
      const T u_safe = (k / t_min) * (T(s->lead_gap_m) - (t_min * T(s->v_mps) + s_min)) +
                       T(s->lead_speed_mps - s->v_mps) / t_min;
      if (u_safe < u_nom) u = u_safe;
    }
    r[0] = T(s->u_cmd_mps2) - u;
    return true;
  }
};

double u_safe_of(const FirmwareSample& s, double k, double t_min, double s_min) {
  if (!std::isfinite(s.lead_gap_m)) return INFINITY;
  return (k / t_min) * (s.lead_gap_m - (t_min * s.v_mps + s_min)) + (s.lead_speed_mps - s.v_mps) / t_min;
}

// Pooled slope of RAMP over time across stretches (one intercept each).
struct RampFit {
  double rate = kNaN, sd = kNaN, sum_sq = 0;
  std::size_t samples = 0, stretches = 0;
};

RampFit fit_ramp(const std::vector<FirmwareSample>& xs, int sign, double margin) {
  // Stretches: consecutive samples (<= 0.15 s apart), controls allowed, the same V_GR,
  // RAMP at least `margin` short of it on the `sign` side.
  std::vector<std::vector<const FirmwareSample*>> stretches;
  std::vector<const FirmwareSample*> cur;
  auto flush = [&] {
    if (cur.size() >= 3) stretches.push_back(cur);
    cur.clear();
  };
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const FirmwareSample& s = xs[i];
    const bool limited = s.controls_allowed && sign * (s.v_gr_mps - s.ramp_mps) >= margin;
    if (!limited) {
      flush();
      continue;
    }
    if (!cur.empty() && (s.t_s - cur.back()->t_s > 0.15 || std::fabs(s.v_gr_mps - cur.back()->v_gr_mps) > 0.005))
      flush();
    cur.push_back(&s);
  }
  flush();
  RampFit out;
  double sxx = 0, sxy = 0;
  for (const auto& st : stretches) {
    double tm = 0, rm = 0;
    for (const auto* s : st) tm += s->t_s, rm += s->ramp_mps;
    tm /= static_cast<double>(st.size());
    rm /= static_cast<double>(st.size());
    for (const auto* s : st) sxx += (s->t_s - tm) * (s->t_s - tm), sxy += (s->t_s - tm) * (s->ramp_mps - rm);
    out.samples += st.size();
  }
  out.stretches = stretches.size();
  if (out.samples == 0 || sxx <= 0) return out;
  const double slope = sxy / sxx;
  for (const auto& st : stretches) {
    double tm = 0, rm = 0;
    for (const auto* s : st) tm += s->t_s, rm += s->ramp_mps;
    tm /= static_cast<double>(st.size());
    rm /= static_cast<double>(st.size());
    for (const auto* s : st) {
      const double e = s->ramp_mps - (rm + slope * (s->t_s - tm));
      out.sum_sq += e * e;
    }
  }
  const double dof = static_cast<double>(out.samples) - static_cast<double>(out.stretches) - 1.0;
  out.rate = sign * slope;
  out.sd = dof > 0 ? std::sqrt(out.sum_sq / dof / sxx) : kNaN;
  return out;
}

}  // namespace

const FittedGain& FirmwareFitResult::gain(const std::string& key) const { return find_gain(gains, key); }
const FittedGain& AccFitResult::gain(const std::string& key) const { return find_gain(gains, key); }

// ---------------------------------------------------------------------------------------

FirmwareLogBuilder::FirmwareLogBuilder() { (void)telemetry_plan(); }

void FirmwareLogBuilder::add(const can::Frame& f) {
  if (!started_) started_ = true, t0_ns_ = f.t_ns;
  if (f.extended || f.error || f.rtr || f.id < 0x6F0 || f.id > 0x6F2) return;
  const TelemetryPlan& p = telemetry_plan();
  const can::CompiledMessage* m = f.id == 0x6F0 ? p.state : f.id == 0x6F1 ? p.speed : p.accel;
  ++telemetry_frames;
  if (!checksum_ok(f)) {
    ++bad_checksum;
    return;
  }
  std::array<double, 64> v{};
  if (m->plans.size() > v.size()) return;
  if (p.codec.decode(*m, f, v.data()) != can::DecodeStatus::ok) {
    ++bad_length;
    return;
  }
  if (m == p.state) {
    cur_.cbf_active = v[static_cast<std::size_t>(p.cbf)] != 0;
    cur_.controls_allowed = v[static_cast<std::size_t>(p.allowed)] != 0;
    cur_.engaged = v[static_cast<std::size_t>(p.why)] == 0;  // "active"
    have_state_ = true;
  } else if (m == p.speed) {
    cur_.v_mps = v[static_cast<std::size_t>(p.v)];
    cur_.v_gr_mps = v[static_cast<std::size_t>(p.v_gr)];
    cur_.ramp_mps = v[static_cast<std::size_t>(p.ramp)];
    const double ls = v[static_cast<std::size_t>(p.lead_speed)];
    cur_.lead_speed_mps = ls >= 163.825 ? kNaN : ls;  // raw 16383: none
    have_speed_ = true;
  } else {
    if (have_state_ && have_speed_) {
      cur_.u_nom_mps2 = v[static_cast<std::size_t>(p.u_nom)];
      const double us = v[static_cast<std::size_t>(p.u_safe)];
      cur_.u_safe_mps2 = us >= 32.7665 ? INFINITY : us;  // raw 32767: none
      cur_.u_cmd_mps2 = v[static_cast<std::size_t>(p.u_cmd)];
      const double gap = v[static_cast<std::size_t>(p.gap)];
      cur_.lead_gap_m = gap >= 255.8 ? kNaN : gap;  // raw 2047: none
      if (!std::isfinite(cur_.lead_gap_m) || !std::isfinite(cur_.lead_speed_mps))
        cur_.lead_gap_m = cur_.lead_speed_mps = kNaN;
      cur_.t_s = static_cast<double>(f.t_ns - t0_ns_) * 1e-9;
      samples_.push_back(cur_);
    }
    have_state_ = have_speed_ = false;
  }
}

FirmwareFitResult fit_firmware(const std::vector<FirmwareSample>& samples, const FirmwareFitOptions& o) {
  FirmwareFitResult out;
  out.samples = samples.size();
  if (samples.empty())
    throw std::invalid_argument(
        "no firmware telemetry (SAIL_FW_STATE/SPEED/ACCEL, 0x6F0-0x6F2) in the log: record the bench with "
        "telemetry.can on, or use --model stock-acc");
  std::vector<const FirmwareSample*> engaged, command;
  for (const auto& s : samples) {
    if (!(s.engaged && s.controls_allowed)) continue;
    engaged.push_back(&s);
    if (std::fabs(s.u_cmd_mps2 - std::min(s.u_nom_mps2, s.u_safe_mps2)) <= o.unlimited_tolerance_mps2)
      command.push_back(&s);
  }
  out.engaged = engaged.size();
  out.command_samples = command.size();
  if (engaged.empty())
    throw std::invalid_argument("no telemetry sample with the controls allowed and the chain's own command (WHY_ENGAGE "
                                "active) among " + std::to_string(samples.size()) + ": the controller never drove");
  std::size_t nominal_flagged = 0, cbf_flagged = 0;
  double sxx = 0, sxy = 0;
  std::vector<double> errors;
  for (const auto* s : command) {
    if (s->cbf_active) {
      ++cbf_flagged;
      continue;
    }
    ++nominal_flagged;
    const double x = s->ramp_mps - s->v_mps;
    sxx += x * x, sxy += x * s->u_cmd_mps2;
    errors.push_back(x);
  }
  if (nominal_flagged < o.min_samples)
    throw std::invalid_argument("only " + std::to_string(nominal_flagged) + " samples on the nominal branch that the " +
                                "limits left alone (needs " + std::to_string(o.min_samples) + "): too short to fit k_p");
  const double err_sd = stddev_of(errors);
  if (err_sd < 0.05)
    throw std::invalid_argument("no excitation: ramp - v varied by only " + fmt("%.3g", err_sd) +
                                " m/s (sd) on the nominal branch (constant speed on a constant setpoint): k_p is not "
                                "identified; the log needs setpoint changes");

  // Starting values: k_p by least squares through the origin on the nominal samples; the
  // CBF's by linear least squares on its samples, u = a s + b v + c v_l + d with
  // a = k/t_min, c = 1/t_min, d = -k s_min/t_min.
  std::array<double, 4> p{sxy / sxx, 0.1, 2.0, 15.0};
  std::size_t with_lead = 0;
  for (const auto* s : command) with_lead += std::isfinite(s->lead_gap_m) ? 1 : 0;
  const bool cbf_fit = cbf_flagged >= o.min_samples;
  if (cbf_fit) {
    Eigen::MatrixXd X(static_cast<Eigen::Index>(cbf_flagged), 4);
    Eigen::VectorXd y(static_cast<Eigen::Index>(cbf_flagged));
    Eigen::Index r = 0;
    for (const auto* s : command) {
      if (!s->cbf_active) continue;
      X.row(r) << s->lead_gap_m, s->v_mps, s->lead_speed_mps, 1.0;
      y(r++) = s->u_cmd_mps2;
    }
    const Eigen::VectorXd th = X.colPivHouseholderQr().solve(y);
    if (th(2) > 0 && th(0) > 0) {
      p[2] = 1.0 / th(2);
      p[1] = th(0) * p[2];
      p[3] = -th(3) / th(0);
    }
  }

  ceres::Problem problem;
  for (const auto* s : command) {
    if (!cbf_fit && s->cbf_active) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CommandCost, 1, 4>(new CommandCost{s, cbf_fit}), nullptr,
                             p.data());
  }
  if (!cbf_fit) {
    problem.SetManifold(p.data(), new ceres::SubsetManifold(4, {1, 2, 3}));
  } else {
    problem.SetParameterLowerBound(p.data(), 1, 1e-6);
    problem.SetParameterLowerBound(p.data(), 2, 0.05);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);

  std::array<double, 16> cov{};
  bool have_cov = false;
  {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    ceres::Covariance covariance(co);
    const std::vector<std::pair<const double*, const double*>> blocks{{p.data(), p.data()}};
    if (covariance.Compute(blocks, &problem)) have_cov = covariance.GetCovarianceBlock(p.data(), p.data(), cov.data());
  }
  // Residuals per branch at the fitted gains.
  double ss_nom = 0, ss_cbf = 0;
  for (const auto* s : command) {
    if (!cbf_fit && s->cbf_active) continue;
    const double un = p[0] * (s->ramp_mps - s->v_mps);
    const double us = cbf_fit ? u_safe_of(*s, p[1], p[2], p[3]) : INFINITY;
    const bool on_cbf = us < un;
    const double e = s->u_cmd_mps2 - std::min(un, us);
    if (on_cbf) ++out.cbf_samples, ss_cbf += e * e;
    else ++out.nominal_samples, ss_nom += e * e;
    if (on_cbf != s->cbf_active) ++out.branch_disagreements;
  }
  out.rms_nominal_mps2 = rms(ss_nom, out.nominal_samples);
  out.rms_cbf_mps2 = rms(ss_cbf, out.cbf_samples);
  const std::size_t n = out.nominal_samples + out.cbf_samples;
  const std::size_t k_free = cbf_fit ? 4 : 1;
  const double sigma2 = n > k_free ? 2.0 * summary.final_cost / static_cast<double>(n - k_free) : kNaN;
  auto sd = [&](int i) {
    const double var = cov[static_cast<std::size_t>(i * 4 + i)];
    return have_cov && var >= 0 ? std::sqrt(var * sigma2) : kNaN;
  };

  // Ceres' CONVERGENCE says the steps got small, not that the log pins the gains down.
  if (summary.termination_type == ceres::CONVERGENCE) {
    if (n <= k_free)
      out.not_identified = std::to_string(n) + " command samples for " + std::to_string(k_free) +
                           " gains: none left to measure the spread with";
    else if (!have_cov)
      out.not_identified = "the covariance could not be computed (the samples do not separate the gains)";
    else if (!std::isfinite(sd(0)))
      out.not_identified = "k_p has no finite standard deviation";
    out.converged = out.not_identified.empty();
  }
  out.gains.push_back(identified("nominal.k_p_per_s", "1/s", p[0], sd(0), out.nominal_samples));
  const char* keys[3] = {"cbf.k_cbf", "cbf.t_min_s", "cbf.s_min_m"};
  const char* units[3] = {"1/s", "s", "m"};
  for (int i = 1; i <= 3; ++i) {
    const std::string key = keys[i - 1], unit = units[i - 1];
    if (!cbf_fit) {
      std::string why = with_lead == 0 ? "no lead in the log: the CBF never constrained the command"
                                       : "the CBF was the active branch in " + std::to_string(cbf_flagged) +
                                             " samples (needs " + std::to_string(o.min_samples) +
                                             "): no lead close enough to constrain the command";
      out.gains.push_back(not_identified(key, unit, why, cbf_flagged));
      continue;
    }
    const double s = sd(i);
    if (!std::isfinite(s) || s > 0.5 * std::fabs(p[static_cast<std::size_t>(i)]) + 1e-3)
      out.gains.push_back(not_identified(key, unit,
                                         "the " + std::to_string(out.cbf_samples) +
                                             " CBF samples do not separate k, t_min and s_min (fitted " +
                                             fmt("%.4g", p[static_cast<std::size_t>(i)]) + " +- " + fmt("%.2g", s) +
                                             "): the log needs the lead's gap and speed to vary while it constrains",
                                         out.cbf_samples));
    else out.gains.push_back(identified(key, unit, p[static_cast<std::size_t>(i)], s, out.cbf_samples));
  }

  // Ramp rates.
  double ramp_ss = 0;
  std::size_t ramp_n = 0;
  for (int sign : {+1, -1}) {
    const RampFit rf = fit_ramp(samples, sign, o.ramp_margin_mps);
    const std::string key = sign > 0 ? "ramp.up_rate_mps2" : "ramp.down_rate_mps2";
    ramp_ss += rf.sum_sq, ramp_n += rf.samples;
    if (rf.samples < o.min_samples || !std::isfinite(rf.rate) || !(rf.rate > 0))
      out.gains.push_back(not_identified(
          key, "m/s per s",
          std::string("the setpoint ") + (sign > 0 ? "rose" : "fell") + " rate-limited in only " +
              std::to_string(rf.samples) + " samples (needs " + std::to_string(o.min_samples) + "): the log needs " +
              (sign > 0 ? "a raised" : "a lowered") + " setpoint",
          rf.samples));
    else out.gains.push_back(identified(key, "m/s per s", rf.rate, rf.sd, rf.samples));
  }
  out.rms_ramp_mps = rms(ramp_ss, ramp_n);

  // Accel limits: U_CMD held flat while min(U_NOM, U_SAFE) lies beyond it.
  double lowest = INFINITY, highest = -INFINITY;
  for (const auto* s : engaged) lowest = std::min(lowest, s->u_cmd_mps2), highest = std::max(highest, s->u_cmd_mps2);
  for (int sign : {-1, +1}) {
    std::vector<double> held;
    for (std::size_t i = 1; i < samples.size(); ++i) {
      const FirmwareSample& s = samples[i];
      const FirmwareSample& b = samples[i - 1];
      if (!(s.engaged && s.controls_allowed && b.engaged && b.controls_allowed) || s.t_s - b.t_s > 0.15) continue;
      const double want = std::min(s.u_nom_mps2, s.u_safe_mps2);
      if (sign * (want - s.u_cmd_mps2) > o.unlimited_tolerance_mps2 && std::fabs(s.u_cmd_mps2 - b.u_cmd_mps2) <= 0.0015)
        held.push_back(s.u_cmd_mps2);
    }
    const std::string key = sign > 0 ? "limits.u_max_mps2" : "limits.u_min_mps2";
    if (held.size() < o.min_samples) {
      out.gains.push_back(not_identified(
          key, "m/s^2",
          std::string("the command was held at its ") + (sign > 0 ? "upper" : "lower") + " limit in " +
              std::to_string(held.size()) + " samples (needs " + std::to_string(o.min_samples) +
              "): it never saturated (commands sent " + fmt("%.3f", lowest) + ".." + fmt("%.3f", highest) + " m/s^2)",
          held.size()));
      continue;
    }
    // A jerk-limited command that turns can also read flat for one sample: the plateau is
    // the values within 0.01 m/s^2 of the median.
    std::vector<double> sorted = held;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double median = sorted[sorted.size() / 2];
    std::vector<double> plateau;
    for (double x : held)
      if (std::fabs(x - median) <= 0.01) plateau.push_back(x);
    double m = 0;
    for (double x : plateau) m += x;
    m /= static_cast<double>(plateau.size());
    // The signal's resolution (0.001 m/s^2) bounds what a flat command can say.
    const double s =
        std::max(stddev_of(plateau), 0.001 / std::sqrt(12.0)) / std::sqrt(static_cast<double>(plateau.size()));
    out.gains.push_back(identified(key, "m/s^2", m, s, plateau.size()));
  }
  return out;
}

std::string firmware_config_json(const FirmwareFitResult& r) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& g : r.gains) {
    if (!g.identified) continue;
    const auto dot = g.key.find('.');
    j[g.key.substr(0, dot)][g.key.substr(dot + 1)] = g.value;
  }
  return j.dump(2) + "\n";
}

// ---------------------------------------------------------------------------------------

AccLogBuilder::AccLogBuilder(AccLogOptions options) : o_(options) { (void)car_plan(); }

void AccLogBuilder::add(const can::Frame& f) {
  if (!started_) started_ = true, t0_ns_ = f.t_ns;
  if (f.extended || f.error || f.rtr) return;
  const CarPlan& p = car_plan();
  const can::CompiledMessage* m = nullptr;
  int track = -1;
  if (f.id == 0x343) m = p.acc;
  else if (f.id == 0xB4) m = p.speed;
  else if (f.id == 0x1D2) m = p.pcm;
  else if (f.id == 0x226) m = p.brake;
  else if (f.id == 0x365) m = p.dsu;
  else if (f.id >= 0x180 && f.id <= 0x18F) track = static_cast<int>(f.id - 0x180), m = p.tracks[static_cast<std::size_t>(track)];
  if (!m) return;
  if (CarPlan::summed(m) && !checksum_ok(f)) {
    ++bad_checksum;
    return;
  }
  std::array<double, 64> v{};
  if (m->plans.size() > v.size()) return;
  if (p.codec->decode(*m, f, v.data()) != can::DecodeStatus::ok) {
    ++bad_length;
    return;
  }
  const double t = static_cast<double>(f.t_ns - t0_ns_) * 1e-9;
  auto at = [&](int i) { return v[static_cast<std::size_t>(i)]; };
  if (m == p.speed) {
    ++speed_frames;
    speed_ = {t, at(p.v) * kKmhToMps};
  } else if (m == p.pcm) {
    active_ = at(p.active) != 0;
    gas_released_ = at(p.gas_released) != 0;
  } else if (m == p.brake) {
    brake_pressed_ = at(p.brake_pressed) != 0;
  } else if (m == p.dsu) {
    ++dsu_frames;
    lead_ = {t, at(p.lead)};
  } else if (track >= 0) {
    ++track_frames;
    tracks_[static_cast<std::size_t>(track)] = Track{t, at(p.long_dist), at(p.lat_dist), at(p.rel_speed), at(p.valid) != 0};
  } else {  // ACC_CONTROL: one sample, every input held at its latest value
    ++acc_frames;
    if (!(active_ && gas_released_ && !brake_pressed_)) {
      ++skips.not_engaged;
      return;
    }
    if (!speed_ || t - speed_->first > o_.max_speed_age_s) {
      ++skips.no_speed;
      return;
    }
    if (!lead_ || t - lead_->first > o_.max_lead_age_s || lead_->second >= o_.no_lead_distance_m) {
      ++skips.no_lead;
      return;
    }
    // The association the firmware makes (firmware::LeadSelector, can_to_ros'), on held tracks.
    firmware::LeadConfig lc;
    lc.no_lead_distance_m = o_.no_lead_distance_m;
    lc.match_tolerance_m = o_.match_tolerance_m;
    lc.max_lateral_m = o_.max_lateral_m;
    lc.track_stale_s = o_.max_track_age_s;
    std::array<firmware::RadarTrack, firmware::kRadarTracks> held{};
    for (std::size_t i = 0; i < held.size(); ++i) {
      const Track& tr = tracks_[i];
      held[i] = firmware::RadarTrack{tr.long_m, tr.lat_m, tr.rel_mps, tr.valid, t - tr.t};
    }
    const firmware::LeadOutputs lead = firmware::LeadSelector(lc).step(firmware::LeadInputs{lead_->second, &held, speed_->second});
    if (lead.track < 0 || !lead.lead) {
      ++skips.no_track;
      return;
    }
    samples_.push_back(AccSample{t, at(p.accel_cmd), speed_->second, lead.lead->spacing_m, lead.lead->lead_speed_mps});
  }
}

AccFitResult fit_stock_acc(const std::vector<AccSample>& samples, const AccFitOptions& o) {
  AccFitResult out;
  out.samples = samples.size();
  if (samples.size() < o.min_samples)
    throw std::invalid_argument("only " + std::to_string(samples.size()) +
                                " ACC_CONTROL samples with a lead and its radar track (needs " +
                                std::to_string(o.min_samples) + "): too short to fit the car following");
  std::vector<double> gap, v, dv, a;
  for (const auto& s : samples)
    gap.push_back(s.gap_m), v.push_back(s.v_mps), dv.push_back(s.lead_speed_mps - s.v_mps), a.push_back(s.accel_cmd_mps2);
  auto need = [](double sd, double min, const char* what, const char* gains) {
    if (sd < min)
      throw std::invalid_argument(std::string("no excitation: ") + what + " varied by only " + fmt("%.3g", sd) +
                                  " (sd): " + gains + " not identified");
  };
  need(stddev_of(gap), 1.0, "the lead gap (m)", "k1 and min_gap_m are");
  need(stddev_of(v), 0.5, "the speed (m/s)", "tau_s is");
  need(stddev_of(dv), 0.1, "the relative speed (m/s)", "k2 is");

  // a = th0 s + th1 v + th2 (v_l - v) + th3: th0 = k1, th1 = -k1 tau, th2 = k2, th3 = -k1 min_gap.
  const auto n = static_cast<Eigen::Index>(samples.size());
  Eigen::MatrixXd X(n, 4);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    X.row(i) << gap[k], v[k], dv[k], 1.0;
    y(i) = a[k];
  }
  const Eigen::MatrixXd xtx = X.transpose() * X;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(xtx);
  const Eigen::VectorXd th = ldlt.solve(X.transpose() * y);
  const Eigen::VectorXd e = y - X * th;
  const double ssr = e.squaredNorm();
  const double mean = y.mean();
  const double sst = (y.array() - mean).square().sum();
  out.rms_mps2 = std::sqrt(ssr / static_cast<double>(n));
  out.r2 = sst > 0 ? 1.0 - ssr / sst : kNaN;
  out.accel_sd_mps2 = std::sqrt(sst / static_cast<double>(n - 1));
  const double sigma2 = ssr / static_cast<double>(n - 4);
  const Eigen::MatrixXd cov_th = sigma2 * ldlt.solve(Eigen::MatrixXd::Identity(4, 4));
  const double k1 = th(0), k2 = th(2);
  if (!(k1 > 0))
    throw std::invalid_argument("the fit gives k1 = " + fmt("%.4g", k1) +
                                " <= 0 (no spacing feedback): the drive does not show car following by this model");
  const double tau = -th(1) / k1, min_gap = -th(3) / k1;
  // The delta method: J = d(k1, k2, tau, min_gap) / d(th).
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(4, 4);
  J(0, 0) = 1;
  J(1, 2) = 1;
  J(2, 0) = th(1) / (k1 * k1), J(2, 1) = -1 / k1;
  J(3, 0) = th(3) / (k1 * k1), J(3, 3) = -1 / k1;
  const Eigen::MatrixXd cov = J * cov_th * J.transpose();
  auto sd = [&](int i) { return std::sqrt(std::max(0.0, cov(i, i))); };
  out.gains.push_back(identified("k1", "1/s^2", k1, sd(0), samples.size()));
  out.gains.push_back(identified("k2", "1/s", k2, sd(1), samples.size()));
  out.gains.push_back(identified("tau_s", "s", tau, sd(2), samples.size()));
  out.gains.push_back(identified("min_gap_m", "m", min_gap, sd(3), samples.size()));
  return out;
}

std::string acc_gains_json(const AccFitResult& r, const std::string& source, const AccSkips& skips) {
  nlohmann::ordered_json j;
  j["format"] = "sail.acc_gains/1";
  j["model"] = "gunter_linear";
  j["form"] = "a = k1 (s - min_gap - tau v) + k2 (v_l - v)";
  nlohmann::ordered_json gains, sds;
  for (const auto& g : r.gains) {
    gains[g.key] = g.value;
    sds[g.key] = g.stddev;
  }
  j["gains"] = gains;
  j["stddev"] = sds;
  j["fit"] = {{"samples", r.samples},
              {"rms_mps2", r.rms_mps2},
              {"r2", r.r2},
              {"accel_sd_mps2", r.accel_sd_mps2},
              {"skipped",
               {{"not_engaged", skips.not_engaged},
                {"no_speed", skips.no_speed},
                {"no_lead", skips.no_lead},
                {"no_track", skips.no_track}}}};
  j["source"] = source;
  return j.dump(2) + "\n";
}

// ---------------------------------------------------------------------------------------

ControllerLog read_controller_log(const std::string& path, const AccLogOptions& options,
                                  const std::function<void(const std::string&)>& warn) {
  can::BadLines bad;
  auto reader = can::open_log_reader(path, can::naming_bad_lines(bad, warn));
  FirmwareLogBuilder fw;
  AccLogBuilder acc(options);
  ControllerLog log;
  std::int64_t last = std::numeric_limits<std::int64_t>::min();
  while (auto f = reader->next()) {
    if (f->t_ns < last)
      throw std::runtime_error(path + ": frame " + std::to_string(log.frames) + " goes back in time");
    last = f->t_ns;
    ++log.frames;
    fw.add(*f);
    acc.add(*f);
  }
  if (bad.count > 0) throw std::runtime_error(can::bad_lines_text(path, bad));
  log.firmware = fw.take();
  log.acc = acc.take();
  log.acc_skips = acc.skips;
  log.telemetry_frames = fw.telemetry_frames;
  log.acc_frames = acc.acc_frames;
  log.speed_frames = acc.speed_frames;
  log.dsu_frames = acc.dsu_frames;
  log.track_frames = acc.track_frames;
  log.bad_checksum = fw.bad_checksum + acc.bad_checksum;
  log.bad_length = fw.bad_length + acc.bad_length;
  return log;
}

ControllerModel detect_model(const ControllerLog& log) {
  if (log.telemetry_frames > 0) return ControllerModel::firmware;
  if (log.acc_frames > 0 && log.dsu_frames > 0) return ControllerModel::stock_acc;
  std::string missing;
  if (log.acc_frames == 0) missing = "no ACC_CONTROL (0x343)";
  if (log.dsu_frames == 0) missing += std::string(missing.empty() ? "" : ", ") + "no DSU_CRUISE (0x365)";
  throw std::invalid_argument("the log has no firmware telemetry (0x6F0-0x6F2) and " + missing +
                              " frame with a good checksum: neither controller can be fitted");
}

}  // namespace sail::calibration
