// sail-bench-codec: Google Benchmark figures for the pieces `sail-can decode` is made of.
//   BM_DecodeSignals         Codec::find + Codec::decode over RAV4 traffic (signals/s, frames/s)
//   BM_DecodedCsvWrite       the decoded wide-CSV writer (sail-can decode --format csv) to /dev/null
//   BM_EncodeAccControl      Codec::encode fast path (values by index) for ACC_CONTROL
//   BM_EncodeAccControlNamed Codec::encode by signal name, plus apply_checksum
//   BM_ApplyChecksum         apply_checksum on ACC_CONTROL
//   BM_ParseCandumpLine      open_log_reader over a candump -L file (frames/s, bytes/s)
//   BM_ParseCandumpLineText  parse_candump_line over in-memory lines
//   BM_ParseDbcProject       parse_dbc_file on dbc/toyota_rav4_tss2.dbc
//   BM_ParseDbc              parse_dbc_file on ../shared/data/dbc/opendbc/toyota_2017_ref_pt.dbc
//                            (registered only when the file is there)
//   BM_ParseDbcLongBU/N      parse_dbc_text on a BU_ line of N node names (time per name
//                            must stay flat from 10k to 200k: the parser is linear)
//   BM_ParseDbcManySignals/N parse_dbc_text on one multiplexed message of N signals, each
//                            with a CM_, a VAL_ and an SG_MUL_VAL_ line (linear likewise)
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "rav4_traffic.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/dbc.hpp"
#include "sail/can/integrity.hpp"
#include "sail/can/log.hpp"

namespace fs = std::filesystem;
using namespace sail;

