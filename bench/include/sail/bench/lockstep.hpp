// Lockstep mode: the plant, the production firmware core and the VSL feed in one process
// on a simulated clock (ARCHITECTURE.md, "Buses, clocks and run modes"). Deterministic for
// a seed: the same options give the same frames, sentences, snapshots and samples.
//
// What crosses the boundaries is what crosses them on the bench:
//   plant -> firmware   the car's CAN frames (encoded through the project DBC) and NMEA
//                       sentences (RMC + GGA at 10 Hz), at their own timestamps;
//   firmware -> plant   ACC_CONTROL frames (and the firmware's telemetry frames on the bus);
//   traffic ops -> VSL  postings, into the feed's in-memory posting log;
//   VSL -> firmware     the snapshot, rebuilt every snapshot_period_s and serialised to
//                       JSON, answered to each fetch the firmware asks for after
//                       vsl_latency_s (304 when the firmware already has that snapshot).
// Order of events: before each firmware step at time d, every input stamped <= d has been
// delivered; the firmware's frames reach the plant at its next 10 ms step.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sail/bench/analysis.hpp"
#include "sail/bench/report.hpp"
#include "sail/bench/timeseries.hpp"
#include "sail/can/frame.hpp"
#include "sail/vehicle_model/scenario.hpp"

namespace sail::bench {

// 2021-11-16T11:30:00Z: 05:30 on a Tuesday in Nashville, the start of the paper's
// morning drives. Scenario time 0 is this instant on the bus, in NMEA and in the feed.
inline constexpr std::int64_t kDefaultEpochNs = 1'637'062'200LL * 1'000'000'000LL;

struct LockstepOptions {
  std::string scenario_path;           // scenario JSON (vehicle_model/scenarios/...)
  std::optional<std::uint64_t> seed;   // overrides the scenario's
  std::optional<double> duration_s;    // overrides the scenario's
  std::string params_path;             // "" = the scenario's params file
  // Coefficients set over that file, in order (vehicle_model::set_param: model domain checked).
  std::vector<std::pair<std::string, double>> set_params;
  // Values set over the scenario file before it is read (vehicle_model::ScenarioSet).
  std::vector<vehicle_model::ScenarioSet> set_scenario;
  std::string firmware_config_path;    // "" = the firmware's defaults
  std::string firmware_config_text;    // JSON, applied when no path is given (sweeps)
  double snapshot_period_s = 15.0;     // the feed rebuilds its snapshot this often
  double vsl_latency_s = 0.080;        // HTTP round trip of a fetch (LTE-like)
  std::int64_t epoch_ns = kDefaultEpochNs;
  std::string bus_name = "can0";       // interface name written in bus.log
  AnalysisConfig analysis;
};

// Where the recordings go; a null pointer records nothing of that kind.
struct LockstepRecorders {
  std::function<void(const can::Frame&)> bus;  // every frame on the bus, in time order
  std::ostream* gps = nullptr;                 // "(seconds) sentence" per line
  std::ostream* vsl = nullptr;                 // one JSON object per response (vsl.jsonl)
  // The plant's 10 Hz state in sail-plant --log's CSV (header first): plant.csv.
  std::ostream* plant = nullptr;
};

struct LockstepResult {
  RunInfo run;                   // wall_s left 0: the caller times the run
  std::vector<Sample> samples;   // 10 Hz
  Analysis analysis;
  AnalysisConfig analysis_config;  // what the analysis was given (run.json's "analysis")
  std::vector<Gantry> gantries;  // the corridor's, for the report figures
  std::string end_reason;        // the plant's: scenario done, collision, route end
  bool collision = false;
  std::uint64_t frames = 0;      // on the bus, both directions
  std::uint64_t acc_frames = 0;
  std::string firmware_config_json;  // the effective firmware config (FirmwareConfig::to_json)
  std::int64_t epoch_ns = 0;         // bus time of scenario time 0
  std::uint64_t vsl_fetches = 0, vsl_snapshots = 0, postings = 0, rejected_postings = 0;
  // The firmware's log lines (FirmwareOutputs::log: "t=12.340 state: ...") and its counters
  // at the end; the plant's cruise mode changes ("t=61.000 cruise: faulted (ACC_CONTROL
  // missing for 1 s)"). run_lockstep_to_dir writes them as firmware.log and cruise.log.
  std::vector<std::string> firmware_log;
  std::vector<std::pair<std::string, std::uint64_t>> firmware_counters;
  std::vector<std::string> cruise_log;
};

// Runs a scenario to its end. Throws std::runtime_error / std::invalid_argument with a
// message naming the file or key for bad scenarios, params or firmware configs.
LockstepResult run_lockstep(const LockstepOptions& options, const LockstepRecorders& recorders = {});

// The files of a run in `dir` (created): bus.log (candump -L), gps.nmea, vsl.jsonl,
// plant.csv (the plant's state, sail-plant --log's format: what `sail-bench report DIR`
// takes the pilot speed and the lead gap from), firmware.log, cruise.log, timeseries.csv, report.json, report.html, and run.json (epoch, seed, scenario, the
// effective firmware config: what `sail-bench replay` needs). Times the run for wall_s.
LockstepResult run_lockstep_to_dir(const LockstepOptions& options, const std::filesystem::path& dir);

// Writes report.json and report.html of a result into dir.
void write_reports(const LockstepResult& result, const std::filesystem::path& dir);
// DIR/firmware.log: what the firmware said on stderr in the car ("state: ...", "VSL fetch
// failing: ..."), then its counters; DIR/cruise.log: the plant's cruise modes, then how the
// run ended.
void write_run_logs(const LockstepResult& result, const std::filesystem::path& dir);

}  // namespace sail::bench
