#include "sail/firmware/firmware.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "sail/can/codec.hpp"
#include "sail/can/dbc.hpp"
#include "sail/can/integrity.hpp"
#include "sail/dbc/project_dbc.hpp"
#include "sail/firmware/embedded.hpp"

namespace sail::firmware {

std::string_view to_string(FirmwareMode m) noexcept {
  switch (m) {
    case FirmwareMode::off: return "off";
    case FirmwareMode::driver: return "driver";
    case FirmwareMode::vsl: return "vsl";
  }
  return "unknown";
}

const can::Codec& project_codec() {
  static const can::Codec codec(can::parse_dbc_text(dbc::toyota_rav4_tss2_text(), dbc::kToyotaRav4Tss2Name));
  return codec;
}

const can::Codec& telemetry_codec() {
  static const can::Codec codec(can::parse_dbc_text(dbc::sail_firmware_text(), dbc::kSailFirmwareName));
  return codec;
}

std::vector<std::pair<std::string_view, std::uint64_t>> Counters::items() const {
  return {{"frames", frames},
          {"frames_used", frames_used},
          {"frames_other", frames_other},
          {"bad_length", bad_length},
          {"bad_checksum", bad_checksum},
          {"nmea_lines", nmea_lines},
          {"nmea_fixes", nmea_fixes},
          {"nmea_no_fix", nmea_no_fix},
          {"nmea_other", nmea_other},
          {"nmea_bad_checksum", nmea_bad_checksum},
          {"nmea_malformed", nmea_malformed},
          {"vsl_requests", vsl_requests},
          {"vsl_ok", vsl_ok},
          {"vsl_http_errors", vsl_http_errors},
          {"vsl_transport_errors", vsl_transport_errors},
          {"vsl_parse_errors", vsl_parse_errors},
          {"vsl_rejected_rows", vsl_rejected_rows},
          {"vsl_timeouts", vsl_timeouts},
          {"vsl_unexpected", vsl_unexpected},
          {"gps_lost", gps_lost},
          {"steps", steps},
          {"control_runs", control_runs},
          {"acc_frames", acc_frames},
          {"telemetry_frames", telemetry_frames},
          {"late_steps", late_steps},
          {"aeb_activations", aeb_activations},
          {"aeb_runs", aeb_runs}};
}

std::string Telemetry::line() const {
  auto num = [](double v, const char* f) {
    if (!std::isfinite(v)) return std::string("none");
    char b[32];
    std::snprintf(b, sizeof b, f, v);
    return std::string(b);
  };
  std::string s;
  s.reserve(320);
  s += "t=" + num(t_s, "%.3f");
  s += " mode=" + std::string(to_string(static_cast<FirmwareMode>(mode)));
  s += " gantry=" + std::to_string(gantry);
  s += " mm=" + num(mile_marker, "%.3f");
  s += " dir=" + std::string(to_string(direction));
  s += " v=" + num(v, "%.2f");
  s += " v_gr=" + num(v_gr, "%.2f");
  s += " ramp=" + num(ramp, "%.2f");
  s += " posted_mph=" + num(posted_mph, "%.0f");
  s += " u_nom=" + num(u_nom, "%.3f");
  s += " u_safe=" + num(u_safe, "%.3f");
  s += " u_cmd=" + num(u_cmd, "%.3f");
  s += " lead_gap=" + num(lead_gap_m, "%.1f");
  s += " lead_speed=" + num(lead_speed_mps, "%.2f");
  s += " allowed=" + std::string(controls_allowed ? "1" : "0");
  s += " corridor=" + std::string(in_corridor ? "1" : "0");
  s += " cbf=" + std::string(cbf_active ? "1" : "0");
  s += " aeb=" + std::string(aeb_active ? "1" : "0");
  s += " gps=" + std::string(gps_ok ? "1" : "0");
  s += " cancel=" + std::string(cancel ? "1" : "0");
  s += " why=" + why;
  return s;
}

namespace {

constexpr std::uint32_t kSpeedId = 180, kPcmCruiseId = 466, kPcmCruise2Id = 467, kDsuCruiseId = 869,
                        kBrakeModuleId = 550, kTrackFirstId = 384, kAccControlId = 835;

const can::CompiledMessage& must_find(const can::Codec& c, const char* name) {
  const can::CompiledMessage* m = c.find(name);
  if (!m) throw std::logic_error(std::string("firmware: DBC has no message ") + name);
  return *m;
}

int must_index(const can::CompiledMessage& m, const char* name) {
  const int i = m.index_of(name);
  if (i < 0) throw std::logic_error(std::string("firmware: ") + m.message->name + " has no signal " + name);
  return i;
}

double age_s(std::int64_t now, std::int64_t then) {
  return then == INT64_MIN ? INFINITY : static_cast<double>(now - then) * 1e-9;
}

constexpr std::size_t kMaxSignals = 24;

}  // namespace

struct Firmware::Impl {
  FirmwareConfig cfg;
  Corridor corridor;
  Gps2Vsl gps;
  PostedSpeed posted;
  LeadSelector lead_sel;
  ControlChain chain;
  const can::Codec& codec = project_codec();
  const can::Codec& tcodec = telemetry_codec();
  Counters counters;

