// The query string of sail-vsl serve's snapshot documents (GET /vsl/current.json?direction=w
// &mm_min=55&mm_max=60): split into name=value pairs on '&' and '=' as the server's HTTP
// layer hands them over, then parse_subset_filter. Invariants: refused with
// std::invalid_argument and a message, nothing else thrown; accepted: a direction of e or
// w, finite mile markers, mm_min <= mm_max; filtering a snapshot keeps that subset.
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sail/vsl/snapshot.hpp"

using namespace sail::vsl;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view q(reinterpret_cast<const char*>(data), size);
  std::vector<std::pair<std::string, std::string>> params;
  while (!q.empty()) {
    std::string_view item = q.substr(0, q.find('&'));
    q.remove_prefix(std::min(q.size(), item.size() + 1));
    const std::size_t eq = item.find('=');
    params.emplace_back(std::string(item.substr(0, eq)), eq == std::string_view::npos ? "" : std::string(item.substr(eq + 1)));
  }
  SubsetFilter f;
  try {
    f = parse_subset_filter(params);
  } catch (const std::invalid_argument& e) {
    if (std::string_view(e.what()).empty()) __builtin_trap();
    return 0;
  }
  if (f.direction && *f.direction != 'e' && *f.direction != 'w') __builtin_trap();
  if ((f.mm_min && !std::isfinite(*f.mm_min)) || (f.mm_max && !std::isfinite(*f.mm_max))) __builtin_trap();
  if (f.mm_min && f.mm_max && *f.mm_min > *f.mm_max) __builtin_trap();
  Snapshot s;
  for (int i = 0; i < 8; ++i) {
    GantryState g;
    g.gantry.id = i + 1;
    g.gantry.direction = i % 2 ? 'e' : 'w';
    g.gantry.mile_marker = 53.0 + 2.5 * i;
    s.gantries.push_back(g);
  }
  for (const auto& g : filter_snapshot(s, f).gantries) {
    if (f.direction && g.gantry.direction != *f.direction) __builtin_trap();
    if ((f.mm_min && g.gantry.mile_marker < *f.mm_min) || (f.mm_max && g.gantry.mile_marker > *f.mm_max)) __builtin_trap();
  }
  return 0;
}
