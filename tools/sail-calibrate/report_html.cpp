#include "report_html.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace {

using sail::calibration::WindowTrace;

std::string fmt(double x, const char* f = "%.4g") {
  if (!std::isfinite(x)) return "-";
  char b[48];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

struct Series {
  std::string name, colour;
  std::vector<double> y;
  bool dashed = false;
};

// One chart: series over the same times, y range from the data padded 5%, ticks at round steps.
std::string chart(const std::vector<double>& t, const std::vector<Series>& series, const std::string& y_label) {
  const double W = 560, H = 200, L = 52, R = 8, T = 10, B = 28;
  double y0 = 1e300, y1 = -1e300;
  for (const auto& s : series)
    for (double v : s.y) y0 = std::min(y0, v), y1 = std::max(y1, v);
  if (!(y1 > y0)) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad, y1 += pad;
  const double x0 = t.front(), x1 = t.back() > t.front() ? t.back() : t.front() + 1;
  auto X = [&](double x) { return L + (x - x0) / (x1 - x0) * (W - L - R); };
  auto Y = [&](double y) { return T + (y1 - y) / (y1 - y0) * (H - T - B); };
  auto step_of = [](double span) {
    const double raw = span / 5, mag = std::pow(10, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 5.0, 10.0})
      if (m * mag >= raw) return m * mag;
    return 10 * mag;
  };
  std::string o = "<svg xmlns='http://www.w3.org/2000/svg' width='" + fmt(W, "%.0f") + "' height='" + fmt(H, "%.0f") +
                  "' font-family='sans-serif' font-size='10'>";
  o += "<rect x='" + fmt(L, "%.0f") + "' y='" + fmt(T, "%.0f") + "' width='" + fmt(W - L - R, "%.0f") + "' height='" +
       fmt(H - T - B, "%.0f") + "' fill='none' stroke='#999'/>";
  const double ys = step_of(y1 - y0);
  for (double y = std::ceil(y0 / ys) * ys; y <= y1; y += ys)
    o += "<line x1='" + fmt(L) + "' x2='" + fmt(W - R) + "' y1='" + fmt(Y(y)) + "' y2='" + fmt(Y(y)) +
         "' stroke='#eee'/><text x='" + fmt(L - 4) + "' y='" + fmt(Y(y) + 3) + "' text-anchor='end'>" +
         fmt(std::fabs(y) < 1e-9 ? 0.0 : y, "%g") + "</text>";
  const double xs = step_of(x1 - x0);
  for (double x = std::ceil(x0 / xs) * xs; x <= x1; x += xs)
    o += "<text x='" + fmt(X(x)) + "' y='" + fmt(H - B + 12) + "' text-anchor='middle'>" + fmt(x, "%g") + "</text>";
  o += "<text x='" + fmt((L + W) / 2) + "' y='" + fmt(H - 3) + "' text-anchor='middle'>time, s</text>";
  o += "<text x='10' y='" + fmt(T + (H - T - B) / 2) + "' transform='rotate(-90 10 " + fmt(T + (H - T - B) / 2) +
       ")' text-anchor='middle'>" + esc(y_label) + "</text>";
  double lx = L + 8;
  for (const auto& s : series) {
    std::string pts;
    for (std::size_t i = 0; i < t.size() && i < s.y.size(); ++i) pts += fmt(X(t[i]), "%.1f") + "," + fmt(Y(s.y[i]), "%.1f") + " ";
    o += "<polyline fill='none' stroke='" + s.colour + "' stroke-width='1.3'" +
         (s.dashed ? std::string(" stroke-dasharray='4 3'") : std::string()) + " points='" + pts + "'/>";
    o += "<text x='" + fmt(lx) + "' y='" + fmt(T + 12) + "' fill='" + s.colour + "'>" + esc(s.name) + "</text>";
    lx += 7.0 * static_cast<double>(s.name.size()) + 16;
  }
  return o + "</svg>";
}

// The measured acceleration: the reported speed's slope over +-0.5 s (SPEED is a 0.01 km/h
// staircase at about 10 Hz on a logged drive; a shorter span is mostly quantisation).
std::vector<double> measured_accel(const WindowTrace& w) {
  std::vector<double> a(w.samples.size(), 0.0);
  std::size_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < w.samples.size(); ++i) {
    const double t = w.samples[i].t_s;
    while (lo < i && w.samples[lo].t_s < t - 0.5) ++lo;
    while (hi + 1 < w.samples.size() && w.samples[hi + 1].t_s <= t + 0.5) ++hi;
    if (hi < i) hi = i;
    const double dt = w.samples[hi].t_s - w.samples[lo].t_s;
    a[i] = dt > 0 ? (w.samples[hi].v_meas_mps - w.samples[lo].v_meas_mps) / dt : 0.0;
  }
  return a;
}

}  // namespace

