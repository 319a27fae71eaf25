// The VSL feed's POST /vsl/postings body parser on arbitrary bytes. Invariants: refused
// with std::invalid_argument and a message, nothing else thrown; accepted: at least one
// posting, whole numbers in range, text fields at most 100 characters.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "sail/vsl/snapshot.hpp"

using namespace sail::vsl;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view body(reinterpret_cast<const char*>(data), size);
  std::vector<PostingRequest> out;
  try {
    out = parse_postings_json(body, "fuzz");
  } catch (const std::invalid_argument& e) {
    if (std::string_view(e.what()).empty()) __builtin_trap();
    return 0;
  }
  if (out.empty()) __builtin_trap();
  for (const auto& p : out) {
    if (p.gantry < -1000000 || p.gantry > 1000000 || p.mph < -1000000 || p.mph > 1000000) __builtin_trap();
    if (p.source.size() > 100 || p.operator_name.size() > 100) __builtin_trap();
  }
  return 0;
}
