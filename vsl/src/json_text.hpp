// JSON text helpers shared by the snapshot writers (private to the library).
#pragma once

#include <charconv>
#include <string>
#include <string_view>

#include "sail/text/json.hpp"

namespace sail::vsl::detail {

// The shortest text that reads back to the same double (53.19, not 53.189999999999998).
inline void append_number(std::string& out, double d) {
  char buf[32];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, d);
  out.append(buf, ec == std::errc() ? static_cast<std::size_t>(p - buf) : 0);
}

inline std::string number_text(double d) {
  std::string s;
  append_number(s, d);
  return s;
}

inline void append_string(std::string& out, std::string_view s) { text::append_json_string(out, s); }

}  // namespace sail::vsl::detail
