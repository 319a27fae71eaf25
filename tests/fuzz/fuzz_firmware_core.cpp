// The whole firmware core (sail::firmware::Firmware) fed arbitrary car frames, NMEA
// sentences and VSL answers in simulated time, stepped on its own deadlines. The input is
// a program of one-byte opcodes and their operands (below); the car's messages it sets are
// re-sent at every step, the GPS line every 100 ms, so the controller can engage.
// Invariants, for every step:
//  - every ACC_CONTROL is 8 bytes with a valid Toyota checksum and its ACCEL_CMD decodes
//    inside the configured limits [limits.u_min_mps2, limits.u_max_mps2];
//  - the telemetry frames carry valid Toyota checksums;
//  - while controls stay allowed the ramped setpoint moves no faster than the configured
//    ramp (up_rate_mps2 rising, down_rate_mps2 falling) since its last change.
// The first byte picks the config: the defaults, firmware/configs/paper_deployment.json (the
// ramp held on a 10 Hz grid), ACCEL_CMD_ALT copied without telemetry, or tight limits.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"
#include "sail/firmware/firmware.hpp"

using namespace sail;
using namespace sail::firmware;

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr int kMaxSteps = 3000;  // 30 s of simulated control steps per input at most

struct Input {
  const std::uint8_t* p;
  std::size_t n;
  bool empty() const { return n == 0; }
  std::uint8_t byte() {
    if (!n) return 0;
    --n;
    return *p++;
  }
};

FirmwareConfig config_for(std::uint8_t which) {
  FirmwareConfig c;
  switch (which % 4) {
    case 1: {
      static const FirmwareConfig paper = [] {
        std::ifstream in(SAIL_SOURCE_DIR "/firmware/configs/paper_deployment.json");
        std::stringstream ss;
        ss << in.rdbuf();
        return in ? FirmwareConfig::from_text(ss.str()) : FirmwareConfig{};
      }();
      return paper;
    }
    case 2:
      c.accel_cmd_alt = FirmwareConfig::AccelCmdAlt::accel_cmd;
      c.telemetry_can = false;
      return c;
    case 3:
      c.chain.limits.u_min_mps2 = -2.0;
      c.chain.limits.u_max_mps2 = 1.0;
      c.chain.limits.jerk_max_mps3 = 2.0;
      c.chain.ramp.up_rate_mps2 = 0.5;
      c.chain.ramp.down_rate_mps2 = 0.7;
      return c;
    default: return c;
  }
}

std::string with_checksum(const std::string& body) {
  unsigned x = 0;
  for (char ch : body) x ^= static_cast<unsigned char>(ch);
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X", x);
  return "$" + body + tail;
}

std::string nmea_angle(double deg, bool lat) {
  const double a = std::abs(deg);
  const int d = static_cast<int>(a);
  char buf[32];
  std::snprintf(buf, sizeof buf, lat ? "%02d%07.4f" : "%03d%07.4f", d, (a - d) * 60.0);
  return buf;
}

// Says which invariant broke, and where in simulated time, then traps.
[[noreturn]] void violated(const char* what, std::int64_t t_ns, double value, double bound) {
  std::fprintf(stderr, "fuzz_firmware_core: %s at t=%.3f s: %.9g (bound %.9g)\n", what, static_cast<double>(t_ns) * 1e-9,
               value, bound);
  __builtin_trap();
}

class Harness {
 public:
  explicit Harness(std::uint8_t which) : fw_(config_for(which)), codec_(project_codec()) {
    for (const char* name : {"SPEED", "PCM_CRUISE", "PCM_CRUISE_2", "BRAKE_MODULE", "DSU_CRUISE", "TRACK_A_0",
                             "TRACK_A_1", "TRACK_A_2", "GAS_PEDAL", "WHEEL_SPEEDS"})
      car_msgs_.push_back(codec_.find(std::string_view(name)));
    const auto& cfg = fw_.config().chain;
    u_min_ = cfg.limits.u_min_mps2;
    u_max_ = cfg.limits.u_max_mps2;
    up_ = cfg.ramp.up_rate_mps2;
    down_ = cfg.ramp.down_rate_mps2;
  }

  void run(Input in) {
    while (!in.empty() && steps_ < kMaxSteps) {
      switch (in.byte() % 8) {
        case 0: car_physical(in); break;
        case 1: car_raw(in); break;
        case 2: one_frame(in); break;
        case 3: nmea_raw(in); break;
        case 4: gps_at(in); break;
        case 5: advance(1 + in.byte() % 64); break;
        case 6: vsl_raw(in); break;
        case 7: vsl_synthetic(in); break;
      }
    }
    advance(50);
  }