  // Inbound messages and the signals read.
  struct In {
    const can::CompiledMessage* m = nullptr;
    bool toyota = false;
    // The Toyota checksum's constant part for this message: the bytes of its id plus its
    // length (can::toyota_checksum's sum, for a frame of the message's own length).
    unsigned checksum_base = 0;
  };
  In speed, pcm, pcm2, dsu, brake, track0;
  std::array<In, kRadarTracks> tracks_in{};

  // The first 8 payload bytes as the little- and big-endian words a signal in them is
  // cut from (can::SignalPlan::word_shift).
  struct Words {
    std::uint64_t le, be;
    explicit Words(const can::Frame& f) {
      std::memcpy(&le, f.data.data(), 8);
      be = __builtin_bswap64(le);
    }
  };

  // One signal the controller reads: an integer signal in bytes 0..7 (all of them, in the
  // project DBC) is cut from the frame's words inline (can::integer_word_physical); any
  // other kind goes through the codec's extract_bits and to_physical.
  struct Sig {
    const can::SignalPlan* plan = nullptr;
    bool inline_ok = false;
  };
  static Sig prepare(const can::CompiledMessage& m, int i) {
    const can::SignalPlan& p = m.plans[static_cast<std::size_t>(i)];
    return Sig{&p, can::word_decodable(p)};
  }

  struct TrackSigs {
    Sig long_dist, lat_dist, rel_speed, valid;
  };
  Sig sig_speed, sig_gas, sig_cruise_state, sig_brake2, sig_set_speed, sig_lead, sig_brake;
  std::array<TrackSigs, kRadarTracks> sig_tracks{};

  // Outbound.
  const can::CompiledMessage* acc = nullptr;
  int a_cmd = 0, a_cancel = 0, a_permit = 0, a_release = 0, a_type = 0, a_mini = 0, a_malf = 0, a_alt = 0;
  const can::CompiledMessage *t_state = nullptr, *t_speed = nullptr, *t_accel = nullptr;
  struct StateIx {
    int mode, allowed, corridor, cbf, fresh, cancel, lead, dir, gps, gantry_active, why_vsl, gantry, why_engage,
        why_setpoint, posted, mm;
  } ts{};
  int s_v = 0, s_vgr = 0, s_ramp = 0, s_lead_speed = 0, u_nom = 0, u_safe = 0, u_cmd = 0, u_gap = 0;

  // Latest inputs.
  double v_mps = 0.0;
  std::int64_t speed_t = INT64_MIN;
  bool gas_released = false;
  int cruise_state = 0;
  std::int64_t pcm_t = INT64_MIN;
  bool brake2 = false;
  double set_speed_mps = 0.0;
  std::int64_t pcm2_t = INT64_MIN;
  bool brake_module = false;
  std::int64_t brake_t = INT64_MIN;
  std::optional<double> lead_distance_m;
  std::int64_t dsu_t = INT64_MIN;
  std::array<RadarTrack, kRadarTracks> tracks{};
  std::array<std::int64_t, kRadarTracks> track_t{};
  std::optional<LatLon> pending_fix;
  std::optional<FetchOutcome> pending_outcome;
  std::int64_t pending_id = 0;
  std::int64_t next_id = 0;
  std::uint64_t timeouts_seen = 0;
  bool cancel_asked = false;

  // Schedules.
  bool started = false;
  std::int64_t last_step = 0, last_run = 0, next_control = 0, next_acc = 0, acc_epoch = 0, next_tel = 0;
  std::int64_t acc_n = 0;
  std::int64_t control_ns = 0;
  double acc_ns = 0.0;
  std::int64_t tel_ns = 0;

