#include "sail/bench/from_log.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <map>
#include <stdexcept>
#include <unordered_map>

#include "sail/can/log_bad_lines.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"
#include "sail/can/log.hpp"
#include "sail/firmware/firmware.hpp"
#include "sail/corridor/corridor.hpp"
#include "sail/text/file.hpp"

namespace sail::bench {

namespace {

const std::string_view kPlantLogHeader = vehicle_model::plant_log_header();
constexpr std::size_t kPlantLogFields = 14;

constexpr std::uint32_t kSpeedId = 0xB4;        // SPEED (180)
constexpr std::uint32_t kPcmCruiseId = 0x1D2;   // PCM_CRUISE (466)
constexpr std::uint32_t kBrakeModuleId = 0x226; // BRAKE_MODULE (550)
constexpr std::uint32_t kAccControlId = 0x343;  // ACC_CONTROL (835)
constexpr std::int64_t kUSafeNoneRaw = 32767;   // SAIL_FW_ACCEL U_SAFE: no lead constrains

// The compiled messages and the indexes of the signals read, looked up once.
struct Plan {
  const can::Codec* car = nullptr;
  const can::Codec* tel = nullptr;
  const can::CompiledMessage *speed, *pcm, *brake, *acc, *state, *tspeed, *accel;
  int speed_v, pcm_active, pcm_gas_released, brake_pressed, acc_cmd;
  int st_allowed, st_corridor, st_cbf, st_gantry, st_mm, st_why_setpoint;
  int sp_vgr, sp_ramp;
  int ac_nom, ac_safe, ac_cmd;

  static int must(const can::CompiledMessage* m, std::string_view signal) {
    const int i = m->index_of(signal);
    if (i < 0) throw std::logic_error("DBC has no signal " + std::string(signal) + " in " + m->message->name);
    return i;
  }
  static const can::CompiledMessage* must(const can::Codec& c, std::uint32_t id) {
    const auto* m = c.find(id, false);
    if (!m) throw std::logic_error("DBC has no message " + std::to_string(id));
    return m;
  }

