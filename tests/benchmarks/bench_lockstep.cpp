// The closed loop in lockstep: plant + firmware core + VSL feed, frames through the DBC
// codec and snapshots through JSON. x_real_time = simulated seconds per wall second
// (target: 10,000 for i24_morning on one core). BM_Sweep/threads runs the same four
// jobs on 1 or 2 threads: jobs_per_s of the two gives the scaling (target 1.8x).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <sstream>

#include "sail/bench/lockstep.hpp"
#include "sail/bench/sweep.hpp"
#include "sail/vehicle_model/scenario.hpp"

using namespace sail;

namespace {

std::string scenario(const char* name) { return vehicle_model::scenarios_dir() + "/" + name + ".json"; }

void BM_Lockstep(benchmark::State& state) {
  bench::LockstepOptions o;
  o.scenario_path = scenario("i24_morning");
  if (state.range(0) > 0) o.duration_s = static_cast<double>(state.range(0));
  double simulated = 0;
  for (auto _ : state) simulated += bench::run_lockstep(o).run.simulated_s;
  state.counters["x_real_time"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
// 0: the whole scenario (1,500 s); 60: the ctest smoke run.
BENCHMARK(BM_Lockstep)->Arg(0)->Arg(60)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LockstepRecorded(benchmark::State& state) {
  bench::LockstepOptions o;
  o.scenario_path = scenario("i24_morning");
  double simulated = 0;
  std::uint64_t frames = 0;
  for (auto _ : state) {
    std::ostringstream gps, vsl;
    bench::LockstepRecorders rec;
    rec.bus = [&](const can::Frame&) { ++frames; };  // the bus stream without the file
    rec.gps = &gps;
    rec.vsl = &vsl;
    simulated += bench::run_lockstep(o, rec).run.simulated_s;
  }
  state.counters["x_real_time"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LockstepRecorded)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Sweep(benchmark::State& state) {
  std::vector<bench::SweepJob> jobs;
  for (std::size_t k = 0; k < 4; ++k)
    jobs.push_back(bench::SweepJob{k, "step_up", scenario("step_up"), k + 1, {}});
  const auto out = std::filesystem::temp_directory_path() / "sail-bench-lockstep-sweep";
  for (auto _ : state) bench::run_sweep(jobs, bench::Shard{}, static_cast<unsigned>(state.range(0)), out, false);
  std::filesystem::remove_all(out);
  state.counters["jobs_per_s"] = benchmark::Counter(4.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Sweep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
