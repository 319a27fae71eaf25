// The plant without a controller: dynamics, traffic, traffic operations, radar, GPS and
// every CAN frame encoded through the DBC codec, for i24_morning.json. The counter
// x_real_time is simulated seconds per wall second (target: 20,000 on one core).
#include <benchmark/benchmark.h>

#include "sail/vehicle_model/plant.hpp"

using namespace sail::vehicle_model;

namespace {

void BM_PlantI24Morning(benchmark::State& state) {
  Scenario sc = load_scenario(scenarios_dir() + "/i24_morning.json");
  sc.duration_s = static_cast<double>(state.range(0));
  Route route = default_route();
  VehicleParams params = params_for(sc);
  double simulated = 0;
  std::size_t frames = 0;
  for (auto _ : state) {
    Plant plant(sc, params, route);
    while (plant.end() == PlantEnd::running) frames += plant.step().frames.size();
    simulated += plant.time_s();
  }
  state.counters["x_real_time"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
// 300 s and 1200 s: the rate (and memory, see compare) must not depend on the duration.
BENCHMARK(BM_PlantI24Morning)->Arg(300)->Arg(1200)->Unit(benchmark::kMillisecond);

void BM_PlantStepOnly(benchmark::State& state) {
  Scenario sc = load_scenario(scenarios_dir() + "/i24_morning.json");
  sc.duration_s = 86400;
  Plant plant(sc, params_for(sc), default_route());
  for (auto _ : state) benchmark::DoNotOptimize(plant.step().frames.size());
  state.counters["x_real_time"] = benchmark::Counter(static_cast<double>(state.iterations()) * Plant::kStepS, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PlantStepOnly);

}  // namespace

BENCHMARK_MAIN();
