// A scenario: everything a closed-loop run needs besides the controller, read from a
// JSON file (vehicle_model/scenarios/*.json). Unknown keys and bad values are errors
// that name the file and the key path ("i24_morning.json: traffic.vehicles: expected a
// whole number 0..500, got -3").
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace sail::vehicle_model {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct HeadProfile {
  enum class Kind { constant, waves, trace, file };
  Kind kind = Kind::waves;
  double free_speed_mps = 29.0576;  // 65 mph
  // waves: speed dips travelling upstream
  double amplitude_mps = 8.0;
  double wave_speed_mps = 5.0;      // upstream
  double wavelength_m = 2000.0;
  // trace/file: a path (relative to the scenario file's folder, or absolute)
  std::string file;
};

// Scripted traffic for safety tests (SI units). The lead (the vehicle directly ahead of
// the ego: the pilot, or the head when there are no others) cruises at speed_mps and,
// with a brake, brakes at decel_mps2 (< 0) from t_s down to to_speed_mps, then holds it.
struct LeadSpec {
  double speed_mps = -1;                // < 0: the start speed
  double gap_m = 0, gap_s = 0;          // start gap gap_m + gap_s * start speed; both 0: the traffic's own
  bool brake = false;
  double brake_t_s = 0, decel_mps2 = -3, to_speed_mps = 0;
};

// A vehicle inserted gap_m ahead of the ego at t_s, at the ego's speed + relative_speed_mps,
// holding that speed (vehicle_model::ScriptedCutIn).
struct CutInSpec {
  double t_s = 0, gap_m = 10, relative_speed_mps = 0;
};

struct TrafficSpec {
  HeadProfile head;
  int vehicles = 10;                 // followers between the head and the pilot
  std::string model = "idm";         // "idm" | "gunter"
  double driver_variation = 0.1;     // relative spread of driver parameters
  double cut_in_rate_per_min = 0.0;  // upper bound on cut-ins ahead of the ego
  bool pilot = true;                 // a human-driven pilot car directly ahead of the ego
  double initial_gap_s = 2.0;        // time gap vehicles start with
  // A gains file (vehicle_model::load_acc_gains, e.g. fitted by sail-calibrate fit-controller) for the
  // ACC drivers of model "gunter": beside the scenario, else from the repository root,
  // else in calibration/params/. "" = LinearParams' defaults.
  std::string acc_gains_file;
  std::optional<LeadSpec> lead;  // traffic.lead
  std::vector<CutInSpec> cut_ins;  // traffic.cut_ins
};

struct Posting {
  double t_s = 0;
  int gantry = 0;
  int mph = 70;
};

struct VslSpec {
  enum class Mode { rule, schedule, none };
  Mode mode = Mode::rule;
  std::vector<Posting> schedule;
};

struct Event {
  enum class Kind { main_on, main_off, set, resume, cancel, brake_tap, gas_override };
  Kind kind = Kind::set;
  double t_s = 0;
  double duration_s = 0;   // brake_tap, gas_override
  double pedal_pct = 0;    // gas_override
};

struct Fault {
  enum class Kind {
    frame_drop, frame_delay, frame_corrupt, frame_duplicate,  // CAN frames of one DBC message
    radar_outage, radar_ghost,                                 // the radar
    gps_outage, gps_jump,                                      // the GPS receiver
    vsl_down, vsl_slow, vsl_error, vsl_malformed,              // the VSL feed (lockstep's in-process feed)
    process_restart,  // processes mode: a program SIGKILLed at start_s and started again at end_s
  };
  Kind kind = Kind::frame_drop;
  std::string message;     // frame_*: a DBC message name
  double start_s = 0, end_s = 0;
  double probability = 1;  // frame_drop, frame_corrupt, frame_duplicate
  double delay_s = 0;      // frame_delay (default 0.1 s), vsl_slow (default 5 s: past the firmware's fetch timeout)
  // gps_jump: the reported position is moved this far (m) north and east of the truth.
  double jump_north_m = 0, jump_east_m = 0;
  // radar_ghost: a target that is not there, in the lane at this distance (m), moving at the
  // ego's speed plus rel_speed_mps, reported as the lead (DSU_CRUISE and a TRACK_A track).
  double ghost_distance_m = 0, ghost_rel_speed_mps = 0;
  int http_status = 500;   // vsl_error: the status every fetch gets
  std::string process;     // process_restart: "firmware" or "vsl"
};

// Which kinds a fault is (frame faults name a message; VSL faults act on the feed, not the plant).
bool is_frame_fault(Fault::Kind kind) noexcept;
bool is_vsl_fault(Fault::Kind kind) noexcept;
// The active fault of `kind` at scenario time t (start_s <= t < end_s), or null.
const Fault* active_fault(const std::vector<Fault>& faults, Fault::Kind kind, double t) noexcept;

struct SensorSpec {
  double gps_noise_m = 1.0;
  double radar_noise_m = 0.1;
  double radar_dropout = 0.0;  // probability per radar cycle
  double speed_noise_mps = 0.0;
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source;           // the file it was read from
  std::uint64_t seed = 1;
  double duration_s = 600;
  double start_mile_marker = 70.5;
  double start_speed_mps = 0;
  std::string params;           // params file ("" = the built-in defaults)
  TrafficSpec traffic;
  VslSpec vsl;
  std::vector<Event> events;
  std::vector<Fault> faults;
  SensorSpec sensors;
};

// A value set over a scenario file before it is read (sweeps' set_scenario): key is a
// path of object keys joined by '.', with [N] for an existing list element
// ("traffic.lead.decel_mps2", "vsl.schedule[3].mph"); missing objects on the way are
// created. The value is a JSON number (integer or not), boolean or string.
struct ScenarioSet {
  std::string key;
  std::variant<std::int64_t, double, bool, std::string> value;
};

// Reads and validates a scenario; throws ScenarioError naming the file and key (a bad set
// key: "<file>: set traffic.lead.x: ...").
Scenario load_scenario(const std::string& path, const std::vector<ScenarioSet>& sets = {});
Scenario parse_scenario(const std::string& json_text, const std::string& source, const std::vector<ScenarioSet>& sets = {});

// Where the shipped scenarios are (vehicle_model/scenarios).
std::string scenarios_dir();

// A scenario argument as the programs take it: a file that exists, else the name of a
// shipped scenario ("step_up" or "step_up.json" in scenarios_dir()). Throws ScenarioError
// "no scenario X (neither a file nor one of DIR: a, b, ...)".
std::string resolve_scenario_path(const std::string& arg);

}  // namespace sail::vehicle_model
