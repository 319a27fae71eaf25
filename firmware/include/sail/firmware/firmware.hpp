#pragma once

// The whole sail-firmware controller as one I/O-free object (ARCHITECTURE.md "Inside
// sail-firmware"). The real shell (sail_firmware: CAN, GPS, HTTP, clock) and the lockstep
// bench both drive it the same way:
//
//   sail::firmware::Firmware fw(sail::firmware::FirmwareConfig{}, sail::firmware::Corridor::embedded());
//   loop:
//     fw.on_frame(frame, t_ns)        for every car CAN frame received (any id; others ignored)
//     fw.on_nmea(sentence, t_ns)      for every NMEA line from the GPS
//     fw.on_vsl_response(resp, t_ns)  when a fetch the firmware asked for completes
//     auto out = fw.step(t_ns)        at 100 Hz (or at fw.next_deadline_ns(), see below)
//       out.frames     -> send on the bus (ACC_CONTROL at 30 Hz, telemetry at 10 Hz)
//       out.fetch      -> GET the VSL snapshot, answer with on_vsl_response(same id)
//       out.telemetry  -> the 10 Hz state line
//       out.log        -> messages for stderr (each cause once per episode)
//
// Times are the caller's (ns; any epoch, monotonic). Nothing here reads a clock, sleeps,
// blocks or allocates per frame on the CAN path. The first step() starts the schedules.
//
// Scheduling: the control chain runs on a 100 Hz grid (timing.control_period_s) and once
// more right before each ACC_CONTROL (30 Hz grid, timing.acc_period_s), so the frame uses
// every input received until then; each run uses the real dt since the last. A caller
// stepping exactly at next_deadline_ns() gets ACC_CONTROL on its exact 30 Hz grid; one
// stepping every 10 ms gets it at the first step at or after each grid point.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sail/can/codec.hpp"
#include "sail/can/frame.hpp"
#include "sail/firmware/control_chain.hpp"
#include "sail/firmware/corridor.hpp"
#include "sail/firmware/gps2vsl.hpp"
#include "sail/firmware/lead.hpp"
#include "sail/firmware/nmea.hpp"
#include "sail/firmware/posted_speed.hpp"
#include "sail/firmware/vsl_snapshot.hpp"

namespace sail::firmware {

// Every parameter, its unit in its key's suffix (_s, _m, _mi, _mph, _mps2, _mps3, _per_s).
// JSON layout (to_json() prints the defaults; from_json() takes any subset):
//   gps2vsl       threshold_mi, directions ["w","e"], heading_min_move_m, gps_timeout_s,
//                 detection_period_s (0 = every step)
//   posted_speed  lookup_period_s, stale_after_s, failed_fetch_streak, fetch_timeout_s,
//                 fetch_mode ("on_gantry_change" | "poll"),
//                 min_mph, max_mph (plausible speeds; others are rejected rows)
//   mux           cap_vsl_at_set_speed
//   ramp          up_rate_mps2, down_rate_mps2, output_period_s (0 = every step)
//   nominal       k_p_per_s, u_min_mps2, u_max_mps2 (null = unbounded)
//   cbf           k_cbf, t_min_s, s_min_m, second_barrier, k1_per_s, k2_per_s, d_min_m
//   aeb           enabled, brake_mps2, lag_s, trigger_margin_m, release_margin_m,
//                 release_hold_s, decel_window_s, fast_window_s, fast_confirm_mps2,
//                 decel_max_mps2, reset_jump_m, standstill_mps, reserve_lead_decel_mps2,
//                 reserve_detect_s, reserve_k_per_s, reserve_max_brake_mps2
//                 (emergency braking and the reserve, emergency_brake.hpp; enabled false:
//                 the paper's chain alone)
//   limits        u_min_mps2, u_max_mps2, jerk_max_mps3
//   engagement    cruise_state_engaged, engage_hold_s, cancel_hold_s, stale_cycles,
//                 speed_cycle_s, lead_cycle_s, cruise_cycle_s
//   lead          no_lead_distance_m, match_tolerance_m, max_lateral_m, track_stale_s
//   timing        control_period_s, acc_period_s, telemetry_period_s
//   acc_control   permit_braking, release_standstill, acc_type, mini_car (fixed fields),
//                 accel_cmd_alt ("zero" as libpanda | "accel_cmd": a copy of ACCEL_CMD)
//   telemetry     can (put SAIL_FW_* telemetry frames on the car's bus)
//   shell         corridor_file ("" = compiled-in table), vsl_connect_timeout_s,
//                 vsl_total_timeout_s, gps_baud, shutdown_cancel_s, realtime_priority
//                 (used by the shell only)
struct FirmwareConfig {
  Gps2VslConfig gps2vsl;
  PostedSpeedConfig posted_speed;
  VslParseLimits vsl_limits;
  ControlChainConfig chain = default_chain();
  LeadConfig lead;

