// The fault matrix (bench/faults/matrix.json, format sail.fault_matrix/1): scenario
// variants that inject faults alone and in pairs into one short base scenario, each with
// its expected behaviour written next to it, run in lockstep and checked from the run's
// outputs (the firmware's log lines and counters, the plant's cruise log, the 10 Hz
// samples):
//
//   {"format": "sail.fault_matrix/1", "settle_s": 15,
//    "base": {...a scenario without "faults"...},
//    "entries": [{"name": "vsl_down",
//                 "faults": [{"kind": "vsl_down", "start_s": 30, "end_s": 60}],
//                 "events": [...],                 optional: replaces the base's events
//                 "expected": "what must happen, in words",
//                 "expect": {"states": ["active vsl_stale fetch_failures"],
//                            "only_states": [...], "final_state": "active vsl fresh",
//                            "log": ["VSL fetch failing: connection refused"],
//                            "cruise_log": ["cruise: faulted (ACC_CONTROL missing for 1 s)"],
//                            "counters_min": {"bad_checksum": 1}, "cbf": true}}]}
//
// A state is the firmware's "state:" log line's three words (engagement, setpoint source,
// VSL status). "states" must each be entered inside the fault window (the first fault's
// start to the last one's end + settle_s); "only_states": no other state is entered in
// it; "final_state": the state at the end of the run (the recovery); "log"/"cruise_log":
// substrings of a line logged inside the window; "counters_min": firmware counters at
// least this; "cbf": the CBF was active inside the window. Every entry is also held to
// the invariants: no collision, the run reaches its end, and the ramp's setpoint never
// moves faster than the firmware config's ramp rates while controls are allowed.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace sail::bench {

struct FaultCheck {
  std::string name;
  std::string faults;    // the kinds, e.g. "vsl_down + gps_outage"
  std::string expected;  // the entry's words and its expected states and lines
  std::string observed;  // what the run showed
  std::vector<std::string> failures;  // empty: the entry passed
  double wall_s = 0;
};

// Reads a matrix; throws std::invalid_argument naming the file and key for a bad one.
// Runs every entry (or those named in `only`) in lockstep; the scenario variants and each
// run's firmware.log and cruise.log go into out/<name>/.
std::vector<FaultCheck> run_fault_matrix(const std::filesystem::path& matrix, const std::filesystem::path& out,
                                         const std::vector<std::string>& only = {});

// The table: | fault | expected | observed | result |, one row per check (Markdown).
std::string fault_table_markdown(const std::vector<FaultCheck>& checks);

}  // namespace sail::bench