  Plan() {
    car = &firmware::project_codec();
    tel = &firmware::telemetry_codec();
    speed = must(*car, kSpeedId);
    pcm = must(*car, kPcmCruiseId);
    brake = must(*car, kBrakeModuleId);
    acc = must(*car, kAccControlId);
    state = must(*tel, firmware::kTelemetryStateId);
    tspeed = must(*tel, firmware::kTelemetrySpeedId);
    accel = must(*tel, firmware::kTelemetryAccelId);
    speed_v = must(speed, "SPEED");
    pcm_active = must(pcm, "CRUISE_ACTIVE");
    pcm_gas_released = must(pcm, "GAS_RELEASED");
    brake_pressed = must(brake, "BRAKE_PRESSED");
    acc_cmd = must(acc, "ACCEL_CMD");
    st_allowed = must(state, "CONTROLS_ALLOWED");
    st_corridor = must(state, "IN_CORRIDOR");
    st_cbf = must(state, "CBF_ACTIVE");
    st_gantry = must(state, "GANTRY_ID");
    st_mm = must(state, "MILE_MARKER");
    st_why_setpoint = must(state, "WHY_SETPOINT");
    sp_vgr = must(tspeed, "V_GR");
    sp_ramp = must(tspeed, "RAMP");
    ac_nom = must(accel, "U_NOM");
    ac_safe = must(accel, "U_SAFE");
    ac_cmd = must(accel, "U_CMD");
  }
};

const Plan& plan() {
  static const Plan p;
  return p;
}

// V_GR on the bus is 0.01 m/s a bit; the posted limits are whole mph. A value within half
// a bit of a whole mph is that mph exactly (so a rebuilt event's from/to are lockstep's:
// 20.1168 m/s, not 20.12); any other is kept as sent.
double posted_speed(double v_gr) {
  constexpr double kMph = 0.44704;
  const double mph = std::round(v_gr / kMph) * kMph;
  return std::fabs(v_gr - mph) <= 0.005 + 1e-9 ? mph : v_gr;
}

// A message with a CHECKSUM signal carries the Toyota checksum in its last byte.
bool checksum_ok(const can::CompiledMessage& m, const can::Frame& f) {
  if (m.index_of("CHECKSUM") < 0) return true;
  return f.len > 0 && f.data[f.len - 1] == can::toyota_checksum(f);
}

std::vector<std::string_view> split_csv(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos || out.size() + 1 == kPlantLogFields) {
      out.push_back(line.substr(start));  // the last field (fault) may hold commas
      return out;
    }
    out.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

}  // namespace

std::vector<PlantLogRow> read_plant_log(std::istream& in, const std::string& source) {
  std::vector<PlantLogRow> rows;
  std::string line;
  std::uint64_t n = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(source + ":" + std::to_string(n) + ": " + what);
  };
  // The whole field, a finite number (no "nan", "inf", 1e999 or spaces), >= min.
  auto number = [&](std::string_view field, const char* name, bool optional, double min = -INFINITY,
                    const char* range = "a finite number") {
    if (field.empty()) {
      if (!optional) fail(std::string("empty ") + name);
      return kNaN;
    }
    double v = 0;
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
    if (ec != std::errc() || end != field.data() + field.size() || !std::isfinite(v))
      fail(std::string("bad ") + name + " \"" + std::string(field) + "\" (a finite number)");
    if (v < min) fail(std::string("bad ") + name + " \"" + std::string(field) + "\" (" + range + ")");
    return v;
  };
  for (sail::text::LineRead got; (got = sail::text::read_line_capped(in, line)) != sail::text::LineRead::end;) {
    ++n;
    if (got == sail::text::LineRead::too_long) fail("line longer than " + sail::text::byte_size_text(sail::text::kMaxLineBytes));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (n == 1) {
      if (line != kPlantLogHeader) fail("not a sail-plant --log header (expected \"" + std::string(kPlantLogHeader) + "\")");
      continue;
    }
    if (line.empty()) continue;
    const auto f = split_csv(line);
    if (f.size() != kPlantLogFields)
      fail("expected " + std::to_string(kPlantLogFields) + " fields, got " + std::to_string(f.size()));
    PlantLogRow r;
    r.t_s = number(f[0], "t_s", false, 0.0, "seconds >= 0");
    r.mile_marker = number(f[1], "mile_marker", true);
    r.v_mps = number(f[3], "v_mps", false, 0.0, "m/s >= 0");
    r.cruise = std::string(f[6]);
    if (f[8] != "0" && f[8] != "1") fail("bad driver \"" + std::string(f[8]) + "\" (0 or 1)");
    r.driver = f[8] == "1";
    r.lead_gap_m = number(f[9], "lead_gap_m", true);
    r.lead_speed_mps = number(f[10], "lead_speed_mps", true, 0.0, "m/s >= 0");
    r.pilot_v_mps = number(f[11], "pilot_v_mps", true, 0.0, "m/s >= 0");
    rows.push_back(std::move(r));
  }
  if (n == 0) fail("empty file (no header)");
  return rows;
}

SampleBuilder::SampleBuilder(FromLogOptions options) : options_(options) {
  if (!(options_.sample_period_s > 0)) throw std::invalid_argument("sample period must be > 0 s");
  period_ns_ = static_cast<std::int64_t>(std::llround(options_.sample_period_s * 1e9));
  (void)plan();  // the DBCs parse here, not inside the first add()
}

void SampleBuilder::emit_until(std::int64_t t_ns) {
  // Samples strictly before t_ns: a frame stamped at a sample's instant belongs to it.
  while (next_sample_ns_ < t_ns) {
    Sample s;
    s.t_s = static_cast<double>(next_sample_ns_ - stats_.t0_ns) * 1e-9;
    s.mile_marker = mile_marker_;
    s.v = v_;
    // The posted limit only, as in lockstep: not the driver's set speed nor the measured one.
    s.v_gr = follows_vsl_ ? v_gr_ : kNaN;
    s.ramp = ramp_;
    s.u_nom = u_nom_;
    s.u_safe = u_safe_;
    s.u_cmd = telemetry_seen_ ? u_cmd_ : acc_cmd_;
    s.mode = !allowed_ ? ControlMode::off : cbf_ ? ControlMode::cbf : ControlMode::nominal;
    s.gantry = gantry_;
    s.engaged = allowed_;
    s.in_corridor = in_corridor_;
    s.cbf_active = cbf_ && allowed_;
    s.driver_intervened = !cruise_active_ || gas_pressed_ || brake_pressed_;
    samples_.push_back(s);
    next_sample_ns_ += period_ns_;
  }
}

