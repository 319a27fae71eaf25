// sail-can replay: a log's frames onto a bus with their recorded timing.
#include <cstdio>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/cli/signals.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

int run_replay(const ReplayArgs& a) {
  if (a.speed <= 0) throw UsageError("--speed must be > 0");
  BusOptions bo;
  bo.fd = a.fd;
  auto bus = open_bus(a.bus, bo);
  sail::cli::stop_on_signals();
  Clock& clock = bus->clock();
  std::uint64_t sent = 0;
  std::int64_t start = clock.now_ns();
  std::int64_t loop_offset_ns = 0;  // where this pass starts, in recorded time since the first frame
  for (int pass = 0; (a.loop == 0 || pass < a.loop) && !sail::cli::stop_requested(); ++pass) {
    if (a.input == "-" && pass > 0) throw UsageError("--loop needs a file, not stdin");
    auto reader = open_log_reader(a.input, read_options(a.strict, a.input_format));
    std::int64_t t0 = -1, t_last = 0;
    while (auto f = reader->next()) {
      if (sail::cli::stop_requested()) break;
      if (t0 < 0) t0 = f->t_ns;
      t_last = f->t_ns;
      // Absolute deadlines from the replay start: sleeping never accumulates drift.
      auto rel = static_cast<double>(loop_offset_ns + (f->t_ns - t0)) / a.speed;
      clock.sleep_until(start + static_cast<std::int64_t>(rel));
      bus->send(*f);
      ++sent;
    }
    if (t0 >= 0) loop_offset_ns += (t_last - t0) + 1'000'000;  // 1 ms gap between passes
  }
  std::fprintf(stderr, "sail-can: replayed %llu frames to %s\n", static_cast<unsigned long long>(sent), a.bus.c_str());
  return 0;
}

}  // namespace sail::can_tool