  double control_period_s = 0.01;        // 100 Hz control step
  double acc_period_s = 1.0 / 30.0;      // ACC_CONTROL, 30 Hz as libpanda
  double telemetry_period_s = 0.1;       // 10 Hz telemetry line and frames

  // ACC_CONTROL's fixed fields, as libpanda sets them for the RAV4.
  bool permit_braking = true;
  bool release_standstill = true;
  int acc_type = 1;
  bool mini_car = true;
  // ACCEL_CMD_ALT: libpanda sends 0; openpilot sends the command there too.
  enum class AccelCmdAlt { zero, accel_cmd };
  AccelCmdAlt accel_cmd_alt = AccelCmdAlt::zero;

  // Telemetry frames SAIL_FW_STATE/SPEED/ACCEL (dbc/sail_firmware.dbc, ids 0x6F0-0x6F2) at
  // 10 Hz. On by default so a bus log alone carries the controller's state; note that it
  // adds three frames per 100 ms to the car's bus.
  bool telemetry_can = true;

  // Shell-only settings (the core ignores them).
  std::string corridor_file;              // "" = the compiled-in corridor table
  double vsl_connect_timeout_s = 1.0;
  double vsl_total_timeout_s = 2.0;
  int gps_baud = 9600;
  double shutdown_cancel_s = 0.5;         // zero + CANCEL_REQ frames sent on shutdown
  int realtime_priority = 0;              // SCHED_FIFO priority of the control loop (1-99), 0 = off

  // The chain defaults with stale limits from the project DBC's cycle times
  // (SPEED 20 ms, DSU_CRUISE 200 ms, PCM_CRUISE 30 ms).
  static ControlChainConfig default_chain();

  // Throws std::invalid_argument naming the key: "firmware config: posted_speed.stale_after_s:
  // expected a number > 0, got \"x\"", "firmware config: ramp.foo: unknown key".
  static FirmwareConfig from_json(const nlohmann::json& j);
  static FirmwareConfig from_text(std::string_view json_text);  // parses JSON first
  [[nodiscard]] nlohmann::json to_json() const;
};

// The core asks the shell to fetch the snapshot; the answer carries the same id.
struct VslRequest {
  std::int64_t id = 0;
};

struct VslResponse {
  std::int64_t id = 0;
  int http_status = 0;   // 0 when the transport failed
  std::string body;
  std::string error;     // transport failure text ("timeout after 2 s", "connection refused")
  // 304 (or not_modified) with an empty body: the last snapshot stands, confirmed
  // current; with a body (the shell's cached copy) it is parsed like a 200.
  bool not_modified = false;
};

// Modes on the bus and in telemetry (SAIL_FW_STATE MODE).
enum class FirmwareMode { off = 0, driver = 1, vsl = 2 };
std::string_view to_string(FirmwareMode m) noexcept;

struct Telemetry {
  double t_s = 0.0;            // caller's time, s
  double mile_marker = NAN;    // mi, NaN unknown
  double v = 0.0;              // measured speed, m/s
  double v_gr = 0.0;           // mux output, m/s
  double ramp = 0.0;           // ramped setpoint, m/s
  double u_nom = 0.0, u_safe = INFINITY, u_cmd = 0.0;  // m/s^2 (u_safe +inf: no lead)
  int mode = 0;                // FirmwareMode
  int gantry = 0;              // g_r, 0 Idle
  bool in_corridor = false, cbf_active = false, controls_allowed = false;
  bool aeb_active = false;     // emergency braking (ControlMode::aeb)
  bool gps_ok = false, vsl_fresh = false, cancel = false;
  double posted_mph = NAN;     // the relevant gantry's speed, NaN none
  double lead_gap_m = NAN, lead_speed_mps = NAN;  // NaN: no lead
  Direction direction = Direction::unknown;
  EngagementReason why_engage = EngagementReason::cruise_not_engaged;
  MuxReason why_setpoint = MuxReason::controls_not_allowed;
  VslStatus why_vsl = VslStatus::idle;
  std::string why;             // "<engagement> <setpoint> <vsl>", e.g. "active vsl fresh"