void SampleBuilder::add(const can::Frame& f) {
  ++stats_.frames;
  if (!started_) {
    started_ = true;
    stats_.t0_ns = options_.t0_ns.value_or(f.t_ns);
    // Sample 1 is the first, as lockstep's first sample is after the plant's first 100 ms.
    next_sample_ns_ = stats_.t0_ns + period_ns_;
  }
  if (f.t_ns < next_sample_ns_ - period_ns_) ++stats_.out_of_order;
  // One sample per period of a gap: a log stamped 0 then epoch seconds would ask for 1.6e10.
  const std::int64_t from_ns = stats_.frames > 1 ? stats_.last_ns : stats_.t0_ns;
  const double gap_s = (static_cast<double>(f.t_ns) - static_cast<double>(from_ns)) * 1e-9;
  if (gap_s > kMaxLogGapS) {
    char b[200];
    std::snprintf(b, sizeof b, "a gap of %.6g s (from %.6f s to this frame's %.6f s): more than the %g s a log may skip",
                  gap_s, static_cast<double>(from_ns) * 1e-9, static_cast<double>(f.t_ns) * 1e-9, kMaxLogGapS);
    throw std::invalid_argument(b);
  }
  emit_until(f.t_ns);
  if (f.t_ns > stats_.last_ns) stats_.last_ns = f.t_ns;
  if (f.extended || f.rtr || f.error) return;

  const Plan& p = plan();
  double v[64];
  std::int64_t raw[64];
  auto decode = [&](const can::Codec& c, const can::CompiledMessage& m) {
    if (!checksum_ok(m, f)) {
      ++stats_.bad_checksum;
      return false;
    }
    if (c.decode(m, f, v, nullptr, raw) == can::DecodeStatus::ok) return true;
    ++stats_.bad_length;
    return false;
  };
  switch (f.id) {
    case kSpeedId:
      if (decode(*p.car, *p.speed)) {
        v_ = v[p.speed_v] / 3.6;
        ++stats_.speed_frames;
      }
      break;
    case kPcmCruiseId:
      if (decode(*p.car, *p.pcm)) {
        cruise_active_ = v[p.pcm_active] != 0;
        gas_pressed_ = v[p.pcm_gas_released] == 0;
      }
      break;
    case kBrakeModuleId:
      if (decode(*p.car, *p.brake)) brake_pressed_ = v[p.brake_pressed] != 0;
      break;
    case kAccControlId:
      if (decode(*p.car, *p.acc)) {
        acc_cmd_ = v[p.acc_cmd];
        ++stats_.acc_frames;
      }
      break;
    case firmware::kTelemetryStateId:
      if (decode(*p.tel, *p.state)) {
        allowed_ = v[p.st_allowed] != 0;
        in_corridor_ = v[p.st_corridor] != 0;
        cbf_ = v[p.st_cbf] != 0;
        gantry_ = static_cast<int>(raw[p.st_gantry]);
        // 0 is the firmware's "unknown" (no fix, or off the centre line).
        mile_marker_ = raw[p.st_mm] == 0 ? kNaN : v[p.st_mm];
        follows_vsl_ = firmware::follows_vsl(static_cast<firmware::MuxReason>(raw[p.st_why_setpoint]));
        telemetry_seen_ = true;
        ++stats_.telemetry_frames;
      }
      break;
    case firmware::kTelemetrySpeedId:
      if (decode(*p.tel, *p.tspeed)) {
        v_gr_ = posted_speed(v[p.sp_vgr]);
        ramp_ = v[p.sp_ramp];
        ++stats_.telemetry_frames;
      }
      break;
    case firmware::kTelemetryAccelId:
      if (decode(*p.tel, *p.accel)) {
        u_nom_ = v[p.ac_nom];
        u_safe_ = raw[p.ac_safe] == kUSafeNoneRaw ? INFINITY : v[p.ac_safe];
        u_cmd_ = v[p.ac_cmd];
        telemetry_seen_ = true;
        ++stats_.telemetry_frames;
      }
      break;
    default:
      break;
  }
}

