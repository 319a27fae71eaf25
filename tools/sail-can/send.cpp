// sail-can send: frames given in cansend syntax onto a bus.
#include <stdexcept>

#include "sail/can/bus.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

int run_send(const std::string& bus_uri, const std::vector<std::string>& frames, bool fd) {
  std::vector<Frame> parsed;
  for (const auto& t : frames) {
    try {
      parsed.push_back(parse_cansend(t));
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  BusOptions bo;
  bo.fd = fd;
  for (const auto& f : parsed)
    if (f.fd && !fd) bo.fd = true;
  auto bus = open_bus(bus_uri, bo);
  for (const auto& f : parsed) bus->send(f);
  return 0;
}

}  // namespace sail::can_tool