  // One line: key=value pairs in a fixed order (the telemetry log format).
  [[nodiscard]] std::string line() const;
};

struct FirmwareOutputs {
  std::vector<can::Frame> frames;  // to send, in order (t_ns = the step's time)
  std::optional<VslRequest> fetch;
  std::optional<Telemetry> telemetry;
  std::vector<std::string> log;
  void clear() {
    frames.clear();
    fetch.reset();
    telemetry.reset();
    log.clear();
  }
};

// Counts of every input and error kind.
struct Counters {
  std::uint64_t frames = 0;             // on_frame calls
  std::uint64_t frames_used = 0;        // frames of a message the firmware reads, all checks passed
  std::uint64_t frames_other = 0;       // ids the firmware does not read (not an error)
  std::uint64_t bad_length = 0;         // ignored: length differs from the DBC
  std::uint64_t bad_checksum = 0;       // ignored: Toyota checksum mismatch
  std::uint64_t nmea_lines = 0;
  std::uint64_t nmea_fixes = 0;
  std::uint64_t nmea_no_fix = 0;
  std::uint64_t nmea_other = 0;         // sentence types not used
  std::uint64_t nmea_bad_checksum = 0;
  std::uint64_t nmea_malformed = 0;     // garbage and unreadable fields
  std::uint64_t vsl_requests = 0;
  std::uint64_t vsl_ok = 0;             // parsed snapshots (and 304s)
  std::uint64_t vsl_http_errors = 0;    // status other than 200/304
  std::uint64_t vsl_transport_errors = 0;
  std::uint64_t vsl_parse_errors = 0;   // body rejected as a whole
  std::uint64_t vsl_rejected_rows = 0;  // rows rejected inside accepted snapshots
  std::uint64_t vsl_timeouts = 0;       // requests unanswered for fetch_timeout_s
  std::uint64_t vsl_unexpected = 0;     // responses to no pending request (late or unknown id)
  std::uint64_t gps_lost = 0;           // episodes
  std::uint64_t steps = 0;
  std::uint64_t control_runs = 0;
  std::uint64_t acc_frames = 0;
  std::uint64_t telemetry_frames = 0;
  std::uint64_t late_steps = 0;         // a schedule fell more than one period behind and was resynchronised
  std::uint64_t aeb_activations = 0;    // times emergency braking fired
  std::uint64_t aeb_runs = 0;           // control runs with emergency braking active

  // (name, value) in a fixed order, for logs and metrics.
  [[nodiscard]] std::vector<std::pair<std::string_view, std::uint64_t>> items() const;
};

class Firmware {
 public:
  // Throws std::invalid_argument for a config a stage refuses (the message names the key).
  // The corridor is copied.
  Firmware(FirmwareConfig config, Corridor corridor);
  explicit Firmware(FirmwareConfig config = {});  // the compiled-in corridor
  ~Firmware();
  Firmware(const Firmware&) = delete;
  Firmware& operator=(const Firmware&) = delete;

  // Car CAN, decoded with the project DBC; frames with a bad length or checksum are
  // ignored and counted.
  void on_frame(const can::Frame& frame, std::int64_t t_ns);
  // One NMEA line; garbage and bad checksums are skipped and counted.
  void on_nmea(std::string_view sentence, std::int64_t t_ns);
  // The answer to a VslRequest (a response to no pending request is counted and ignored).
  void on_vsl_response(const VslResponse& response, std::int64_t t_ns);
  // Same as on_vsl_response for a body already parsed (the bench in lockstep may skip
  // HTTP but not JSON: pass parse_vsl_snapshot's result here).
  void on_vsl_snapshot(std::int64_t id, const VslParseResult& parsed, std::int64_t t_ns);

  // Advances to t_ns (non-decreasing). Fills `out` (cleared first); the second form
  // returns a fresh object.
  void step(std::int64_t t_ns, FirmwareOutputs& out);
  FirmwareOutputs step(std::int64_t t_ns);
  // When the next step has work (the earliest of the control, ACC and telemetry grids).
  [[nodiscard]] std::int64_t next_deadline_ns() const noexcept;

  // From now, ACC_CONTROL carries CANCEL_REQ (held engagement.cancel_hold_s) and zero.
  void request_cancel();
  // One ACC_CONTROL with ACCEL_CMD 0 and CANCEL_REQ set (for a clean shutdown).
  [[nodiscard]] can::Frame shutdown_frame(std::int64_t t_ns) const;

  [[nodiscard]] const Counters& counters() const noexcept;
  [[nodiscard]] const FirmwareConfig& config() const noexcept;
  [[nodiscard]] const Corridor& corridor() const noexcept;
  // The stages' latest outputs, for tests and the bench.
  [[nodiscard]] const Gps2VslOutputs& gps() const noexcept;
  [[nodiscard]] const PostedSpeedOutputs& posted() const noexcept;
  [[nodiscard]] const ChainOutputs& chain() const noexcept;
  [[nodiscard]] const LeadOutputs& lead() const noexcept;
  [[nodiscard]] Telemetry telemetry(std::int64_t t_ns) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The decoded content of the telemetry frames, for the bench's report from a bus log.
// Ids: SAIL_FW_STATE 0x6F0, SAIL_FW_SPEED 0x6F1, SAIL_FW_ACCEL 0x6F2.
inline constexpr std::uint32_t kTelemetryStateId = 0x6F0;
inline constexpr std::uint32_t kTelemetrySpeedId = 0x6F1;
inline constexpr std::uint32_t kTelemetryAccelId = 0x6F2;

// The parsed dbc/sail_firmware.dbc (compiled in) and the project DBC, parsed once.
const can::Codec& telemetry_codec();
const can::Codec& project_codec();

}  // namespace sail::firmware
