#include "sail/cli/numbers.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

namespace sail::cli {

namespace {

std::string short_number(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

CLI::Validator finite_range(double lo, double hi, bool open_low) {
  const std::string range = (open_low ? "(" : "[") + short_number(lo) + ", " + short_number(hi) + "]";
  return CLI::Validator(
      [=](std::string& input) -> std::string {
        double v = 0;
        const char* first = input.data();
        const char* last = input.data() + input.size();
        if (first != last && *first == '+') ++first;
        auto [end, ec] = std::from_chars(first, last, v);
        bool ok = ec == std::errc() && end == last && std::isfinite(v) && (open_low ? v > lo : v >= lo) && v <= hi;
        if (ok) return {};
        return "expected a finite number in " + range + ", got " + input;
      },
      "FLOAT in " + range, "FINITE" + range);
}

}  // namespace

CLI::Validator finite_in(double lo, double hi) { return finite_range(lo, hi, false); }
CLI::Validator finite_above(double lo, double hi) { return finite_range(lo, hi, true); }

}  // namespace sail::cli
