// The bench's 10 Hz time series rebuilt from a recorded bus (sail-bench report DIR), so a
// log from the real car, a processes/vm run or a lockstep run gets the same analysis.
//
// What comes from where:
//   bus (always)     v from SPEED (the car's speedometer, km/h -> m/s); v_gr, ramp, u_nom,
//                    u_safe, u_cmd, mode, gantry, in_corridor, cbf_active,
//                    controls_allowed and the mile marker from the firmware's telemetry
//                    frames SAIL_FW_STATE/SPEED/ACCEL (0x6F0-0x6F2, dbc/sail_firmware.dbc);
//                    u_cmd from ACC_CONTROL's ACCEL_CMD when the log has no telemetry;
//                    v_gr within half a bit (0.005 m/s) of a whole mph taken as that mph
//                    (the postings are whole mph; the bus rounds them to 0.01 m/s);
//                    driver_intervened from PCM_CRUISE (CRUISE_ACTIVE, GAS_RELEASED) and
//                    BRAKE_MODULE (BRAKE_PRESSED).
//   plant log        (sail-plant --log, when given) the ego's true speed v (in place of
//                    SPEED's 0.01 km/h), pilot speed, lead gap and speed, the
//                    true mile marker, collisions, and driver_intervened by the plant's
//                    own rule (driver has the car, or cruise not engaged), as lockstep.
// Without a plant log the lead gap, lead speed, time gap and pilot speed columns are empty:
// the bus carries the radar's view, not the truth, and no pilot car at all. Then the
// variability rows have no samples (their figures are null in report.json), safety has
// min_gap_m and min_time_gap_s null and counts no collision (the bus cannot show one);
// sail-bench report says so on stderr (FromLogStats::has_plant_log).
//
// Time: sample k is at t0 + k * 100 ms, holding the latest value of each signal at or
// before that instant (zero-order hold), so a sample sees the telemetry frame stamped at
// the same instant, as lockstep's samples see the firmware's state at the plant's step.
// t0 is the first frame's time unless given. A plant log's t_s counts from the plant's
// start, whose first frame (0.37 ms after its start) is the bus's first frame when the
// plant records the bus; rows are matched to samples by the nearest 100 ms.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sail/bench/analysis.hpp"
#include "sail/bench/report.hpp"
#include "sail/bench/timeseries.hpp"
#include "sail/can/frame.hpp"
#include "sail/vehicle_model/plant.hpp"
#include "sail/vehicle_model/plant_log.hpp"

namespace sail::bench {

// One line of sail-plant --log (10 Hz state CSV). Absent optionals are NaN.
struct PlantLogRow {
  double t_s = 0;
  double mile_marker = kNaN;
  double v_mps = kNaN;
  std::string cruise;  // off, main_on, engaged, faulted
  bool driver = false;
  double lead_gap_m = kNaN;
  double lead_speed_mps = kNaN;
  double pilot_v_mps = kNaN;
};

// The plant log's header and rows (sail-plant --log, lockstep's DIR/plant.csv), every number
// to its double's last digit, so `sail-bench report DIR` rebuilds a run's pilot, gap and
// variability figures exactly, whichever mode wrote it.
using vehicle_model::plant_log_header;
using vehicle_model::plant_log_line;
// Throws std::runtime_error "<source>:<line>: <what>" on a bad header or row.
std::vector<PlantLogRow> read_plant_log(std::istream& in, const std::string& source_name);

struct FromLogOptions {
  std::optional<std::int64_t> t0_ns;  // time zero; default the first frame's
  double sample_period_s = 0.1;
};

struct FromLogStats {
  std::uint64_t frames = 0;            // given to add()
  std::uint64_t speed_frames = 0;      // SPEED decoded
  std::uint64_t telemetry_frames = 0;  // SAIL_FW_* decoded
  std::uint64_t acc_frames = 0;        // ACC_CONTROL decoded
  std::uint64_t bad_checksum = 0;      // SPEED/telemetry/ACC_CONTROL frames ignored
  std::uint64_t bad_length = 0;        // frames of a message read, shorter than its DBC length: ignored
  std::uint64_t out_of_order = 0;      // frames older than the last sample (applied late)
  bool has_plant_log = false;
  std::int64_t t0_ns = 0;
  std::int64_t last_ns = 0;            // the last frame's time
};

// Streams frames (in time order, as a log holds them) into 10 Hz samples. Pure: no I/O,
// no clock; memory grows with the samples only, not with the frames. A frame more than
// kMaxLogGapS after the sample due next (a log whose first frame is stamped 0 and the
// rest at epoch seconds) is refused: std::invalid_argument "a gap of ... s ...", since
// the samples of such a gap would fill the memory.
inline constexpr double kMaxLogGapS = 3600.0;
class SampleBuilder {
 public:
  explicit SampleBuilder(FromLogOptions options = {});
  void add(const can::Frame& frame);
  // Samples up to the last frame's time, with the plant log's columns merged (null:
  // none). The builder is spent afterwards.
  std::vector<Sample> finish(const std::vector<PlantLogRow>* plant_log = nullptr);
  [[nodiscard]] const FromLogStats& stats() const noexcept { return stats_; }