void write_calibration_report(const std::string& path, const std::string& log, const sail::vehicle_model::ParamsDocument& doc,
                              const sail::calibration::PlantFitResult* fit, const std::vector<WindowTrace>& traces) {
  std::string h = "<!doctype html><html><head><meta charset='utf-8'><title>sail-calibrate: " + esc(log) +
                  "</title><style>body{font-family:sans-serif;max-width:1180px;margin:1em auto;color:#222}"
                  "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:2px 6px;"
                  "text-align:left;vertical-align:top}.win{display:flex;flex-wrap:wrap;gap:8px}"
                  "h3{margin:1.2em 0 0.2em}</style></head><body>";
  h += "<h1>Plant fit: " + esc(log) + "</h1>";
  double ss = 0;
  std::size_t n = 0;
  for (const auto& w : traces)
    for (const auto& s : w.samples) ss += (s.v_sim_mps - s.v_meas_mps) * (s.v_sim_mps - s.v_meas_mps), ++n;
  h += "<p>" + std::to_string(traces.size()) + " windows, " + std::to_string(n) +
       " speed samples; speed residual RMS " + fmt(n ? std::sqrt(ss / static_cast<double>(n)) : 0.0, "%.4f") +
       " m/s (each window from its own fitted starting speed";
  if (fit)
    h += "; the fit: " + fmt(fit->rms_initial_mps, "%.4f") + " m/s with the initial coefficients, " +
         fmt(fit->rms_fitted_mps, "%.4f") + " m/s fitted, " +
         (fit->converged                  ? std::string("converged")
          : !fit->not_identified.empty() ? "converged but not identified: " + esc(fit->not_identified)
                                          : std::string("NOT converged"));
  h += ").</p>";
  h += "<h2>Coefficients</h2><table><tr><th>coefficient</th><th>value</th><th>&plusmn;1 sd</th><th>plausible</th>"
       "<th>unit</th><th>source</th></tr>";
  for (const auto& spec : sail::vehicle_model::param_specs()) {
    const sail::vehicle_model::ParamMeta& m = doc.meta_of(spec.key);
    double value = fit ? fit->params.*(spec.member) : doc.values.*(spec.member);
    std::string sd = "", src = m.source;
    if (fit)
      for (const auto& c : fit->coefficients)
        if (c.key == spec.key) sd = fmt(c.stddev, "%.2g"), src = "fitted here from " + fmt(c.initial);
    h += "<tr><td>" + std::string(spec.key) + "</td><td>" + fmt(value, "%.6g") + "</td><td>" + sd + "</td><td>" +
         fmt(m.min) + ".." + fmt(m.max) + "</td><td>" + std::string(spec.unit) + "</td><td>" + esc(src) + "</td></tr>";
  }
  h += "</table><h2>Windows</h2>";
  for (std::size_t k = 0; k < traces.size(); ++k) {
    const WindowTrace& w = traces[k];
    if (w.samples.empty()) continue;
    std::vector<double> t, vm, vs, am = measured_accel(w), as, cmd, res, net_s, net_r;
    for (const auto& s : w.samples) {
      t.push_back(s.t_s), vm.push_back(s.v_meas_mps), vs.push_back(s.v_sim_mps), as.push_back(s.a_sim_mps2);
      cmd.push_back(s.cmd_mps2), res.push_back(s.v_sim_mps - s.v_meas_mps);
      net_s.push_back(s.accel_net_sim_mps2), net_r.push_back(s.has_pcm ? s.accel_net_rec_mps2 : s.accel_net_sim_mps2);
    }
    h += "<h3>Window " + std::to_string(k + 1) + ": " + fmt(w.t_first_s, "%.1f") + "-" + fmt(w.t_last_s, "%.1f") +
         " s, RMS " + fmt(w.rms_mps, "%.4f") + " m/s</h3><div class='win'>";
    h += chart(t, {{"SPEED measured", "#1f77b4", vm}, {"simulated", "#d62728", vs, true}}, "speed, m/s");
    h += chart(t, {{"measured (slope over 1 s)", "#1f77b4", am}, {"simulated", "#d62728", as, true},
                   {"ACCEL_CMD", "#2ca02c", cmd}},
               "acceleration, m/s^2");
    h += chart(t, {{"simulated - measured", "#9467bd", res}}, "speed residual, m/s");
    h += chart(t, {{"ACCEL_NET recorded", "#1f77b4", net_r}, {"simulated", "#d62728", net_s, true}}, "ACCEL_NET, m/s^2");
    h += "</div>";
  }
  h += "</body></html>\n";
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << h;
  if (!out.flush()) throw std::runtime_error(path + ": write failed");
}
