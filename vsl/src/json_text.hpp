// JSON text helpers shared by the snapshot writers (private to the library).
#pragma once

#include <charconv>
#include <cstdio>
#include <string>
#include <string_view>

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

inline void append_string(std::string& out, std::string_view s) {
  out += '"';
  for (char c : s) {
    auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  out += '"';
}

}  // namespace sail::vsl::detail
