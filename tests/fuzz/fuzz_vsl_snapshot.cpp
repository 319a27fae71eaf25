// The firmware's VSL snapshot parser (both formats: the project's snapshot object and the
// original feed's rows) on arbitrary bytes. Invariants: rejected as a whole with a reason,
// or a snapshot whose rows are sorted by unique gantry id with finite speeds inside the
// limits, each rejected row with a reason, and find() finding every row.
#include <cmath>
#include <cstdint>
#include <string_view>

#include "sail/firmware/vsl_snapshot.hpp"

using namespace sail::firmware;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view body(reinterpret_cast<const char*>(data), size);
  const VslParseLimits limits;
  VslParseResult r = parse_vsl_snapshot(body, limits);
  if (!r.snapshot) {
    if (r.error.empty()) __builtin_trap();
    return 0;
  }
  const VslSnapshot& s = *r.snapshot;
  if (s.format == VslFormat::rows && !s.generated_at.empty()) __builtin_trap();
  for (std::size_t i = 0; i < s.rows.size(); ++i) {
    const VslRow& row = s.rows[i];
    if (i > 0 && !(s.rows[i - 1].gantry_id < row.gantry_id)) __builtin_trap();
    if (!std::isfinite(row.speed_mph) || row.speed_mph < limits.min_mph || row.speed_mph > limits.max_mph) __builtin_trap();
    if (s.find(row.gantry_id) != &row) __builtin_trap();
  }
  for (const auto& rej : s.rejected)
    if (rej.reason.empty()) __builtin_trap();
  return 0;
}
