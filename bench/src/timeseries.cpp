#include "sail/bench/timeseries.hpp"
#include "sail/text/file.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <system_error>

namespace sail::bench {

namespace {

constexpr std::string_view kHeader =
    "t_s,mile_marker,v,v_gr,ramp,u_nom,u_safe,u_cmd,mode,gantry,lead_gap_m,lead_speed_mps,pilot_v,"
    "engaged,in_corridor,cbf_active,driver_intervened,collision,time_gap_s";
constexpr std::size_t kColumns = 19;

void put_double(std::string& line, double x) {
  if (std::isnan(x)) return;  // NaN: empty field
  std::array<char, 64> buf{};
  // Shortest representation that parses back to the same double (round trip exact).
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), x);
  line.append(buf.data(), end);
}

void put_int(std::string& line, long long x) {
  std::array<char, 32> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), x);
  line.append(buf.data(), end);
}

struct FieldError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What put_double writes: an empty field (NaN), to_chars' "inf" and "-inf", or a finite
// number; from_chars' other spellings ("nan", "INF", "infinity") are not ours.
double get_double(std::string_view f, std::string_view column) {
  if (f.empty()) return kNaN;
  if (f == "inf") return INFINITY;
  if (f == "-inf") return -INFINITY;
  double x = 0;
  const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), x);
  if (ec != std::errc() || ptr != f.data() + f.size() || !std::isfinite(x))
    throw FieldError("column " + std::string(column) + ": expected a number or an empty field, got \"" +
                     std::string(f) + "\"");
  return x;
}

int get_gantry(std::string_view f) {
  if (f.empty()) return kNoGantry;
  int x = 0;
  const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), x);
  if (ec != std::errc() || ptr != f.data() + f.size() || x < 1)
    throw FieldError("column gantry: expected a gantry id >= 1 or an empty field, got \"" + std::string(f) + "\"");
  return x;
}

bool get_bool(std::string_view f, std::string_view column) {
  if (f == "0") return false;
  if (f == "1") return true;
  throw FieldError("column " + std::string(column) + ": expected 0 or 1, got \"" + std::string(f) + "\"");
}

bool same_double(double a, double b) noexcept {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return a == b && std::signbit(a) == std::signbit(b);
}

}  // namespace

std::string_view to_string(ControlMode m) noexcept {
  switch (m) {
    case ControlMode::off: return "off";
    case ControlMode::nominal: return "nominal";
    case ControlMode::cbf: return "cbf";
    case ControlMode::aeb: return "aeb";
  }
  return "off";
}

ControlMode parse_control_mode(std::string_view text) {
  if (text == "off") return ControlMode::off;
  if (text == "nominal") return ControlMode::nominal;
  if (text == "cbf") return ControlMode::cbf;
  if (text == "aeb") return ControlMode::aeb;
  throw std::invalid_argument("control mode \"" + std::string(text) + "\": expected off, nominal, cbf or aeb");
}

std::string_view timeseries_csv_header() noexcept { return kHeader; }

void write_timeseries_csv(std::ostream& out, const std::vector<Sample>& samples) {
  out << kHeader << '\n';
  std::string line;
  for (const Sample& s : samples) {
    line.clear();
    const auto sep = [&line] { line.push_back(','); };
    put_double(line, s.t_s), sep();
    put_double(line, s.mile_marker), sep();
    put_double(line, s.v), sep();
    put_double(line, s.v_gr), sep();
    put_double(line, s.ramp), sep();
    put_double(line, s.u_nom), sep();
    put_double(line, s.u_safe), sep();
    put_double(line, s.u_cmd), sep();
    line.append(to_string(s.mode)), sep();
    if (s.gantry != kNoGantry) put_int(line, s.gantry);
    sep();
    put_double(line, s.lead_gap_m), sep();
    put_double(line, s.lead_speed_mps), sep();
    put_double(line, s.pilot_v), sep();
    line.push_back(s.engaged ? '1' : '0'), sep();
    line.push_back(s.in_corridor ? '1' : '0'), sep();
    line.push_back(s.cbf_active ? '1' : '0'), sep();
    line.push_back(s.driver_intervened ? '1' : '0'), sep();
    line.push_back(s.collision ? '1' : '0'), sep();
    put_double(line, s.time_gap_s);
    line.push_back('\n');
    out << line;
  }
}