 private:
  // A car message from one byte per signal, spread over the signal's DBC range.
  void car_physical(Input& in) {
    const can::CompiledMessage* m = car_msgs_[in.byte() % car_msgs_.size()];
    std::vector<double> v(m->message->signals.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      const auto& s = m->message->signals[i];
      v[i] = s.minimum + (s.maximum - s.minimum) * in.byte() / 255.0;
    }
    can::Frame f;
    codec_.encode(*m, v.data(), f);
    f.id = m->message->id;
    f.len = static_cast<std::uint8_t>(m->message->length);
    can::apply_checksum(f, *m);
    car_[f.id] = f;
  }
  void car_raw(Input& in) {
    const can::CompiledMessage* m = car_msgs_[in.byte() % car_msgs_.size()];
    can::Frame f;
    f.id = m->message->id;
    f.len = static_cast<std::uint8_t>(m->message->length);
    for (std::size_t i = 0; i < 8; ++i) f.data[i] = in.byte();
    if (in.byte() & 1) can::apply_checksum(f, *m);
    car_[f.id] = f;
  }
  void one_frame(Input& in) {
    can::Frame f;
    const unsigned hi = in.byte();
    f.id = ((hi << 8) | in.byte()) & 0x7FF;
    const std::uint8_t flags = in.byte();
    f.len = flags % 9;
    f.extended = flags & 0x10;
    f.rtr = flags & 0x20;
    for (std::size_t i = 0; i < 8; ++i) f.data[i] = in.byte();
    f.t_ns = t_;
    fw_.on_frame(f, t_);
  }
  void nmea_raw(Input& in) {
    const std::uint8_t len = in.byte();
    std::string s;
    for (int i = 0; i < (len & 0x7F); ++i) s += static_cast<char>(in.byte());
    gps_ = (len & 0x80) ? with_checksum(s) : s;
    fw_.on_nmea(gps_, t_);
  }
  // A fix on the corridor's centre line (mile marker 53..70.5), RMC or GGA.
  void gps_at(Input& in) {
    const unsigned hi = in.byte();
    const double mm = 53.0 + 17.5 * ((hi << 8) | in.byte()) / 65535.0;
    const double speed = in.byte() * 0.2, course = in.byte() * (360.0 / 256.0);
    const std::uint8_t kind = in.byte();
    const corridor::LatLon p = fw_.corridor().point_at(mm);
    char body[160];
    if (kind & 1)
      std::snprintf(body, sizeof body, "GPRMC,120000.00,%c,%s,%c,%s,%c,%.2f,%.2f,121226,,,A", kind & 2 ? 'V' : 'A',
                    nmea_angle(p.lat_deg, true).c_str(), p.lat_deg < 0 ? 'S' : 'N', nmea_angle(p.lon_deg, false).c_str(),
                    p.lon_deg < 0 ? 'W' : 'E', speed / (1852.0 / 3600.0), course);
    else
      std::snprintf(body, sizeof body, "GPGGA,120000.00,%s,%c,%s,%c,%d,10,0.9,180.0,M,-30.0,M,,",
                    nmea_angle(p.lat_deg, true).c_str(), p.lat_deg < 0 ? 'S' : 'N', nmea_angle(p.lon_deg, false).c_str(),
                    p.lon_deg < 0 ? 'W' : 'E', kind & 2 ? 0 : 1);
    gps_ = with_checksum(body);
    fw_.on_nmea(gps_, t_);
  }
  void respond(Input& in, std::string body) {
    VslResponse r;
    const std::uint8_t how = in.byte();
    r.id = pending_ + (how >> 6);  // mostly the pending request, sometimes a stale or unknown id
    static const int kStatus[] = {200, 200, 304, 500, 0, 404, 200, 503};
    r.http_status = kStatus[how & 7];
    r.not_modified = r.http_status == 304;
    if (r.http_status == 0) r.error = "connection refused";
    r.body = std::move(body);
    fw_.on_vsl_response(r, t_);
  }
  void vsl_raw(Input& in) {
    std::size_t len = in.byte();
    len = len << 2;
    std::string body;
    for (std::size_t i = 0; i < len && !in.empty(); ++i) body += static_cast<char>(in.byte());
    respond(in, std::move(body));
  }
  void vsl_synthetic(Input& in) {
    const auto& gantries = fw_.corridor().gantries();
    const int n = in.byte() % 8;
    std::string body = R"({"generated_at": "2026-12-12T06:00:00Z", "window_s": 86400, "gantries": [)";
    for (int i = 0; i < n && !gantries.empty(); ++i) {
      const auto& g = gantries[in.byte() % gantries.size()];
      const int mph = in.byte() % 100;
      body += (i ? ", " : "") + std::string(R"({"id": )") + std::to_string(g.id) + R"(, "default_mph": 70, "posted_mph": )" +
              std::to_string(mph) + "}";
    }
    body += "]}";
    if (in.byte() & 0x80) fw_.request_cancel();
    respond(in, std::move(body));
  }