  // Latest outputs.
  ChainOutputs chain_out;
  LeadOutputs lead_out;
  VslStatus vsl_status = VslStatus::idle;

  // Once-per-episode logging.
  bool logged_any = false;
  EngagementReason last_engage{};
  MuxReason last_mux{};
  VslStatus last_vsl{};
  int last_fail_streak = 0;
  bool was_gps_ok = false;
  bool was_aeb = false;

  Impl(FirmwareConfig c, Corridor corr)
      : cfg(std::move(c)),
        corridor(std::move(corr)),
        gps(cfg.gps2vsl, corridor),
        posted(cfg.posted_speed),
        lead_sel(cfg.lead),
        chain(cfg.chain) {
    if (cfg.acc_period_s < cfg.control_period_s)
      throw std::invalid_argument("firmware config: timing.acc_period_s: expected >= timing.control_period_s");
    control_ns = std::llround(cfg.control_period_s * 1e9);
    acc_ns = cfg.acc_period_s * 1e9;
    tel_ns = std::llround(cfg.telemetry_period_s * 1e9);
    if (control_ns <= 0 || tel_ns <= 0) throw std::invalid_argument("firmware config: timing periods must be >= 1 ns");
    auto in = [&](const char* name) {
      In x;
      x.m = &must_find(codec, name);
      x.toyota = can::checksum_scheme_for(*x.m->message, "toyota") == "toyota";
      for (std::uint32_t id = x.m->message->id; id; id >>= 8) x.checksum_base += id & 0xFF;
      x.checksum_base += x.m->message->length;
      return x;
    };
    speed = in("SPEED");
    pcm = in("PCM_CRUISE");
    pcm2 = in("PCM_CRUISE_2");
    dsu = in("DSU_CRUISE");
    brake = in("BRAKE_MODULE");
    sig_speed = prepare(*speed.m, must_index(*speed.m, "SPEED"));
    sig_gas = prepare(*pcm.m, must_index(*pcm.m, "GAS_RELEASED"));
    sig_cruise_state = prepare(*pcm.m, must_index(*pcm.m, "CRUISE_STATE"));
    sig_brake2 = prepare(*pcm2.m, must_index(*pcm2.m, "BRAKE_PRESSED"));
    sig_set_speed = prepare(*pcm2.m, must_index(*pcm2.m, "SET_SPEED"));
    sig_lead = prepare(*dsu.m, must_index(*dsu.m, "LEAD_DISTANCE"));
    sig_brake = prepare(*brake.m, must_index(*brake.m, "BRAKE_PRESSED"));
    for (std::size_t k = 0; k < kRadarTracks; ++k) tracks_in[k] = in(("TRACK_A_" + std::to_string(k)).c_str());
    // accept() sums the id of the message the frame's id was matched to.
    const std::pair<const In*, std::uint32_t> ids[] = {{&speed, kSpeedId}, {&pcm, kPcmCruiseId}, {&pcm2, kPcmCruise2Id},
                                                       {&dsu, kDsuCruiseId}, {&brake, kBrakeModuleId}};
    for (const auto& [x, id] : ids)
      if (x->m->message->id != id || x->m->message->extended) throw std::logic_error("firmware: unexpected DBC id for " + x->m->message->name);
    for (std::size_t k = 0; k < kRadarTracks; ++k)
      if (tracks_in[k].m->message->id != kTrackFirstId + k || tracks_in[k].m->message->extended)
        throw std::logic_error("firmware: unexpected DBC id for " + tracks_in[k].m->message->name);
    // The signal indices of TRACK_A_0, used for every track (the DBC's tracks are alike).
    const int i_long = must_index(*tracks_in[0].m, "LONG_DIST"), i_lat = must_index(*tracks_in[0].m, "LAT_DIST"),
              i_rel = must_index(*tracks_in[0].m, "REL_SPEED"), i_valid = must_index(*tracks_in[0].m, "VALID");
    for (std::size_t k = 0; k < kRadarTracks; ++k) {
      const can::CompiledMessage& tm = *tracks_in[k].m;
      sig_tracks[k] = {prepare(tm, i_long), prepare(tm, i_lat), prepare(tm, i_rel), prepare(tm, i_valid)};
    }
    track_t.fill(INT64_MIN);

    acc = &must_find(codec, "ACC_CONTROL");
    a_cmd = must_index(*acc, "ACCEL_CMD");
    a_cancel = must_index(*acc, "CANCEL_REQ");
    a_permit = must_index(*acc, "PERMIT_BRAKING");
    a_release = must_index(*acc, "RELEASE_STANDSTILL");
    a_type = must_index(*acc, "ACC_TYPE");
    a_mini = must_index(*acc, "MINI_CAR");
    a_malf = must_index(*acc, "ACC_MALFUNCTION");
    a_alt = must_index(*acc, "ACCEL_CMD_ALT");

    t_state = &must_find(tcodec, "SAIL_FW_STATE");
    t_speed = &must_find(tcodec, "SAIL_FW_SPEED");
    t_accel = &must_find(tcodec, "SAIL_FW_ACCEL");
    ts = {must_index(*t_state, "MODE"),         must_index(*t_state, "CONTROLS_ALLOWED"),
          must_index(*t_state, "IN_CORRIDOR"),  must_index(*t_state, "CBF_ACTIVE"),
          must_index(*t_state, "VSL_FRESH"),    must_index(*t_state, "CANCEL_REQ"),
          must_index(*t_state, "LEAD_PRESENT"), must_index(*t_state, "DIRECTION"),
          must_index(*t_state, "GPS_OK"),       must_index(*t_state, "GANTRY_ACTIVE"),
          must_index(*t_state, "WHY_VSL"),      must_index(*t_state, "GANTRY_ID"),
          must_index(*t_state, "WHY_ENGAGE"),   must_index(*t_state, "WHY_SETPOINT"),
          must_index(*t_state, "POSTED_MPH"),   must_index(*t_state, "MILE_MARKER")};
    s_v = must_index(*t_speed, "V");
    s_vgr = must_index(*t_speed, "V_GR");
    s_ramp = must_index(*t_speed, "RAMP");
    s_lead_speed = must_index(*t_speed, "LEAD_SPEED");
    u_nom = must_index(*t_accel, "U_NOM");
    u_safe = must_index(*t_accel, "U_SAFE");
    u_cmd = must_index(*t_accel, "U_CMD");
    u_gap = must_index(*t_accel, "LEAD_GAP");
    if (acc->size() > kMaxSignals || t_state->size() > kMaxSignals) throw std::logic_error("firmware: too many signals");
  }

