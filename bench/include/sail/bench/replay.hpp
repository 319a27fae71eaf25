// Software-in-the-loop replay, as the paper tested its nodes with recorded drives and as
// openpilot's process replay guards its controls: the recorded inputs of a drive (the
// car's CAN frames from the bus log, the NMEA sentences, the VSL responses) are fed to the
// firmware core on their recorded timing, and the ACC_CONTROL stream it produces is diffed
// against the one recorded on the bus.
//
// Timing: the firmware is stepped at each of its own deadlines from the first one
// (`start_ns`, the recorded run's epoch); before each step at t every input stamped <= t
// has been delivered, in time order (ties: CAN, then GPS, then HTTP), exactly as lockstep
// delivers them, so a lockstep recording replays bit for bit.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sail::bench {

struct ReplayOptions {
  std::filesystem::path bus_log;             // candump / libpanda / ASC: every frame on the bus
  std::optional<std::filesystem::path> gps;  // "(seconds) sentence" lines (gps.nmea)
  std::optional<std::filesystem::path> vsl;  // vsl.jsonl: {"t_ns", "id", "status", "snapshot"?}
  std::string firmware_config_text;          // JSON; "" = the firmware's defaults
  std::optional<std::int64_t> start_ns;      // first firmware step; default: first recorded ACC_CONTROL
  std::optional<std::filesystem::path> out;  // write the replayed firmware frames here (candump)
  // A real-time recording (processes, vm, hil) is not reproduced to the microsecond: the
  // programs ran on the wall clock. A replayed frame matches its recorded one when their
  // times differ by at most time_tolerance_s and every signal by at most value_tolerance
  // (in the signal's unit, as openpilot's process replay allows). 0 and 0: exact, the
  // log's microsecond and the DBC's bit, what a lockstep recording replays to.
  double time_tolerance_s = 0;
  double value_tolerance = 0;
  // Each recorded input that is not delivered as recorded, as "FILE:LINE: why": a bus.log
  // line the reader cannot read (ReplayResult::bad_lines), an NMEA sentence or a VSL body
  // or row the firmware skips (it only counts them). None: not shown.
  std::function<void(const std::string&)> warn;
};

struct SignalError {
  std::string signal;
  double max_abs_error = 0;
  // A checksum or counter signal (can/integrity.hpp: the message's CHECKSUM when it has a
  // checksum scheme, MessageMonitor's COUNTER): it follows the bytes, not the controller, so
  // it is not a signal error and never the first divergence; frames_differing counts it.
  bool integrity = false;
  std::size_t frames_differing = 0;  // common frames whose values differ (beyond value_tolerance)
};

struct Divergence {
  std::size_t index = 0;  // ACC_CONTROL frame number, from 0
  double t_s = 0;         // its recorded time, s since start_ns
  std::string signal;     // first signal that differs ("<timing>" when the times differ,
                          // "<count>" when one stream ended first)
  double recorded = 0, replayed = 0;
};

struct TelemetryDivergence {
  std::size_t index = 0;  // telemetry frame number, from 0
  double t_s = 0;
  std::uint32_t id = 0;   // SAIL_FW_STATE 0x6F0, SAIL_FW_SPEED 0x6F1, SAIL_FW_ACCEL 0x6F2
};

struct ReplayResult {
  std::size_t recorded_frames = 0;   // ACC_CONTROL frames in the bus log
  std::size_t replayed_frames = 0;   // ACC_CONTROL frames the firmware produced
  std::size_t identical_frames = 0;  // same payload and same time (to the log's microsecond)
  // Same time within time_tolerance_s, every non-integrity signal within value_tolerance.
  std::size_t matching_frames = 0;
  double max_time_error_s = 0;       // over the common frames
  std::size_t inputs_frames = 0, inputs_sentences = 0, inputs_vsl = 0;
  std::vector<SignalError> signals;  // every ACC_CONTROL signal, in DBC order (integrity ones marked)
  std::optional<Divergence> first_divergence;
  std::optional<TelemetryDivergence> first_telemetry_divergence;  // the firmware's own state frames
  std::uint64_t bad_lines = 0;  // bus.log lines the reader could not read: inputs the replay lacks
  std::vector<std::pair<std::string, std::uint64_t>> firmware_counters;  // Counters::items() at the end
  // The same stream from every input the log holds: a log with unreadable lines is not exact.
  bool exact() const {
    return !first_divergence && recorded_frames == replayed_frames && recorded_frames > 0 && bad_lines == 0;
  }
};

// Throws std::runtime_error naming the file and line for unreadable inputs.
ReplayResult replay_firmware(const ReplayOptions& options);

}  // namespace sail::bench