std::vector<Sample> SampleBuilder::finish(const std::vector<PlantLogRow>* plant_log) {
  if (started_) emit_until(stats_.last_ns + 1);
  if (plant_log) {
    stats_.has_plant_log = true;
    std::unordered_map<long long, const PlantLogRow*> by_tick;
    for (const auto& r : *plant_log) by_tick[std::llround(r.t_s / options_.sample_period_s)] = &r;
    for (auto& s : samples_) {
      const auto it = by_tick.find(std::llround(s.t_s / options_.sample_period_s));
      if (it == by_tick.end()) continue;
      const PlantLogRow& r = *it->second;
      if (std::isfinite(r.mile_marker)) s.mile_marker = r.mile_marker;
      s.v = r.v_mps;  // the plant's true speed, as lockstep's samples hold (SPEED rounds to 0.01 km/h)
      s.lead_gap_m = r.lead_gap_m;
      s.lead_speed_mps = r.lead_speed_mps;
      s.pilot_v = r.pilot_v_mps;
      s.driver_intervened = r.driver || r.cruise != "engaged";
      s.collision = std::isfinite(r.lead_gap_m) && r.lead_gap_m <= 0;
      s.time_gap_s = std::isfinite(r.lead_gap_m) && r.v_mps > 0.1 ? r.lead_gap_m / r.v_mps : kNaN;
    }
  }
  return std::move(samples_);
}

std::vector<Sample> samples_from_frames(const std::vector<can::Frame>& frames, const std::vector<PlantLogRow>* plant_log,
                                        const FromLogOptions& options, FromLogStats* stats) {
  SampleBuilder b(options);
  for (const auto& f : frames) b.add(f);
  auto samples = b.finish(plant_log);
  if (stats) *stats = b.stats();
  return samples;
}

std::vector<Gantry> corridor_gantries() { return corridor::embedded().gantries; }

nlohmann::json analysis_context_json(const AnalysisConfig& c) {
  nlohmann::json postings = nlohmann::json::array(), hazards = nlohmann::json::array();
  for (const FeedPosting& p : c.postings) postings.push_back({{"t_s", p.t_s}, {"gantry", p.gantry}, {"mph", p.mph}});
  for (const Hazard& h : c.hazards)
    hazards.push_back({{"kind", h.kind == Hazard::Kind::lead_brake ? "lead_brake" : "cut_in"},
                       {"t_s", h.t_s},
                       {"lead_decel_mps2", h.lead_decel_mps2},
                       {"lead_to_speed_mps", h.lead_to_speed_mps}});
  return {{"gantry_threshold_mi", c.gantry_threshold_mi},
          {"cbf_t_min_s", c.cbf_t_min_s},
          {"cbf_s_min_m", c.cbf_s_min_m},
          {"avoid_lag_s", c.avoid_lag_s},
          {"avoid_brake_mps2", c.avoid_brake_mps2},
          {"postings", postings},
          {"hazards", hazards}};
}

void apply_analysis_context(const nlohmann::json& j, AnalysisConfig& c, const std::string& source) {
  const auto bad = [&](const std::string& key, const std::string& what) {
    throw std::invalid_argument(source + ": analysis." + key + ": " + what);
  };
  if (!j.is_object()) bad("", "expected an object");
  const auto number = [&](const nlohmann::json& o, const char* key, const std::string& path) {
    if (!o.contains(key) || !o[key].is_number() || !std::isfinite(o[key].get<double>())) bad(path, "expected a finite number");
    return o[key].get<double>();
  };
  c.gantry_threshold_mi = number(j, "gantry_threshold_mi", "gantry_threshold_mi");
  c.cbf_t_min_s = number(j, "cbf_t_min_s", "cbf_t_min_s");
  c.cbf_s_min_m = number(j, "cbf_s_min_m", "cbf_s_min_m");
  c.avoid_lag_s = number(j, "avoid_lag_s", "avoid_lag_s");
  c.avoid_brake_mps2 = number(j, "avoid_brake_mps2", "avoid_brake_mps2");
  if (!j.contains("postings") || !j["postings"].is_array()) bad("postings", "expected an array");
  if (!j.contains("hazards") || !j["hazards"].is_array()) bad("hazards", "expected an array");
  c.postings.clear();
  for (std::size_t i = 0; i < j["postings"].size(); ++i) {
    const auto& p = j["postings"][i];
    const std::string at = "postings[" + std::to_string(i) + "].";
    if (!p.is_object() || !p.contains("gantry") || !p["gantry"].is_number_integer()) bad(at + "gantry", "expected an integer");
    c.postings.push_back({p["gantry"].get<int>(), number(p, "mph", at + "mph"), number(p, "t_s", at + "t_s")});
  }
  c.hazards.clear();
  for (std::size_t i = 0; i < j["hazards"].size(); ++i) {
    const auto& h = j["hazards"][i];
    const std::string at = "hazards[" + std::to_string(i) + "].";
    if (!h.is_object() || !h.contains("kind") || !(h["kind"] == "lead_brake" || h["kind"] == "cut_in"))
      bad(at + "kind", "expected \"lead_brake\" or \"cut_in\"");
    c.hazards.push_back({h["kind"] == "lead_brake" ? Hazard::Kind::lead_brake : Hazard::Kind::cut_in, number(h, "t_s", at + "t_s"),
                         number(h, "lead_decel_mps2", at + "lead_decel_mps2"),
                         number(h, "lead_to_speed_mps", at + "lead_to_speed_mps")});
  }
}

