// sail-can replay: a log's frames onto a bus with their recorded timing.
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/cli/signals.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

int run_replay(const ReplayArgs& a) {
  if (a.speed <= 0) throw UsageError("--speed must be > 0");
  if (a.bus.empty() && a.maps.empty()) throw UsageError("replay needs --bus URI or --map DEST=SRC");
  BusOptions bo;
  bo.fd = a.fd;
  // canplayer's assignments: log bus -> the bus its frames go to.
  std::vector<std::unique_ptr<Bus>> buses;
  std::vector<std::string> dest_names;
  std::map<std::string, std::size_t> route;  // log bus name -> index in buses
  auto open_dest = [&](const std::string& uri) {
    for (std::size_t i = 0; i < dest_names.size(); ++i)
      if (dest_names[i] == uri) return i;
    buses.push_back(open_bus(uri, bo));
    dest_names.push_back(uri);
    return buses.size() - 1;
  };
  for (const auto& m : a.maps) {
    auto eq = m.rfind('=');  // a URI's query may hold '=' too; a bus name never does
    if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
      throw UsageError("--map '" + m + "': expected DEST=SRC, e.g. vcan0=can0 (frames logged on can0 go to vcan0)");
    std::string dest = m.substr(0, eq), src = m.substr(eq + 1);
    if (src.size() > BusName::kCapacity)
      throw UsageError("--map '" + m + "': no log bus name is longer than " + std::to_string(BusName::kCapacity) + " characters");
    if (route.count(src)) throw UsageError("--map '" + m + "': bus " + src + " is mapped twice");
    route[src] = open_dest(dest.find(':') == std::string::npos ? "socketcan:" + dest : dest);
  }
  std::optional<std::size_t> fallback;
  if (!a.bus.empty()) fallback = open_dest(a.bus);
  sail::cli::stop_on_signals();
  Clock& clock = buses.front()->clock();
  std::vector<std::uint64_t> sent(buses.size(), 0);
  std::map<std::string, std::uint64_t> unrouted;  // log bus -> frames no --map or --bus took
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
      std::optional<std::size_t> to = fallback;
      if (!route.empty()) {
        auto it = route.find(std::string(f->bus.view()));
        if (it != route.end()) to = it->second;
      }
      if (!to) {
        ++unrouted[f->bus.str()];
        continue;
      }
      // Absolute deadlines from the replay start: sleeping never accumulates drift.
      auto rel = static_cast<double>(loop_offset_ns + (f->t_ns - t0)) / a.speed;
      clock.sleep_until(start + static_cast<std::int64_t>(rel));
      buses[*to]->send(*f);
      ++sent[*to];
    }
    if (t0 >= 0) loop_offset_ns += (t_last - t0) + 1'000'000;  // 1 ms gap between passes
  }
  for (std::size_t i = 0; i < buses.size(); ++i)
    std::fprintf(stderr, "sail-can: replayed %llu frames to %s\n", static_cast<unsigned long long>(sent[i]),
                 dest_names[i].c_str());
  for (const auto& [bus, n] : unrouted)
    std::fprintf(stderr, "sail-can: skipped %llu frames of log bus %s: no --map for it and no --bus\n",
                 static_cast<unsigned long long>(n), bus.c_str());
  return 0;
}

}  // namespace sail::can_tool