namespace {

const std::string kProjectDbc = std::string(SAIL_SOURCE_DIR) + "/dbc/toyota_rav4_tss2.dbc";
const std::string kOpendbcRef = std::string(SAIL_SHARED_DIR) + "/data/dbc/opendbc/toyota_2017_ref_pt.dbc";

const can::Codec& codec() {
  static const can::Codec c(can::parse_dbc_file(kProjectDbc));
  return c;
}

// A slice of the traffic sail-bench-genlog writes (same model and seed): every
// message of the DBC in its real proportions.
const std::vector<can::Frame>& traffic_frames() {
  static const std::vector<can::Frame> frames = [] {
    bench::Rav4Traffic t(codec(), bench::TrafficOptions{});
    std::vector<can::Frame> v;
    v.reserve(8192);
    for (int i = 0; i < 8192; ++i) v.push_back(t.next());
    return v;
  }();
  return frames;
}

// A candump -L file of the same traffic, removed at exit.
struct TempLog {
  std::string path;
  std::size_t bytes = 0;
  std::size_t frames = 0;
  TempLog() {
    path = (fs::temp_directory_path() / ("sail-bench-codec-" + std::to_string(::getpid()) + ".log")).string();
    bench::Rav4Traffic t(codec(), bench::TrafficOptions{});
    auto w = can::open_log_writer(path, can::LogFormat::candump);
    frames = 100000;
    for (std::size_t i = 0; i < frames; ++i) w->write(t.next());
    w->close();
    bytes = static_cast<std::size_t>(fs::file_size(path));
  }
  ~TempLog() {
    std::error_code ec;
    fs::remove(path, ec);
  }
};
const TempLog& temp_log() {
  static const TempLog log;
  return log;
}

void BM_DecodeSignals(benchmark::State& state) {
  const can::Codec& c = codec();
  const auto& frames = traffic_frames();
  std::vector<double> values(256);
  std::vector<std::uint8_t> active(256);
  std::vector<std::int64_t> raws(256);
  std::uint64_t signals = 0, decoded = 0;
  for (auto _ : state) {
    for (const can::Frame& f : frames) {
      const can::CompiledMessage* m = c.find(f);
      if (!m) continue;
      if (c.decode(*m, f, values.data(), active.data(), raws.data()) != can::DecodeStatus::ok) continue;
      signals += m->size();
      ++decoded;
      benchmark::DoNotOptimize(values.data());
      benchmark::DoNotOptimize(raws.data());
    }
    benchmark::ClobberMemory();
  }
  if (decoded != frames.size() * static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("some frames did not decode");
  state.counters["signals/s"] = benchmark::Counter(static_cast<double>(signals), benchmark::Counter::kIsRate);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(decoded), benchmark::Counter::kIsRate);
  state.counters["signals/frame"] = static_cast<double>(signals) / static_cast<double>(decoded ? decoded : 1);
}
BENCHMARK(BM_DecodeSignals);

// Writes every frame through w in each iteration and reports frames/s.
void write_frames(benchmark::State& state, const std::vector<can::Frame>& frames, can::LogWriter& w) {
  std::uint64_t n = 0;
  for (auto _ : state) {
    for (const can::Frame& f : frames) w.write(f);
    n += frames.size();
  }
  w.close();
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}

void BM_DecodedCsvWrite(benchmark::State& state) {
  write_frames(state, traffic_frames(), *can::make_decoded_csv_writer("/dev/null", codec()));
}
BENCHMARK(BM_DecodedCsvWrite);

// Writing a candump -L log (what sail-can record and the bench's bus.log do per frame):
// timestamps on the bus epoch, so every line carries ten digits of seconds.
void BM_CandumpWrite(benchmark::State& state) {
  std::vector<can::Frame> frames = traffic_frames();
  for (auto& f : frames) f.t_ns += 1'637'062'200LL * 1'000'000'000LL;
  write_frames(state, frames, *can::open_log_writer("/dev/null", can::LogFormat::candump));
}
BENCHMARK(BM_CandumpWrite);

const can::CompiledMessage& acc_control() {
  const can::CompiledMessage* m = codec().find("ACC_CONTROL");
  if (!m) throw std::runtime_error("ACC_CONTROL is not in " + kProjectDbc);
  return *m;
}

void BM_EncodeAccControl(benchmark::State& state) {
  const can::Codec& c = codec();
  const can::CompiledMessage& m = acc_control();
  std::vector<double> values(m.size(), 0.0);
  int accel = m.index_of("ACCEL_CMD");
  int permit = m.index_of("PERMIT_BRAKING");
  int type = m.index_of("ACC_TYPE");
  if (permit >= 0) values[static_cast<std::size_t>(permit)] = 1;
  if (type >= 0) values[static_cast<std::size_t>(type)] = 1;
  can::Frame f;
  double a = -3.5;
  for (auto _ : state) {
    if (accel >= 0) values[static_cast<std::size_t>(accel)] = a;
    a = a < 2.0 ? a + 0.001 : -3.5;
    benchmark::DoNotOptimize(c.encode(m, values.data(), f));
    benchmark::DoNotOptimize(f.data.data());
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EncodeAccControl);

void BM_EncodeAccControlNamed(benchmark::State& state) {
  const can::Codec& c = codec();
  const can::CompiledMessage& m = acc_control();
  std::map<std::string, can::SignalInput> in{
      {"ACCEL_CMD", -1.25}, {"PERMIT_BRAKING", 1.0}, {"ACC_TYPE", std::string("ok")}, {"RELEASE_STANDSTILL", 0.0}};
  for (auto _ : state) {
    can::EncodeResult r = c.encode(m, in);
    can::apply_checksum(r.frame, m);
    benchmark::DoNotOptimize(r.frame.data.data());
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EncodeAccControlNamed);

void BM_ApplyChecksum(benchmark::State& state) {
  const can::CompiledMessage& m = acc_control();
  std::vector<double> values(m.size(), 0.5);
  can::Frame f;
  codec().encode(m, values.data(), f);
  for (auto _ : state) {
    can::apply_checksum(f, m);
    benchmark::DoNotOptimize(f.data.data());
  }
}
BENCHMARK(BM_ApplyChecksum);

void BM_ParseCandumpLine(benchmark::State& state) {
  const TempLog& log = temp_log();
  can::LogReadOptions opts;
  opts.strict = true;
  opts.format = can::LogFormat::candump;
  std::uint64_t frames = 0;
  for (auto _ : state) {
    auto r = can::open_log_reader(log.path, opts);
    while (auto f = r->next()) {
      benchmark::DoNotOptimize(f->data.data());
      ++frames;
    }
  }
  if (frames != log.frames * static_cast<std::uint64_t>(state.iterations())) state.SkipWithError("frame count differs");
  state.SetBytesProcessed(static_cast<std::int64_t>(log.bytes) * state.iterations());
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ParseCandumpLine)->Unit(benchmark::kMillisecond);

void BM_ParseCandumpLineText(benchmark::State& state) {
  std::vector<std::string> lines;
  for (const can::Frame& f : traffic_frames()) lines.push_back(can::format_candump_line(f));
  std::uint64_t frames = 0;
  for (auto _ : state) {
    for (const auto& l : lines) {
      auto f = can::parse_candump_line(l);
      benchmark::DoNotOptimize(f);
      frames += f.has_value();
    }
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ParseCandumpLineText);

void parse_dbc(benchmark::State& state, const std::string& path) {
  std::size_t messages = 0;
  for (auto _ : state) {
    can::Database db = can::parse_dbc_file(path);
    messages = db.messages.size();
    benchmark::DoNotOptimize(db.messages.data());
  }
  state.counters["messages"] = static_cast<double>(messages);
  state.SetBytesProcessed(static_cast<std::int64_t>(fs::file_size(path)) * state.iterations());
}

void BM_ParseDbcProject(benchmark::State& state) { parse_dbc(state, kProjectDbc); }
BENCHMARK(BM_ParseDbcProject)->Unit(benchmark::kMicrosecond);

void parse_dbc_text_items(benchmark::State& state, const std::string& text, std::int64_t items) {
  for (auto _ : state) {
    can::Database db = can::parse_dbc_text(text, "bench.dbc");
    benchmark::DoNotOptimize(db.nodes.data());
    benchmark::DoNotOptimize(db.messages.data());
  }
  state.SetItemsProcessed(items * state.iterations());
  state.SetBytesProcessed(static_cast<std::int64_t>(text.size()) * state.iterations());
}

void BM_ParseDbcLongBU(benchmark::State& state) {
  const auto n = state.range(0);
  std::string text = "BU_:";
  for (std::int64_t i = 0; i < n; ++i) text += " NODE_" + std::to_string(i);
  text += "\n";
  parse_dbc_text_items(state, text, n);
}
BENCHMARK(BM_ParseDbcLongBU)->Arg(10'000)->Arg(40'000)->Arg(200'000)->Unit(benchmark::kMillisecond);

void BM_ParseDbcManySignals(benchmark::State& state) {
  const auto n = state.range(0);
  std::string text = "BU_: X\nBO_ 100 M: 64 X\n SG_ S M : 0|8@1+ (1,0) [0|0] \"\" X\n";
  for (std::int64_t i = 0; i < n; ++i)
    text += " SG_ SIG_" + std::to_string(i) + " m" + std::to_string(i % 256) + " : 8|16@1+ (1,0) [0|0] \"\" X\n";
  for (std::int64_t i = 0; i < n; ++i) text += "CM_ SG_ 100 SIG_" + std::to_string(i) + " \"c\";\n";
  for (std::int64_t i = 0; i < n; ++i) text += "VAL_ 100 SIG_" + std::to_string(i) + " 1 \"one\" 0 \"zero\";\n";
  for (std::int64_t i = 0; i < n; ++i)
    text += "SG_MUL_VAL_ 100 SIG_" + std::to_string(i) + " S " + std::to_string(i % 256) + "-" + std::to_string(i % 256) + ";\n";
  parse_dbc_text_items(state, text, n);
}
BENCHMARK(BM_ParseDbcManySignals)->Arg(2'000)->Arg(8'000)->Arg(40'000)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  if (fs::exists(kOpendbcRef))
    benchmark::RegisterBenchmark("BM_ParseDbc", [](benchmark::State& s) { parse_dbc(s, kOpendbcRef); })
        ->Unit(benchmark::kMicrosecond);
  else
    std::fprintf(stderr, "sail-bench-codec: %s is absent; BM_ParseDbc is not run\n", kOpendbcRef.c_str());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
