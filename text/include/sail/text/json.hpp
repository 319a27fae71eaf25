// JSON string literals: quotes and backslashes escaped, control characters as \u00xx,
// every other byte (UTF-8 included) copied as it is.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace sail::text {

// Appends the escape sequence of one byte that cannot stand in a JSON string as it is.
void append_json_escape(std::string& out, unsigned char c);

// Appends s as a quoted JSON string. Inline and copying runs of plain bytes at once:
// sail-can decode writes several of these per frame.
inline void append_json_string(std::string& out, std::string_view s) {
  out += '"';
  std::size_t plain = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto u = static_cast<unsigned char>(s[i]);
    if (u >= 0x20 && u != '"' && u != '\\') continue;
    out.append(s.data() + plain, i - plain);
    append_json_escape(out, u);
    plain = i + 1;
  }
  out.append(s.data() + plain, s.size() - plain);
  out += '"';
}

}  // namespace sail::text