std::vector<Sample> read_timeseries_csv(std::istream& in, const std::string& source_name) {
  std::vector<Sample> samples;
  std::string line;
  std::size_t line_no = 0;
  const auto fail = [&](const std::string& what) {
    throw std::runtime_error(source_name + ":" + std::to_string(line_no) + ": " + what);
  };
  const sail::text::LineRead header = sail::text::read_line_capped(in, line, 4096);
  line_no = 1;
  if (header == sail::text::LineRead::end) fail("empty file, expected the header \"" + std::string(kHeader) + "\"");
  if (header == sail::text::LineRead::too_long)
    fail("expected the header \"" + std::string(kHeader) + "\", got a line longer than 4 KiB");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != kHeader) fail("expected the header \"" + std::string(kHeader) + "\", got \"" + line + "\"");
  std::array<std::string_view, kColumns> f;
  for (sail::text::LineRead got; (got = sail::text::read_line_capped(in, line)) != sail::text::LineRead::end;) {
    ++line_no;
    if (got == sail::text::LineRead::too_long) fail("line longer than " + sail::text::byte_size_text(sail::text::kMaxLineBytes));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::size_t n = 0, start = 0;
    const std::string_view view(line);
    for (;;) {
      const std::size_t comma = view.find(',', start);
      if (n == kColumns) fail("expected " + std::to_string(kColumns) + " fields, got more");
      f[n++] = view.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (n != kColumns) fail("expected " + std::to_string(kColumns) + " fields, got " + std::to_string(n));
    try {
      Sample s;
      s.t_s = get_double(f[0], "t_s");
      if (std::isnan(s.t_s)) throw FieldError("column t_s: expected a number, got an empty field");
      if (!std::isfinite(s.t_s)) throw FieldError("column t_s: expected a finite time, got \"" + std::string(f[0]) + "\"");
      if (!samples.empty() && !(s.t_s > samples.back().t_s)) {
        std::string before;
        put_double(before, samples.back().t_s);
        throw FieldError("column t_s: expected a time after the row before's " + before + ", got \"" +
                         std::string(f[0]) + "\"");
      }
      s.mile_marker = get_double(f[1], "mile_marker");
      s.v = get_double(f[2], "v");
      s.v_gr = get_double(f[3], "v_gr");
      s.ramp = get_double(f[4], "ramp");
      s.u_nom = get_double(f[5], "u_nom");
      s.u_safe = get_double(f[6], "u_safe");
      s.u_cmd = get_double(f[7], "u_cmd");
      try {
        s.mode = parse_control_mode(f[8]);
      } catch (const std::invalid_argument&) {
        throw FieldError("column mode: expected off, nominal, cbf or aeb, got \"" + std::string(f[8]) + "\"");
      }
      s.gantry = get_gantry(f[9]);
      s.lead_gap_m = get_double(f[10], "lead_gap_m");
      s.lead_speed_mps = get_double(f[11], "lead_speed_mps");
      s.pilot_v = get_double(f[12], "pilot_v");
      s.engaged = get_bool(f[13], "engaged");
      s.in_corridor = get_bool(f[14], "in_corridor");
      s.cbf_active = get_bool(f[15], "cbf_active");
      s.driver_intervened = get_bool(f[16], "driver_intervened");
      s.collision = get_bool(f[17], "collision");
      s.time_gap_s = get_double(f[18], "time_gap_s");
      samples.push_back(s);
    } catch (const FieldError& e) {
      fail(e.what());
    }
  }
  return samples;
}

void write_timeseries_file(const std::filesystem::path& path, const std::vector<Sample>& samples) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
  write_timeseries_csv(out, samples);
  out.flush();
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

std::vector<Sample> read_timeseries_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open for reading");
  return read_timeseries_csv(in, path.string());
}

bool same_sample(const Sample& a, const Sample& b) noexcept {
  return same_double(a.t_s, b.t_s) && same_double(a.mile_marker, b.mile_marker) && same_double(a.v, b.v) &&
         same_double(a.v_gr, b.v_gr) && same_double(a.ramp, b.ramp) && same_double(a.u_nom, b.u_nom) &&
         same_double(a.u_safe, b.u_safe) && same_double(a.u_cmd, b.u_cmd) && a.mode == b.mode &&
         a.gantry == b.gantry && same_double(a.lead_gap_m, b.lead_gap_m) &&
         same_double(a.lead_speed_mps, b.lead_speed_mps) && same_double(a.pilot_v, b.pilot_v) &&
         a.engaged == b.engaged && a.in_corridor == b.in_corridor && a.cbf_active == b.cbf_active &&
         a.driver_intervened == b.driver_intervened && a.collision == b.collision &&
         same_double(a.time_gap_s, b.time_gap_s);
}

}  // namespace sail::bench
