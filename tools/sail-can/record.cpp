// sail-can record: a bus to a log until Ctrl-C, a count or a duration.
#include <cmath>
#include <cstdio>
#include <string>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/can/codec.hpp"
#include "sail/cli/signals.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

int run_record(const RecordArgs& a) {
  LogFormat format = LogFormat::candump;
  if (!a.format.empty()) format = parse_log_format(a.format);
  else if (auto f = format_from_extension(a.output); f && a.output != "-") format = *f;
  if (format == LogFormat::csv) throw UsageError("record writes raw logs (candump, libpanda, asc, blf); decode them afterwards");
  if (!std::isfinite(a.duration) || a.duration < 0 || a.duration > kMaxDurationS)
    throw UsageError("--duration: " + format_number(a.duration) + " is out of range: expected 0 to " +
                     format_number(kMaxDurationS) + " s");
  const FrameFilter filter(a.filters);
  BusOptions bo;
  bo.fd = a.fd;
  auto bus = open_bus(a.bus, bo);
  // Filters for any bus go to the kernel (socketcan) so what they drop never wakes us;
  // filters naming a bus are applied here to the frames' bus names.
  if (auto kernel = filter.bus_independent(); !kernel.empty()) bus->set_filters(kernel);
  auto writer = open_log_writer(a.output, format);
  sail::cli::stop_on_signals();
  Clock& clock = bus->clock();
  std::int64_t end = a.duration > 0 ? clock.now_ns() + static_cast<std::int64_t>(a.duration * 1e9) : 0;
  std::uint64_t n = 0;
  std::int64_t last_flush = clock.now_ns();
  while (!sail::cli::stop_requested() && (a.count == 0 || n < a.count)) {
    std::int64_t now = clock.now_ns();
    if (end && now >= end) break;
    std::int64_t deadline = now + 100'000'000;  // wake to check for signals and the end
    if (end && deadline > end) deadline = end;
    auto f = bus->receive(deadline);
    if (f && filter.passes(*f)) {
      writer->write(*f);
      ++n;
    }
    // Flush often enough that a killed recorder loses at most about a second.
    if (clock.now_ns() - last_flush > 1'000'000'000) {
      writer->flush();
      last_flush = clock.now_ns();
    }
  }
  writer->close();
  // What did not reach the log, so a clean-looking count does not hide losses.
  const BusStats st = bus->stats();
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::fprintf(stderr, "sail-can: recorded %llu frames from %s\n", u(n), a.bus.c_str());
  std::fprintf(stderr,
               "sail-can: %llu frame(s) lost in transport (sequence gaps), %llu malformed datagram(s), "
               "%llu frame(s) left out that %s cannot hold\n",
               u(st.dropped), u(st.malformed), u(writer->dropped()), std::string(to_string(format)).c_str());
  return 0;
}

}  // namespace sail::can_tool
