// The candump -L logs reader on arbitrary bytes (invariants: log_target.hpp).
// One line on its own too: a parsed line's candump form is a fixed point (the writer keeps
// microseconds, as candump does, so the first pass may round).
#include <cstdint>
#include <string_view>

#include "log_target.hpp"

using namespace sail::can;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  if (auto f = parse_candump_line(text.substr(0, text.find('\n')))) {
    std::string once = format_candump_line(*f);
    auto again = parse_candump_line(once);
    if (!again || format_candump_line(*again) != once) __builtin_trap();
  }
  return fuzz::fuzz_log(LogFormat::candump, data, size);
}
