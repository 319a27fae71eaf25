// sail-can gen: DBC messages at their cycle times, to a bus in real time or to a log in
// simulated time.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"
#include "sail/cli/signals.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

namespace {

// A cycle below 1 us would schedule faster than the nanosecond clock can step (0, NaN
// and negative never advance it: gen would loop forever); above a day the nanosecond
// period no longer fits the schedule's int64 arithmetic safely.
constexpr double kMinCycleMs = 1e-3, kMaxCycleMs = 86'400'000.0;

bool cycle_in_range(double ms) { return std::isfinite(ms) && ms >= kMinCycleMs && ms <= kMaxCycleMs; }

std::string cycle_range_text() { return "expected 0.001 (1 us) to 86400000 (1 day) ms"; }

}  // namespace

int run_gen(const GenArgs& a) {
  if (!cycle_in_range(a.default_cycle_ms))
    throw UsageError("--default-cycle-ms: " + format_number(a.default_cycle_ms) + " is out of range: " +
                     cycle_range_text());
  if (!std::isfinite(a.duration) || a.duration < 0 || a.duration > kMaxDurationS)
    throw UsageError("--duration: " + format_number(a.duration) + " is out of range: expected 0 to " +
                     format_number(kMaxDurationS) + " s");
  Codec codec(load_dbcs(a.dbcs, a.strict));
  std::string scheme = a.checksum == "none" ? "" : a.checksum;
  if (!scheme.empty() && !ChecksumRegistry::builtin().find(scheme))
    throw UsageError("--checksum: unknown scheme '" + a.checksum + "' (known: toyota, none)");
  // --set MESSAGE.SIGNAL=VALUE (a number or a choice label).
  std::map<std::string, std::map<std::string, SignalInput>> fixed;
  for (const auto& s : a.sets) {
    auto eq = s.find('='), dot = s.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq)
      throw UsageError("--set expects MESSAGE.SIGNAL=VALUE, got '" + s + "'");
    std::string msg = s.substr(0, dot), sig = s.substr(dot + 1, eq - dot - 1), val = s.substr(eq + 1);
    const CompiledMessage* m = codec.find(msg);
    if (!m) throw UsageError("--set: no message " + msg + " in " + dbc_names(a.dbcs));
    if (m->index_of(sig) < 0) throw UsageError("--set: message " + msg + " has no signal " + sig);
    char* end = nullptr;
    double d = std::strtod(val.c_str(), &end);
    if (end && *end == '\0' && !val.empty()) fixed[msg][sig] = d;
    else fixed[msg][sig] = val;
  }
  struct Scheduled {
    const CompiledMessage* m;
    std::int64_t period_ns;
    std::int64_t next_ns;
    std::uint64_t counter = 0;
  };
  std::vector<Scheduled> plan;
  std::set<std::string> only(a.messages.begin(), a.messages.end());
  for (const auto& n : only)
    if (!codec.find(n)) throw UsageError("--messages: no message named " + n + " in " + dbc_names(a.dbcs));
  // Either a live bus in real time, or a log file written in simulated time (no sleeping).
  if (a.bus.empty() == a.output.empty()) throw UsageError("give exactly one of --bus URI or -o FILE");
  if (!a.output.empty() && a.duration <= 0 && a.count == 0) throw UsageError("-o needs --duration or --count");
  std::unique_ptr<Bus> bus;
  std::unique_ptr<LogWriter> writer;
  SimClock sim_clock(1436509052LL * 1000000000LL);
  if (!a.output.empty()) {
    auto fmt = format_from_extension(a.output).value_or(LogFormat::candump);
    if (fmt == LogFormat::csv) fmt = LogFormat::libpanda;
    writer = open_log_writer(a.output, fmt);
  } else {
    bus = open_bus(a.bus);
  }
  sail::cli::stop_on_signals();
  Clock& clock = bus ? bus->clock() : static_cast<Clock&>(sim_clock);
  std::int64_t start = clock.now_ns();
  for (const auto& m : codec.messages()) {
    if (!only.empty() && !only.count(m.message->name)) continue;
    double cycle_ms = m.message->cycle_time_s ? *m.message->cycle_time_s * 1e3 : a.default_cycle_ms;
    if (!cycle_in_range(cycle_ms))
      throw std::runtime_error(m.message->where.file + ": message " + m.message->name + ": GenMsgCycleTime " +
                               format_number(cycle_ms) + " ms is out of range: " + cycle_range_text());
    plan.push_back({&m, static_cast<std::int64_t>(cycle_ms * 1e6), start, 0});
  }
  if (plan.empty()) throw UsageError("no messages to generate");
  std::mt19937_64 rng(a.seed);
  std::uint64_t sent = 0;
  std::int64_t end = a.duration > 0 ? start + static_cast<std::int64_t>(a.duration * 1e9) : 0;
  while (!sail::cli::stop_requested() && (a.count == 0 || sent < a.count)) {
    auto next = std::min_element(plan.begin(), plan.end(), [](const auto& x, const auto& y) { return x.next_ns < y.next_ns; });
    if (end && next->next_ns >= end) break;
    clock.sleep_until(next->next_ns);
    const CompiledMessage& m = *next->m;
    std::map<std::string, SignalInput> values;
    auto fit = fixed.find(m.message->name);
    for (std::size_t i = 0; i < m.size(); ++i) {
      const Signal& s = m.signal(i);
      if (fit != fixed.end() && fit->second.count(s.name)) continue;
      if (s.name == "COUNTER") {
        values[s.name] = static_cast<double>(next->counter & m.plans[i].mask);
        continue;
      }
      double lo = s.minimum, hi = s.maximum;
      if (!(lo < hi)) {  // no range given: the raw field's range
        double rlo = s.is_signed ? -std::ldexp(1.0, static_cast<int>(s.length) - 1) : 0;
        double rhi = s.is_signed ? std::ldexp(1.0, static_cast<int>(s.length) - 1) - 1 : std::ldexp(1.0, static_cast<int>(s.length)) - 1;
        lo = rlo * s.factor + s.offset;
        hi = rhi * s.factor + s.offset;
        if (lo > hi) std::swap(lo, hi);
      }
      values[s.name] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    if (fit != fixed.end())
      for (const auto& [k, v] : fit->second) values[k] = v;
    Frame f = codec.encode(m, values).frame;
    if (!scheme.empty() || checksum_scheme_for(*m.message, "") != "") apply_checksum(f, m, scheme);
    if (writer) {
      f.t_ns = clock.now_ns();
      f.bus = BusName(a.output_bus);
      writer->write(f);
    } else {
      bus->send(f);
    }
    ++sent;
    ++next->counter;
    next->next_ns += next->period_ns;
  }
  if (writer) writer->close();
  std::fprintf(stderr, "sail-can: generated %llu frames to %s\n", static_cast<unsigned long long>(sent),
               writer ? a.output.c_str() : a.bus.c_str());
  return 0;
}

}  // namespace sail::can_tool
