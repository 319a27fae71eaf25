// The VSL feed's snapshot build: 67 gantries (the project's corridor table) and 100,000
// postings spread over 48 h, so about half fall inside the 24 h window (target: a build
// under 20 ms). Measured in the pure core (the lockstep bench's path), from the SQLite
// store (the server's path), and with serialisation and gzip (a whole server rebuild).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "sail/vsl/snapshot.hpp"
#include "sail/vsl/store.hpp"

using namespace sail::vsl;

namespace {

constexpr std::int64_t kS = kNsPerSecond;
constexpr std::int64_t kNow = 1797066000 * kS;  // 2026-12-12T09:00:00Z
constexpr int kPostings = 100'000;

std::vector<Gantry> corridor() {
  std::ifstream in(std::string(SAIL_SOURCE_DIR) + "/corridor/data/i24_corridor.json");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_corridor_json(ss.str());
}

std::vector<Posting> random_postings(const std::vector<Gantry>& g) {
  std::mt19937_64 rng(24);
  std::vector<Posting> out;
  out.reserve(kPostings);
  for (int i = 0; i < kPostings; ++i) {
    std::int64_t t = kNow - static_cast<std::int64_t>(rng() % (48 * 3600)) * kS;
    out.push_back({i + 1, g[rng() % g.size()].id, 30 + 5 * static_cast<int>(rng() % 9), t, "bench", ""});
  }
  return out;
}

void BM_SnapshotCore(benchmark::State& state) {
  auto g = corridor();
  PostingIndex idx;
  for (const auto& p : random_postings(g)) idx.add(p);
  for (auto _ : state) benchmark::DoNotOptimize(build_snapshot(g, idx, kNow));
  state.counters["gantries"] = static_cast<double>(g.size());
  state.counters["postings"] = static_cast<double>(idx.size());
}
BENCHMARK(BM_SnapshotCore)->Unit(benchmark::kMicrosecond);

// Index built from scratch each time too: what a caller with only a posting list pays.
void BM_SnapshotCoreWithIndex(benchmark::State& state) {
  auto g = corridor();
  auto postings = random_postings(g);
  for (auto _ : state) {
    PostingIndex idx(postings);
    benchmark::DoNotOptimize(build_snapshot(g, idx, kNow));
  }
}
BENCHMARK(BM_SnapshotCoreWithIndex)->Unit(benchmark::kMillisecond);

struct StoreFixture {
  std::string dir, path;
  std::unique_ptr<Store> store;
  StoreFixture() {
    char tmpl[] = "/tmp/sail-bench-vsl-XXXXXX";
    dir = mkdtemp(tmpl);
    path = dir + "/vsl.db";
    store = std::make_unique<Store>(path, StoreOptions{true, 5000});
    auto g = corridor();
    store->upsert_gantries(g);
    store->import_postings(random_postings(g));
  }
  ~StoreFixture() {
    store.reset();
    std::filesystem::remove_all(dir);
  }
};

void BM_SnapshotFromStore(benchmark::State& state) {
  StoreFixture f;
  for (auto _ : state) benchmark::DoNotOptimize(f.store->snapshot(kNow));
  state.counters["postings"] = static_cast<double>(f.store->posting_count());
}
BENCHMARK(BM_SnapshotFromStore)->Unit(benchmark::kMillisecond);

void BM_SnapshotFromStoreToJson(benchmark::State& state) {
  StoreFixture f;
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string j = to_json(f.store->snapshot(kNow));
    bytes = j.size();
    benchmark::DoNotOptimize(j);
  }
  state.counters["json_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_SnapshotFromStoreToJson)->Unit(benchmark::kMillisecond);

void BM_ToJson(benchmark::State& state) {
  auto g = corridor();
  PostingIndex idx;
  for (const auto& p : random_postings(g)) idx.add(p);
  Snapshot s = build_snapshot(g, idx, kNow);
  for (auto _ : state) benchmark::DoNotOptimize(to_json(s));
}
BENCHMARK(BM_ToJson)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