  // Length and checksum; false (counted) when the frame must be ignored. The checksum is
  // can::toyota_checksum's (id bytes + length + every byte but the last, mod 256) with the
  // constant part summed once: the car sends about 600 frames a second.
  bool accept(const In& x, const can::Frame& f, const Words& w) {
    if (f.len != x.m->message->length) {
      ++counters.bad_length;
      return false;
    }
    if (x.toyota) {
      unsigned sum = x.checksum_base;
      if (f.len == 8) {
        // Bytes 0..6 of the word summed in 16-bit lanes, then the lanes by one multiply.
        const std::uint64_t b = w.le & 0x00FF'FFFF'FFFF'FFFFull;
        const std::uint64_t pairs = (b & 0x00FF'00FF'00FF'00FFull) + ((b >> 8) & 0x00FF'00FF'00FF'00FFull);
        sum += static_cast<unsigned>((pairs * 0x0001'0001'0001'0001ull) >> 48);
      } else {
        for (std::size_t i = 0; i + 1 < f.len; ++i) sum += f.data[i];
      }
      if (static_cast<std::uint8_t>(sum & 0xFF) != f.data[f.len - 1]) {
        ++counters.bad_checksum;
        return false;
      }
    }
    ++counters.frames_used;
    return true;
  }

  // One signal of an accepted (length and checksum checked) frame: only what the
  // controller reads is decoded, not every signal of the message.
  [[gnu::always_inline]] static double sig(const Sig& x, const can::Frame& f, const Words& w) {
    if (!x.inline_ok) return can::Codec::to_physical(*x.plan, can::extract_bits(*x.plan, f.data.data()));
    return can::integer_word_physical(*x.plan, w.le, w.be);
  }

  void on_frame(const can::Frame& f, std::int64_t t) {
    ++counters.frames;
    if (f.extended || f.rtr || f.error || f.fd) {
      ++counters.frames_other;
      return;
    }
    const Words w(f);
    switch (f.id) {
      case kSpeedId:
        if (!accept(speed, f, w)) return;
        v_mps = sig(sig_speed, f, w) / 3.6;
        speed_t = t;
        return;
      case kPcmCruiseId:
        if (!accept(pcm, f, w)) return;
        gas_released = sig(sig_gas, f, w) != 0.0;
        cruise_state = static_cast<int>(sig(sig_cruise_state, f, w));
        pcm_t = t;
        return;
      case kPcmCruise2Id:
        if (!accept(pcm2, f, w)) return;
        brake2 = sig(sig_brake2, f, w) != 0.0;
        set_speed_mps = sig(sig_set_speed, f, w) / 3.6;
        pcm2_t = t;
        return;
      case kDsuCruiseId:
        if (!accept(dsu, f, w)) return;
        lead_distance_m = sig(sig_lead, f, w);
        dsu_t = t;
        return;
      case kBrakeModuleId:
        if (!accept(brake, f, w)) return;
        brake_module = sig(sig_brake, f, w) != 0.0;
        brake_t = t;
        return;
      default:
        break;
    }
    if (f.id >= kTrackFirstId && f.id < kTrackFirstId + kRadarTracks) {
      const std::size_t k = f.id - kTrackFirstId;
      if (!accept(tracks_in[k], f, w)) return;
      const TrackSigs& ts_k = sig_tracks[k];
      tracks[k].long_dist_m = sig(ts_k.long_dist, f, w);
      tracks[k].lat_dist_m = sig(ts_k.lat_dist, f, w);
      tracks[k].rel_speed_mps = sig(ts_k.rel_speed, f, w);
      tracks[k].valid = sig(ts_k.valid, f, w) != 0.0;
      track_t[k] = t;
      return;
    }
    ++counters.frames_other;
  }

  void log(FirmwareOutputs& out, std::int64_t t, const std::string& what) {
    char b[32];
    std::snprintf(b, sizeof b, "t=%.3f ", static_cast<double>(t) * 1e-9);
    out.log.push_back(b + what);
  }

  void run(std::int64_t t, FirmwareOutputs& out) {
    ++counters.control_runs;
    const double dt = static_cast<double>(t - last_run) * 1e-9;
    last_run = t;

    Gps2VslInputs gin;
    gin.fix = pending_fix;
    pending_fix.reset();
    const Gps2VslOutputs& g = gps.step(gin, dt);
    if (was_gps_ok && !g.gps_ok) {
      ++counters.gps_lost;
      char b[96];
      std::snprintf(b, sizeof b, "GPS lost: no fix for %g s, leaving VSL mode", cfg.gps2vsl.gps_timeout_s);
      log(out, t, b);
    } else if (!was_gps_ok && g.gps_ok && counters.gps_lost > 0) {
      log(out, t, "GPS back");
    }
    was_gps_ok = g.gps_ok;

    PostedSpeedInputs pin;
    pin.gantry_id = g.gantry_id;
    pin.fetched = std::move(pending_outcome);
    pending_outcome.reset();
    const PostedSpeedOutputs& p = posted.step(pin, dt);
    if (posted.timeouts() != timeouts_seen) {
      counters.vsl_timeouts += posted.timeouts() - timeouts_seen;
      timeouts_seen = posted.timeouts();
      pending_id = 0;  // a late answer is now unexpected
    }
    if (p.request_fetch) {
      pending_id = ++next_id;
      out.fetch = VslRequest{pending_id};
      ++counters.vsl_requests;
    }
    const int streak = posted.fail_streak();
    if (streak > 0 && last_fail_streak == 0) log(out, t, "VSL fetch failing: " + posted.last_error());
    if (streak == 0 && last_fail_streak > 0) log(out, t, "VSL fetch works again");
    last_fail_streak = streak;
    vsl_status = (!g.gps_ok && std::isfinite(g.mile_marker)) ? VslStatus::gps_lost : p.status;

    for (std::size_t k = 0; k < kRadarTracks; ++k) tracks[k].age_s = age_s(t, track_t[k]);
    LeadInputs lin;
    lin.lead_distance_m = lead_distance_m;
    lin.lead_age_s = std::isfinite(age_s(t, dsu_t)) ? age_s(t, dsu_t) : 0.0;
    lin.tracks = &tracks;
    lin.ego_speed_mps = v_mps;
    lead_out = lead_sel.step(lin, dt);

    ChainInputs cin;
    cin.v_mps = v_mps;
    cin.driver_set_speed_mps = set_speed_mps;
    cin.in_corridor = g.in_corridor;
    cin.vsl_speed_mps = p.speed_mps;
    cin.vsl_fresh = p.fresh;
    cin.lead = lead_out.lead;
    cin.lead_track = lead_out.track;
    cin.cruise_state = cruise_state;
    cin.gas_released = gas_released;
    const bool brake_module_fresh = age_s(t, brake_t) <= 10.0 * 0.025;
    cin.brake_pressed = brake2 || (brake_module_fresh && brake_module);
    cin.speed_age_s = age_s(t, speed_t);
    cin.lead_age_s = age_s(t, dsu_t);
    cin.cruise_age_s = std::max(age_s(t, pcm_t), age_s(t, pcm2_t));
    cin.cancel_request = cancel_asked;
    cancel_asked = false;
    chain_out = chain.step(cin, dt);
    if (chain_out.cancel) chain_out.u_cmd_mps2 = 0.0;
    if (chain_out.aeb_fired) {
      ++counters.aeb_activations;
      char b[160];
      std::snprintf(b, sizeof b, "emergency braking: predicted gap %.1f m (lead gap %.1f m, v %.2f m/s, lead %.2f m/s, lead accel %.2f m/s^2)",
                    chain_out.aeb_predicted_gap_m, lead_out.lead ? lead_out.lead->spacing_m : NAN, v_mps,
                    lead_out.lead ? lead_out.lead->lead_speed_mps : NAN, chain_out.lead_accel_mps2);
      log(out, t, b);
    } else if (!chain_out.aeb_active && was_aeb) {
      log(out, t, "emergency braking released");
    }
    was_aeb = chain_out.aeb_active;
    if (chain_out.aeb_active) ++counters.aeb_runs;

    if (!logged_any || chain_out.why != last_engage || chain_out.mux_why != last_mux || vsl_status != last_vsl) {
      std::string why = "state: " + std::string(to_string(chain_out.why)) + " " + std::string(to_string(chain_out.mux_why)) +
                        " " + std::string(to_string(vsl_status));
      if (vsl_status != last_vsl || !logged_any) why += " (" + (vsl_status == VslStatus::gps_lost ? std::string("VSL unavailable: GPS lost") : posted.describe()) + ")";
      log(out, t, why);
      logged_any = true;
      last_engage = chain_out.why;
      last_mux = chain_out.mux_why;
      last_vsl = vsl_status;
    }
  }

  can::Frame acc_frame(std::int64_t t, double u, bool cancel) const {
    double v[kMaxSignals] = {};
    v[a_cmd] = std::isfinite(u) ? u : 0.0;
    v[a_cancel] = cancel ? 1 : 0;
    v[a_permit] = cfg.permit_braking ? 1 : 0;
    v[a_release] = cfg.release_standstill ? 1 : 0;
    v[a_type] = cfg.acc_type;
    v[a_mini] = cfg.mini_car ? 1 : 0;
    v[a_malf] = 0;
    v[a_alt] = cfg.accel_cmd_alt == FirmwareConfig::AccelCmdAlt::accel_cmd ? v[a_cmd] : 0;
    can::Frame f;
    codec.encode(*acc, v, f);
    f.id = kAccControlId;
    f.len = 8;
    f.data[7] = can::toyota_checksum(f);
    f.t_ns = t;
    return f;
  }

  Telemetry telemetry(std::int64_t t) const {
    Telemetry m;
    const Gps2VslOutputs& g = gps.last();
    const PostedSpeedOutputs& p = posted.last();
    m.t_s = static_cast<double>(t) * 1e-9;
    m.mile_marker = g.mile_marker;
    m.v = v_mps;
    m.v_gr = chain_out.v_gr_mps;
    m.ramp = chain_out.ramp_mps;
    m.u_nom = chain_out.u_nom_mps2;
    m.u_safe = chain_out.u_safe_mps2;
    m.u_cmd = chain_out.u_cmd_mps2;
    m.mode = static_cast<int>(!chain_out.allowed                          ? FirmwareMode::off
                              : chain_out.source == SetpointSource::vsl ? FirmwareMode::vsl
                                                                        : FirmwareMode::driver);
    m.gantry = g.gantry_id;
    m.in_corridor = g.in_corridor;
    m.cbf_active = chain_out.mode == ControlMode::cbf;
    m.aeb_active = chain_out.mode == ControlMode::aeb;
    m.controls_allowed = chain_out.allowed;
    m.gps_ok = g.gps_ok;
    m.vsl_fresh = p.fresh;
    m.cancel = chain_out.cancel;
    m.posted_mph = p.speed_mph.value_or(NAN);
    if (lead_out.lead) {
      m.lead_gap_m = lead_out.lead->spacing_m;
      m.lead_speed_mps = lead_out.lead->lead_speed_mps;
    }
    m.direction = g.direction;
    m.why_engage = chain_out.why;
    m.why_setpoint = chain_out.mux_why;
    m.why_vsl = vsl_status;
    m.why = std::string(to_string(m.why_engage)) + " " + std::string(to_string(m.why_setpoint)) + " " +
            std::string(to_string(m.why_vsl));
    return m;
  }

  void telemetry_frames(const Telemetry& m, std::int64_t t, FirmwareOutputs& out) {
    auto finish = [&](const can::CompiledMessage& msg, const double* v) {
      can::Frame f;
      tcodec.encode(msg, v, f);
      f.id = msg.message->id;
      f.len = static_cast<std::uint8_t>(msg.message->length);
      f.data[f.len - 1] = can::toyota_checksum(f);
      f.t_ns = t;
      out.frames.push_back(f);
      ++counters.telemetry_frames;
    };
    auto fin = [](double x, double none) { return std::isfinite(x) ? x : none; };
    double v[kMaxSignals] = {};
    v[ts.mode] = m.mode;
    v[ts.allowed] = m.controls_allowed;
    v[ts.corridor] = m.in_corridor;
    v[ts.cbf] = m.cbf_active;
    v[ts.fresh] = m.vsl_fresh;
    v[ts.cancel] = m.cancel;
    v[ts.lead] = std::isfinite(m.lead_gap_m);
    v[ts.dir] = static_cast<int>(m.direction);
    v[ts.gps] = m.gps_ok;
    v[ts.gantry_active] = m.gantry != 0;
    v[ts.why_vsl] = static_cast<int>(m.why_vsl);
    v[ts.gantry] = std::clamp(m.gantry, 0, 255);
    v[ts.why_engage] = static_cast<int>(m.why_engage);
    v[ts.why_setpoint] = static_cast<int>(m.why_setpoint);
    v[ts.posted] = fin(m.posted_mph, 0.0);
    v[ts.mm] = fin(m.mile_marker, 0.0);
    finish(*t_state, v);
    double s[kMaxSignals] = {};
    s[s_v] = fin(m.v, 0.0);
    s[s_vgr] = fin(m.v_gr, 0.0);
    s[s_ramp] = fin(m.ramp, 0.0);
    s[s_lead_speed] = fin(m.lead_speed_mps, 163.83);
    finish(*t_speed, s);
    double a[kMaxSignals] = {};
    a[u_nom] = fin(m.u_nom, 0.0);
    a[u_safe] = fin(m.u_safe, 32.767);
    a[u_cmd] = fin(m.u_cmd, 0.0);
    a[u_gap] = fin(m.lead_gap_m, 255.875);
    finish(*t_accel, a);
  }

  void step(std::int64_t t, FirmwareOutputs& out) {
    out.clear();
    ++counters.steps;
    if (!started) {
      started = true;
      last_step = last_run = next_control = next_acc = acc_epoch = next_tel = t;
      acc_n = 0;
    }
    if (t < last_step) t = last_step;
    last_step = t;
    const bool due_control = t >= next_control;
    const bool due_acc = t >= next_acc;
    const bool due_tel = t >= next_tel;
    if (due_control || due_acc) run(t, out);
    if (due_control) {
      next_control += control_ns;
      if (next_control <= t) {
        ++counters.late_steps;
        next_control = t + control_ns;
      }
    }
    if (due_acc) {
      out.frames.push_back(acc_frame(t, chain_out.u_cmd_mps2, chain_out.cancel));
      ++counters.acc_frames;
      ++acc_n;
      next_acc = acc_epoch + std::llround(static_cast<double>(acc_n) * acc_ns);
      if (next_acc <= t) {
        ++counters.late_steps;
        acc_epoch = t;
        acc_n = 1;
        next_acc = acc_epoch + std::llround(acc_ns);
      }
    }
    if (due_tel) {
      out.telemetry = telemetry(t);
      if (cfg.telemetry_can) telemetry_frames(*out.telemetry, t, out);
      next_tel += tel_ns;
      if (next_tel <= t) next_tel = t + tel_ns;
    }
  }
};

Firmware::Firmware(FirmwareConfig config, Corridor corridor)
    : impl_(std::make_unique<Impl>(std::move(config), std::move(corridor))) {}
Firmware::Firmware(FirmwareConfig config) : Firmware(std::move(config), Corridor::embedded()) {}
Firmware::~Firmware() = default;

void Firmware::on_frame(const can::Frame& frame, std::int64_t t_ns) { impl_->on_frame(frame, t_ns); }

void Firmware::on_nmea(std::string_view sentence, std::int64_t /*t_ns*/) {
  Counters& c = impl_->counters;
  ++c.nmea_lines;
  const NmeaResult r = parse_nmea(sentence);
  switch (r.status) {
    case NmeaStatus::fix:
      ++c.nmea_fixes;
      impl_->pending_fix = LatLon{r.fix.lat_deg, r.fix.lon_deg};
      break;
    case NmeaStatus::no_fix: ++c.nmea_no_fix; break;
    case NmeaStatus::other: ++c.nmea_other; break;
    case NmeaStatus::bad_checksum: ++c.nmea_bad_checksum; break;
    case NmeaStatus::malformed: ++c.nmea_malformed; break;
  }
}

void Firmware::on_vsl_response(const VslResponse& r, std::int64_t t_ns) {
  Impl& m = *impl_;
  if (r.id == 0 || r.id != m.pending_id) {
    ++m.counters.vsl_unexpected;
    return;
  }
  if ((r.http_status == 304 || r.not_modified) && r.body.empty()) {
    // Nothing changed: the last snapshot is confirmed fresh.
    m.pending_id = 0;
    ++m.counters.vsl_ok;
    FetchOutcome o;
    o.snapshot = m.posted.snapshot();
    if (!o.snapshot) o.error = "HTTP 304 without an earlier snapshot";
    m.pending_outcome = std::move(o);
    return;
  }
  if (r.http_status == 0 || !r.error.empty()) {
    m.pending_id = 0;
    ++m.counters.vsl_transport_errors;
    m.pending_outcome = FetchOutcome{nullptr, r.error.empty() ? std::string("transport error") : r.error};
    return;
  }
  if (r.http_status != 200 && r.http_status != 304) {
    m.pending_id = 0;
    ++m.counters.vsl_http_errors;
    m.pending_outcome = FetchOutcome{nullptr, "HTTP " + std::to_string(r.http_status)};
    return;
  }
  on_vsl_snapshot(r.id, parse_vsl_snapshot(r.body, m.cfg.vsl_limits), t_ns);
}

void Firmware::on_vsl_snapshot(std::int64_t id, const VslParseResult& parsed, std::int64_t /*t_ns*/) {
  Impl& m = *impl_;
  if (id == 0 || id != m.pending_id) {
    ++m.counters.vsl_unexpected;
    return;
  }
  m.pending_id = 0;
  if (!parsed.snapshot) {
    ++m.counters.vsl_parse_errors;
    m.pending_outcome = FetchOutcome{nullptr, "bad snapshot: " + parsed.error};
    return;
  }
  ++m.counters.vsl_ok;
  m.counters.vsl_rejected_rows += parsed.snapshot->rejected.size();
  m.pending_outcome = FetchOutcome{std::make_shared<const VslSnapshot>(*parsed.snapshot), {}};
}

void Firmware::step(std::int64_t t_ns, FirmwareOutputs& out) { impl_->step(t_ns, out); }
FirmwareOutputs Firmware::step(std::int64_t t_ns) {
  FirmwareOutputs out;
  impl_->step(t_ns, out);
  return out;
}

std::int64_t Firmware::next_deadline_ns() const noexcept {
  const Impl& m = *impl_;
  if (!m.started) return INT64_MIN;
  return std::min({m.next_control, m.next_acc, m.next_tel});
}

void Firmware::request_cancel() { impl_->cancel_asked = true; }
can::Frame Firmware::shutdown_frame(std::int64_t t_ns) const { return impl_->acc_frame(t_ns, 0.0, true); }

const Counters& Firmware::counters() const noexcept { return impl_->counters; }
const FirmwareConfig& Firmware::config() const noexcept { return impl_->cfg; }
const Corridor& Firmware::corridor() const noexcept { return impl_->corridor; }
const Gps2VslOutputs& Firmware::gps() const noexcept { return impl_->gps.last(); }
const PostedSpeedOutputs& Firmware::posted() const noexcept { return impl_->posted.last(); }
const ChainOutputs& Firmware::chain() const noexcept { return impl_->chain_out; }
const LeadOutputs& Firmware::lead() const noexcept { return impl_->lead_out; }
Telemetry Firmware::telemetry(std::int64_t t_ns) const { return impl_->telemetry(t_ns); }

}  // namespace sail::firmware
