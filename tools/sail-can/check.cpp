// sail-can check: per message counts, rates, jitter and integrity failures of a log.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

int run_check(const CheckArgs& a) {
  Codec codec(load_dbc(a.dbc, a.strict));
  MessageMonitor::Options mo;
  mo.default_checksum = a.checksum == "none" ? "" : a.checksum;
  if (!mo.default_checksum.empty() && !ChecksumRegistry::builtin().find(mo.default_checksum))
    throw UsageError("--checksum: unknown scheme '" + a.checksum + "' (known: toyota, none)");
  MessageMonitor monitor(codec, mo);
  auto reader = open_log_reader(a.log, read_options(a.strict, a.input_format));
  struct Timing {
    std::int64_t prev = 0;
    double sum = 0, sum2 = 0, max_dev = 0;
    std::uint64_t n = 0;
  };
  std::map<std::size_t, Timing> timing;
  std::map<std::pair<std::uint32_t, bool>, std::uint64_t> unknown;
  std::int64_t first = 0, last = 0;
  bool any_bad = false;
  Progress progress("checked");
  while (auto f = reader->next()) {
    progress.tick();
    if (first == 0) first = f->t_ns;
    last = f->t_ns;
    FrameVerdict v = monitor.on_frame(*f);
    if (v == FrameVerdict::unknown_message) {
      ++unknown[{f->id, f->extended}];
      continue;
    }
    if (v != FrameVerdict::ok) any_bad = true;
    auto idx = static_cast<std::size_t>(codec.find(*f) - codec.messages().data());
    auto& t = timing[idx];
    if (t.prev) {
      double dt = static_cast<double>(f->t_ns - t.prev) * 1e-9;
      t.sum += dt;
      t.sum2 += dt * dt;
      ++t.n;
    }
    t.prev = f->t_ns;
  }
  report_read_stats(*reader, a.log);
  double span = static_cast<double>(last - first) * 1e-9;
  std::printf("%-28s %8s %9s %9s %9s %9s %6s %6s %6s %6s\n", "message", "count", "rate_hz", "period_ms",
              "dbc_ms", "jitter_ms", "len", "cksum", "counter", "cksum?");
  for (const auto& [idx, t] : timing) {
    const Message& m = *codec.messages()[idx].message;
    const MessageHealth* h = monitor.health(m.id, m.extended);
    double mean = t.n ? t.sum / static_cast<double>(t.n) : 0;
    double sd = t.n > 1 ? std::sqrt(std::max(0.0, t.sum2 / static_cast<double>(t.n) - mean * mean)) : 0;
    double rate = span > 0 ? static_cast<double>(h->frames) / span : 0;
    std::string scheme = checksum_scheme_for(m, mo.default_checksum);
    std::printf("%-28s %8llu %9.2f %9.3f %9s %9.3f %6llu %6llu %6llu %6s\n", m.name.c_str(),
                static_cast<unsigned long long>(h->frames), rate, mean * 1e3,
                m.cycle_time_s ? format_number(*m.cycle_time_s * 1e3).c_str() : "-", sd * 1e3,
                static_cast<unsigned long long>(h->bad_length), static_cast<unsigned long long>(h->bad_checksum),
                static_cast<unsigned long long>(h->bad_counter), scheme.empty() ? "-" : scheme.c_str());
  }
  for (const auto& [key, n] : unknown)
    std::printf("%-28s %8llu   (not in the DBC)\n",
                ((key.second ? "0x" : "0x") + [&] { char b[16]; std::snprintf(b, sizeof b, key.second ? "%08X" : "%03X", key.first); return std::string(b); }()).c_str(),
                static_cast<unsigned long long>(n));
  return any_bad || reader->stats().bad_lines ? 1 : 0;
}

}  // namespace sail::can_tool
