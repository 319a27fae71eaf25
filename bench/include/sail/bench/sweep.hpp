// Sweeps: a matrix of scenarios x seeds x variations (firmware config and/or vehicle
// params) run in lockstep on a local thread pool, sharded so any batch scheduler (GNU
// parallel, Slurm array jobs, Kubernetes indexed jobs) can split a large sweep across
// machines, and merged back into one table.
//
// Matrix file (JSON):
//   {"scenarios": ["step_up", "i24_morning", "my/own.json"],
//    "seeds": [1, 2, 3]                 (or {"from": 1, "count": 20}; default: each scenario's own)
//    "variations": [                    (default: one, "default")
//      {"name": "kp_0.8"},
//      {"name": "kp_1.0", "firmware": {"nominal": {"k_p_per_s": 1.0}}},
//      {"name": "heavy", "params": "heavy_rav4.json"},  (relative to the matrix file)
//      {"name": "slow_pt", "set_params": {"powertrain_tau_s": 2.0}}  (over the params file)
//      {"name": "hard", "scenarios": ["my/own.json"],        (only with these of the scenarios)
//       "set_scenario": {"traffic.lead.brake.decel_mps2": -6, "start.speed_mps": 25}},
//      {"name": "brake", "grid": {"set_scenario": {"traffic.lead.brake.decel_mps2": [-1, -3.5, -8],
//                                                  "start.speed_mps": [10, 35]},
//                                 "set_params": {"brake_tau_s": [0.3, 0.6]}}}
//    ]}
// set_scenario sets values over the scenario file before it is read
// (vehicle_model::ScenarioSet: dotted keys, [N] for a list element; the scenario's own
// checks apply, so a bad key or value stops the sweep before any job runs). grid expands
// one variation into the product of its lists (every set_scenario and set_params key,
// over the variation's fixed set_scenario/set_params), named
// <name>_<last key part>=<value>_..., e.g. brake_decel_mps2=-1_speed_mps=10_brake_tau_s=0.3.
// Jobs are numbered in the order scenario, variation, seed; shard i/n runs the jobs whose
// number modulo n is i.
//
// Each row carries the safety figures (analysis.hpp Safety): the smallest gap, how deep
// and how long the CBF's gap t_min v + s_min (the job's firmware config) was violated,
// and for a scenario with scripted hazards (traffic.lead.brake, traffic.cut_ins) whether
// braking at -3.5 m/s^2 after the car's lag (dead time + brake delay + brake lag of the
// job's params) from the state at the hazard avoids a collision. summarise_safety()
// turns the rows into the bound: the worst violation over the avoidable runs, and every
// collision in an avoidable run as a failure.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sail/vehicle_model/scenario.hpp"

namespace sail::bench {

inline constexpr double kNaNSweep = std::numeric_limits<double>::quiet_NaN();

struct SweepVariation {
  std::string name = "default";
  std::string firmware_config_text;  // JSON, "" = defaults
  std::string params_path;           // "" = the scenario's
  std::vector<std::pair<std::string, double>> set_params;  // over that file (vehicle_model::set_param)
  std::vector<vehicle_model::ScenarioSet> set_scenario;    // over the scenario file
  std::vector<std::string> scenarios;  // runs with these of the matrix's scenarios only; empty: all
};

struct SweepJob {
  std::size_t index = 0;
  std::string scenario;  // name or path as given
  std::string scenario_path;
  std::optional<std::uint64_t> seed;
  SweepVariation variation;
};

// Throws std::invalid_argument naming the key ("matrix.json: seeds[2]: expected an
// integer >= 0").
std::vector<SweepJob> parse_matrix(const std::string& json_text, const std::filesystem::path& matrix_path,
                                   const std::function<std::string(const std::string&)>& resolve_scenario);

struct Shard {
  std::size_t index = 0, count = 1;
};
// "2/8" -> {2, 8}; throws std::invalid_argument for "8/8", "x", "1/0".
Shard parse_shard(const std::string& text);

// One row of sweep.csv.
struct SweepRow {
  std::size_t job = 0;
  std::string scenario, variation;
  std::uint64_t seed = 0;
  int rise_count = 0, fall_count = 0;
  double rise_mean_s = 0, fall_mean_s = 0;  // NaN when no counted event
  int collisions = 0;
  double min_time_gap_s = 0, compliance = 0, simulated_s = 0;
  // Safety (analysis.hpp Safety): NaN when the job failed (min_gap_m also without a lead)
  double min_gap_m = 0, cbf_violation_max_m = 0, cbf_violation_max_fraction = 0, cbf_violation_s = 0;
  int hazards = 0;
  double hazard_v_mps = 0, hazard_gap_m = 0;  // the state the manoeuvre starts from (NaN without a hazard)
  double avoid_min_gap_m = 0;  // NaN without a hazard
  bool avoidable = true;
  double wall_s = 0;
  std::string error;  // a job that failed says why; its figures are NaN
};

// The safety bound of a sweep's rows: over the jobs that ran and whose collisions were
// avoidable (no hazard, or the reference manoeuvre avoids it), the deepest and longest
// violation of the CBF's gap; every collision in such a job is a failure.
struct SafetyBound {
  std::string scenario;  // "" for the whole sweep
  int avoidable_runs = 0;
  double worst_depth_m = 0, worst_depth_fraction = 0, worst_duration_s = 0;
  std::optional<std::size_t> worst_depth_job, worst_fraction_job, worst_duration_job;
};
struct SafetySummary {
  int runs = 0, errors = 0, with_hazard = 0, unavoidable = 0;
  int collisions_avoidable = 0, collisions_unavoidable = 0;
  double min_gap_m = kNaNSweep;
  SafetyBound bound;                     // over every avoidable run
  std::vector<SafetyBound> by_scenario;  // the same per scenario, in the rows' order
  std::vector<std::size_t> failures;     // jobs: a collision that braking could have avoided
};
SafetySummary summarise_safety(const std::vector<SweepRow>& rows);
// The summary as text (several lines) and as JSON text (OUT/safety.json).
std::string safety_summary_text(const SafetySummary& s, const std::vector<SweepRow>& rows);
std::string safety_summary_json(const SafetySummary& s, const std::vector<SweepRow>& rows);

std::string sweep_csv_header();
std::string sweep_csv_line(const SweepRow& r);
// Reads a sweep.csv back; throws std::runtime_error "<path>:<line>: ..." on a bad line.
std::vector<SweepRow> read_sweep_csv(const std::filesystem::path& path);

// Runs the shard's jobs on `jobs` threads; each job writes its report.json (and, with
// record, every lockstep output) into out/<scenario>/<variation>/seed-<N>/, and the rows
// go to out/sweep.csv (sorted by job number). Returns the rows. `on_done` (when set) is
// called after each job with the number done and the shard's total, one call at a time
// (from the worker threads, under a lock): the progress line on a terminal.
std::vector<SweepRow> run_sweep(const std::vector<SweepJob>& all_jobs, const Shard& shard, unsigned jobs,
                                const std::filesystem::path& out, bool record,
                                const std::function<void(std::size_t done, std::size_t total)>& on_done = {});

}  // namespace sail::bench