  void advance(int n) {
    for (int i = 0; i < n && steps_ < kMaxSteps; ++i) {
      t_ = fw_.next_deadline_ns();
      for (auto& [id, f] : car_) {
        f.t_ns = t_;
        fw_.on_frame(f, t_);
      }
      if (!gps_.empty() && t_ - gps_t_ >= 100 * kMs) {
        fw_.on_nmea(gps_, t_);
        gps_t_ = t_;
      }
      fw_.step(t_, out_);
      ++steps_;
      if (out_.fetch) pending_ = out_.fetch->id;
      check();
    }
  }

  void check() {
    for (const auto& f : out_.frames) {
      if (f.len == 0 || f.data[f.len - 1] != can::toyota_checksum(f)) violated("bad checksum", t_, f.id, 0);
      if (f.id != 835) continue;
      if (f.len != 8) violated("ACC_CONTROL length", t_, f.len, 8);
      bool found = false;
      for (const auto& s : codec_.decode(f)) {
        if (s.signal->name != "ACCEL_CMD") continue;
        found = true;
        if (!(s.value >= u_min_ - 0.0005 - 1e-9)) violated("ACCEL_CMD below limits.u_min_mps2", t_, s.value, u_min_);
        if (!(s.value <= u_max_ + 0.0005 + 1e-9)) violated("ACCEL_CMD above limits.u_max_mps2", t_, s.value, u_max_);
      }
      if (!found) violated("ACC_CONTROL without ACCEL_CMD", t_, 0, 0);
    }
    const std::uint64_t runs = fw_.counters().control_runs;
    const ChainOutputs& c = fw_.chain();
    const double v = c.ramp_mps;
    const bool reset = c.mux_why == MuxReason::controls_not_allowed;
    if (std::getenv("FUZZ_TRACE"))
      std::fprintf(stderr, "t=%.3f runs=%llu v=%.6f target=%.4f reset=%d allowed=%d anchor=%.3f,%.6f\n", t_ * 1e-9,
                   (unsigned long long)runs, v, c.v_gr_mps, reset, c.allowed, anchor_t_ * 1e-9, anchor_v_);
    if (runs == runs_ + 1 && !reset && anchored_ && std::isfinite(v)) {
      const double dt = static_cast<double>(t_ - anchor_t_) * 1e-9;
      const double slack = 1e-9 + 1e-12 * std::abs(v);
      if (v - anchor_v_ > up_ * dt + slack) violated("setpoint rose faster than ramp.up_rate_mps2", t_, (v - anchor_v_) / dt, up_);
      if (anchor_v_ - v > down_ * dt + slack)
        violated("setpoint fell faster than ramp.down_rate_mps2", t_, (anchor_v_ - v) / dt, down_);
    }
    if (runs != runs_) {
      // A new anchor where the value moved, at a reset, or when more than one run happened
      // in the step (what happened between them is unseen).
      if (runs != runs_ + 1 || reset || !anchored_ || v != anchor_v_) {
        anchor_t_ = t_;
        anchor_v_ = v;
        anchored_ = std::isfinite(v);
      }
      runs_ = runs;
    }
  }

  Firmware fw_;
  const can::Codec& codec_;
  std::vector<const can::CompiledMessage*> car_msgs_;
  std::map<std::uint32_t, can::Frame> car_;
  std::string gps_;
  std::int64_t gps_t_ = 0;
  std::int64_t t_ = 0;
  std::int64_t pending_ = 0;
  int steps_ = 0;
  FirmwareOutputs out_;
  double u_min_, u_max_, up_, down_;
  std::uint64_t runs_ = 0;
  bool anchored_ = false;
  std::int64_t anchor_t_ = 0;
  double anchor_v_ = 0.0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  Harness h(data[0]);
  h.run(Input{data + 1, size - 1});
  return 0;
}