ReportFromLog report_from_log_dir(const std::filesystem::path& dir, const ReportFromLogOptions& o) {
  ReportFromLog r = rebuild_report_from_log_dir(dir, o);
  write_report_from_log(dir, r);
  return r;
}

ReportFromLog rebuild_report_from_log_dir(const std::filesystem::path& dir, const ReportFromLogOptions& o) {
  namespace fs = std::filesystem;
  const fs::path bus_path = dir / "bus.log";
  if (!fs::exists(bus_path)) throw std::runtime_error("no " + bus_path.string());
  ReportFromLog out;

  // bus.log is candump -L when the bench wrote it; a log from the car (libpanda CSV, ASC, BLF)
  // renamed to bus.log reads too: the format is detected from the content.
  can::BadLines bad;
  auto reader = can::open_log_reader(bus_path.string(), can::naming_bad_lines(bad, o.warn));
  SampleBuilder builder(o.from_log);
  while (auto f = reader->next()) {
    try {
      builder.add(*f);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(bus_path.string() + ":" + std::to_string(reader->stats().lines) + ": " + e.what());
    }
  }
  if (bad.count > 0) throw std::runtime_error(can::bad_lines_text(bus_path.string(), bad));

  std::vector<PlantLogRow> plant;
  if (o.plant_log != "none") {
    const fs::path p = o.plant_log.empty() ? dir / "plant.csv" : fs::path(o.plant_log);
    if (!o.plant_log.empty() || fs::exists(p)) {
      std::ifstream in(p, std::ios::binary);
      if (!in) throw std::runtime_error("cannot open plant log " + p.string());
      plant = read_plant_log(in, p.string());
      out.plant_log_path = p.string();
    }
  }
  out.samples = builder.finish(out.plant_log_path.empty() ? nullptr : &plant);
  out.stats = builder.stats();
  if (out.stats.speed_frames == 0)
    throw std::runtime_error(bus_path.string() + ": no SPEED frame (0xB4) in " + std::to_string(out.stats.frames) +
                             " frames: not a log of the car's bus");

  out.run.scenario = o.scenario.empty() ? fs::absolute(dir).lexically_normal().filename().string() : o.scenario;
  if (out.run.scenario.empty()) out.run.scenario = fs::absolute(dir).lexically_normal().parent_path().filename().string();
  out.run.seed = o.seed;
  out.run.mode = o.mode;
  out.run.simulated_s = out.samples.empty() ? 0.0 : out.samples.back().t_s;
  out.run.wall_s = o.wall_s.value_or(static_cast<double>(out.stats.last_ns - out.stats.t0_ns) * 1e-9);

  const std::vector<Gantry> gantries = corridor_gantries();
  AnalysisConfig cfg = o.analysis;
  if (cfg.gantry_mile_markers.empty()) cfg.gantry_mile_markers = gantry_mile_markers(gantries);
  // The bus carries no collision: only the plant's log says whether one happened.
  cfg.collisions_observed = out.stats.has_plant_log;
  out.analysis = analyse(out.samples, cfg);
  out.postings = cfg.postings;
  return out;
}

void write_report_from_log(const std::filesystem::path& dir, const ReportFromLog& out) {
  write_timeseries_file(dir / "timeseries.csv", out.samples);
  {
    std::ofstream j(dir / "report.json", std::ios::binary);
    if (!j) throw std::runtime_error("cannot write " + (dir / "report.json").string());
    j << report_json_text(make_report_json(out.run, out.analysis));
  }
  HtmlOptions h;
  h.gantries = corridor_gantries();
  h.postings = out.postings;
  std::ofstream html(dir / "report.html", std::ios::binary);
  if (!html) throw std::runtime_error("cannot write " + (dir / "report.html").string());
  html << make_report_html(out.run, out.analysis, out.samples, h);
}

}  // namespace sail::bench
