// sail-can check: per message counts, rates, jitter and integrity failures of a log.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

int run_check(const CheckArgs& a) {
  DbcLoad dbc_load;
  Codec codec(load_dbcs(a.dbcs, a.strict, &dbc_load));
  MessageMonitor::Options mo;
  mo.default_checksum = a.checksum == "none" ? "" : a.checksum;
  if (!mo.default_checksum.empty() && !ChecksumRegistry::builtin().find(mo.default_checksum))
    throw UsageError("--checksum: unknown scheme '" + a.checksum + "' (known: toyota, none)");
  MessageMonitor monitor(codec, mo);
  auto reader = open_log_reader(a.log, read_options(a.strict, a.input_format));
  struct Timing {
    std::optional<std::int64_t> prev;  // a frame stamped 0.0 (relative ASC logs) is a frame too
    double sum = 0, sum2 = 0, max_dev = 0;
    std::uint64_t n = 0;
  };
  std::map<std::size_t, Timing> timing;
  std::map<std::pair<std::uint32_t, bool>, std::uint64_t> unknown;
  std::optional<std::int64_t> first;
  std::int64_t last = 0;
  std::uint64_t frames = 0, known = 0, faulty = 0;
  Progress progress("checked");
  // Differences in double: stamps from outside may be far apart, and int64 subtraction of
  // two of them can overflow.
  auto seconds_between = [](std::int64_t from, std::int64_t to) {
    return (static_cast<double>(to) - static_cast<double>(from)) * 1e-9;
  };
  while (auto f = reader->next()) {
    progress.tick();
    ++frames;
    if (!first) first = f->t_ns;
    last = f->t_ns;
    FrameVerdict v = monitor.on_frame(*f);
    if (v == FrameVerdict::unknown_message) {
      ++unknown[{f->id, f->extended}];
      continue;
    }
    ++known;
    if (v != FrameVerdict::ok) ++faulty;
    auto idx = static_cast<std::size_t>(codec.find(*f) - codec.messages().data());
    auto& t = timing[idx];
    if (t.prev) {
      double dt = seconds_between(*t.prev, f->t_ns);
      t.sum += dt;
      t.sum2 += dt * dt;
      ++t.n;
    }
    t.prev = f->t_ns;
  }
  double span = first ? seconds_between(*first, last) : 0;
  std::printf("%-28s %8s %9s %9s %9s %9s %6s %6s %6s %6s %s\n", "message", "count", "rate_hz", "period_ms",
              "dbc_ms", "jitter_ms", "len", "cksum", "counter", "cksum?", "cycle");
  std::vector<std::string> off_cycle;  // "NAME: period 20 ms, DBC 10 ms"
  for (const auto& [idx, t] : timing) {
    const Message& m = *codec.messages()[idx].message;
    const MessageHealth* h = monitor.health(m.id, m.extended);
    double mean = t.n ? t.sum / static_cast<double>(t.n) : 0;
    double sd = t.n > 1 ? std::sqrt(std::max(0.0, t.sum2 / static_cast<double>(t.n) - mean * mean)) : 0;
    double rate = span > 0 ? static_cast<double>(h->frames) / span : 0;
    std::string scheme = checksum_scheme_for(m, mo.default_checksum);
    // The mean period against GenMsgCycleTime: a message sent at half its rate (or twice
    // it) is a fault a count alone hides. Three periods at least, to judge at all.
    std::string cycle = "-";
    if (m.cycle_time_s && t.n >= 3) {
      double ratio = mean / *m.cycle_time_s;
      if (std::abs(ratio - 1) <= a.cycle_tolerance) {
        cycle = "ok";
      } else {
        char buf[48];
        std::snprintf(buf, sizeof buf, "%s x%.2f", ratio > 1 ? "slow" : "fast", ratio > 1 ? ratio : 1 / ratio);
        cycle = buf;
        char why[160];
        std::snprintf(why, sizeof why, "%s: mean period %.3f ms, DBC cycle %s ms", m.name.c_str(), mean * 1e3,
                      format_number(*m.cycle_time_s * 1e3).c_str());
        off_cycle.push_back(why);
      }
    }
    std::printf("%-28s %8llu %9.2f %9.3f %9s %9.3f %6llu %6llu %6llu %6s %s\n", m.name.c_str(),
                static_cast<unsigned long long>(h->frames), rate, mean * 1e3,
                m.cycle_time_s ? format_number(*m.cycle_time_s * 1e3).c_str() : "-", sd * 1e3,
                static_cast<unsigned long long>(h->bad_length), static_cast<unsigned long long>(h->bad_checksum),
                static_cast<unsigned long long>(h->bad_counter), scheme.empty() ? "-" : scheme.c_str(), cycle.c_str());
  }
  // --missing: the DBC's messages the log never carries, in the table as rows of 0.
  std::vector<std::string> missing;
  if (a.missing)
    for (std::size_t i = 0; i < codec.messages().size(); ++i) {
      if (timing.count(i)) continue;
      const Message& m = *codec.messages()[i].message;
      missing.push_back(m.name);
      char id[16];
      std::snprintf(id, sizeof id, m.extended ? "0x%08X" : "0x%03X", m.id);
      std::printf("%-28s %8d   (missing from the log: id %s%s%s)\n", m.name.c_str(), 0, id,
                  m.cycle_time_s ? ", DBC cycle " : "",
                  m.cycle_time_s ? (format_number(*m.cycle_time_s * 1e3) + " ms").c_str() : "");
    }
  for (const auto& [key, n] : unknown)
    std::printf("%-28s %8llu   (not in the DBC)\n",
                ((key.second ? "0x" : "0x") + [&] { char b[16]; std::snprintf(b, sizeof b, key.second ? "%08X" : "%03X", key.first); return std::string(b); }()).c_str(),
                static_cast<unsigned long long>(n));
  const LogReadStats& rs = reader->stats();
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  // The counts on stderr, so stdout stays the table scripts read.
  std::fprintf(stderr, "sail-can: %s: frames: %llu read, %llu of DBC messages, %llu of ids not in the DBC, %llu faulty\n",
               a.log.c_str(), u(frames), u(known), u(frames - known), u(faulty));
  std::fprintf(stderr,
               "sail-can: %s: lines: %llu read, %llu bad, %llu repaired, %llu non-frame events skipped, %llu other "
               "skipped\n",
               a.log.c_str(), u(rs.lines), u(rs.bad_lines), u(rs.repaired), u(rs.events_skipped),
               u(rs.skipped - rs.events_skipped));
  std::fprintf(stderr, "sail-can: %s: %llu warning(s), %llu unsupported statement(s) skipped\n", dbc_names(a.dbcs).c_str(),
               u(dbc_load.warnings), u(dbc_load.skipped_statements));
  // Each reason the log cannot be called good, on its own line.
  std::vector<std::string> failures;
  if (frames == 0) failures.push_back("no frames in the log: nothing was checked");
  else if (known == 0) failures.push_back("no frame of a message in the DBC: nothing was checked");
  if (faulty) failures.push_back(std::to_string(faulty) + " faulty frame(s) (length, checksum or counter)");
  if (rs.bad_lines) failures.push_back(std::to_string(rs.bad_lines) + " bad line(s) skipped");
  if (rs.repaired) failures.push_back(std::to_string(rs.repaired) + " repaired line(s): " + describe_repairs(rs));
  for (const auto& why : off_cycle) failures.push_back("off its DBC cycle time by more than " +
                                                       format_number(a.cycle_tolerance * 100) + "%: " + why);
  if (!missing.empty()) {
    std::string names;
    for (const auto& n : missing) names += (names.empty() ? "" : ", ") + n;
    failures.push_back(std::to_string(missing.size()) + " DBC message(s) missing from the log: " + names);
  }
  if (rs.events_skipped)
    failures.push_back(std::to_string(rs.events_skipped) + " non-frame event(s) skipped (error frames, statistics, status)");
  if (dbc_load.warnings) failures.push_back(std::to_string(dbc_load.warnings) + " DBC warning(s)");
  for (const auto& why : failures) std::fprintf(stderr, "sail-can: check failed: %s\n", why.c_str());
  return failures.empty() ? 0 : 1;
}

}  // namespace sail::can_tool