 private:
  void emit_until(std::int64_t t_ns);
  FromLogOptions options_;
  FromLogStats stats_;
  std::vector<Sample> samples_;
  bool started_ = false;
  std::int64_t next_sample_ns_ = 0;
  std::int64_t period_ns_ = 100'000'000;
  // Latest decoded values.
  double v_ = kNaN, v_gr_ = kNaN, ramp_ = kNaN, u_nom_ = kNaN, u_safe_ = kNaN, u_cmd_ = kNaN;
  double acc_cmd_ = kNaN, mile_marker_ = kNaN;
  int gantry_ = kNoGantry;
  bool allowed_ = false, in_corridor_ = false, cbf_ = false, telemetry_seen_ = false;
  bool cruise_active_ = false, gas_pressed_ = false, brake_pressed_ = false;
  bool follows_vsl_ = true;  // SAIL_FW_STATE.WHY_SETPOINT: v_gr is a posted limit
};

// The samples of a frame sequence (convenience for tests and small logs).
std::vector<Sample> samples_from_frames(const std::vector<can::Frame>& frames,
                                        const std::vector<PlantLogRow>* plant_log = nullptr,
                                        const FromLogOptions& options = {}, FromLogStats* stats = nullptr);

// The corridor's gantries (the firmware's compiled-in table), for figures and analysis.
std::vector<Gantry> corridor_gantries();

// What a rebuilt report says about the run; what the log cannot say comes from here.
struct ReportFromLogOptions {
  std::string scenario;  // "" = the folder's name
  std::uint64_t seed = 0;
  std::string mode = "log";
  std::optional<double> wall_s;  // default: the log's span (a real-time recording)
  FromLogOptions from_log;
  AnalysisConfig analysis;
  std::string plant_log;  // "" = DIR/plant.csv when it exists; "none" = do not use one
  // Each line of bus.log the reader cannot read, as "FILE:LINE: why" (none: not shown).
  std::function<void(const std::string&)> warn;
};

struct ReportFromLog {
  RunInfo run;
  std::vector<Sample> samples;
  Analysis analysis;
  FromLogStats stats;
  std::string plant_log_path;  // the one used, "" when none
  std::vector<FeedPosting> postings;  // the analysis' (run.json's), for report.html
};

// What the analysis of a run knew beside its logs (the feed's postings, its scripted
// hazards, the firmware's gantry threshold and CBF gap, the car's lag): lockstep writes it
// into run.json as "analysis", so `sail-bench report DIR` of a lockstep folder rebuilds the
// same feed-start, hazard and CBF figures. gantry_mile_markers, segments and the tolerance
// are not in it (the corridor's table, the default thirds, report.json's tolerance).
nlohmann::json analysis_context_json(const AnalysisConfig& config);
// Sets those fields of `config` from such an object; throws std::invalid_argument naming
// `source` and the key on a bad one.
void apply_analysis_context(const nlohmann::json& context, AnalysisConfig& config, const std::string& source);

// The I/O wrapper: reads DIR/bus.log (candump -L, or any format can::open_log_reader
// detects: libpanda CSV, ASC) and the plant log, writes
// DIR/timeseries.csv, DIR/report.json and DIR/report.html. Throws std::runtime_error
// naming the file on unreadable input (bus.log with any line it cannot read, after each
// went to options.warn: "FILE: N unreadable lines (the first: FILE:LINE: why)"; a gap
// of more than kMaxLogGapS: "FILE:LINE: a gap of ...") and when the log has no SPEED
// frame at all.
ReportFromLog report_from_log_dir(const std::filesystem::path& dir, const ReportFromLogOptions& options = {});
// Its two halves: the report rebuilt from DIR's logs (nothing written; the same throws), and
// the files written from it (what sail-bench report does after checking that the rebuild
// keeps every figure DIR/report.json had: figures_lost in report.hpp).
ReportFromLog rebuild_report_from_log_dir(const std::filesystem::path& dir, const ReportFromLogOptions& options = {});
void write_report_from_log(const std::filesystem::path& dir, const ReportFromLog& report);

}  // namespace sail::bench
