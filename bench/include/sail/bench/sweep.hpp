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
//    ]}
// Jobs are numbered in the order scenario, variation, seed; shard i/n runs the jobs whose
// number modulo n is i.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sail::bench {

struct SweepVariation {
  std::string name = "default";
  std::string firmware_config_text;  // JSON, "" = defaults
  std::string params_path;           // "" = the scenario's
  std::vector<std::pair<std::string, double>> set_params;  // over that file (vehicle_model::set_param)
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
  double min_time_gap_s = 0, compliance = 0, simulated_s = 0, wall_s = 0;
  std::string error;  // a job that failed says why; its figures are NaN
};

std::string sweep_csv_header();
std::string sweep_csv_line(const SweepRow& r);
// Reads a sweep.csv back; throws std::runtime_error "<path>:<line>: ..." on a bad line.
std::vector<SweepRow> read_sweep_csv(const std::filesystem::path& path);

// Runs the shard's jobs on `jobs` threads; each job writes its report.json (and, with
// record, every lockstep output) into out/<scenario>/<variation>/seed-<N>/, and the rows
// go to out/sweep.csv (sorted by job number). Returns the rows.
std::vector<SweepRow> run_sweep(const std::vector<SweepJob>& all_jobs, const Shard& shard, unsigned jobs,
                                const std::filesystem::path& out, bool record);

}  // namespace sail::bench
