// Glob patterns over a DBC's names, shared by decode --signals and plot.
#include <string>

#include "sail/can/codec.hpp"

namespace sail::can {

bool glob_match(std::string_view pattern, std::string_view text) {
  // Iterative with one backtrack point: the last '*' seen.
  std::size_t p = 0, t = 0, star = std::string_view::npos, resume = 0;
  while (t < text.size()) {
    if (p < pattern.size() && (pattern[p] == '?' || pattern[p] == text[t])) {
      ++p, ++t;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      resume = t;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      t = ++resume;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

bool signal_pattern_matches(std::string_view pattern, std::string_view message, std::string_view signal) {
  if (pattern.find('.') == std::string_view::npos) return glob_match(pattern, signal);
  std::string qualified;
  qualified.reserve(message.size() + 1 + signal.size());
  qualified.append(message).append(1, '.').append(signal);
  return glob_match(pattern, qualified);
}

}  // namespace sail::can
