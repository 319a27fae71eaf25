// ISO-8601 UTC text <-> integer nanoseconds, with the civil-calendar arithmetic done by
// hand (Howard Hinnant's days_from_civil) so no time zone or locale can leak in.
#include <cstdio>

#include "sail/vsl/snapshot.hpp"

namespace sail::vsl {

namespace {

std::int64_t days_from_civil(std::int64_t y, unsigned m, unsigned d) {
  y -= m <= 2;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const auto yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<std::int64_t>(doe) - 719468;
}

void civil_from_days(std::int64_t z, std::int64_t& y, unsigned& m, unsigned& d) {
  z += 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const auto doe = static_cast<unsigned>(z - era * 146097);
  const unsigned yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  y = static_cast<std::int64_t>(yoe) + era * 400;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const unsigned mp = (5 * doy + 2) / 153;
  d = doy - (153 * mp + 2) / 5 + 1;
  m = mp < 10 ? mp + 3 : mp - 9;
  y += m <= 2;
}

[[noreturn]] void bad_time(std::string_view text) {
  throw std::invalid_argument("bad time \"" + std::string(text) + "\" (expected ISO-8601 UTC like 2026-12-12T09:00:00Z)");
}

}  // namespace

std::string format_iso8601(std::int64_t t_ns) {
  std::int64_t secs = t_ns / kNsPerSecond, frac = t_ns % kNsPerSecond;
  if (frac < 0) frac += kNsPerSecond, --secs;
  std::int64_t days = secs / 86400, sod = secs % 86400;
  if (sod < 0) sod += 86400, --days;
  std::int64_t y;
  unsigned m, d;
  civil_from_days(days, y, m, d);
  char buf[64];
  int n = std::snprintf(buf, sizeof buf, "%04lld-%02u-%02uT%02d:%02d:%02d", static_cast<long long>(y), m, d,
                        static_cast<int>(sod / 3600), static_cast<int>(sod / 60 % 60), static_cast<int>(sod % 60));
  if (frac % 1'000'000 == 0 && frac) n += std::snprintf(buf + n, sizeof buf - n, ".%03d", static_cast<int>(frac / 1'000'000));
  else if (frac % 1'000 == 0 && frac) n += std::snprintf(buf + n, sizeof buf - n, ".%06d", static_cast<int>(frac / 1'000));
  else if (frac) n += std::snprintf(buf + n, sizeof buf - n, ".%09d", static_cast<int>(frac));
  buf[n++] = 'Z';
  return std::string(buf, static_cast<std::size_t>(n));
}

std::int64_t parse_iso8601(std::string_view text) {
  // YYYY-MM-DDTHH:MM:SS[.f{1,9}](Z|+00:00)
  auto digits = [&](std::size_t pos, std::size_t count) -> int {
    if (pos + count > text.size()) bad_time(text);
    int v = 0;
    for (std::size_t i = pos; i < pos + count; ++i) {
      if (text[i] < '0' || text[i] > '9') bad_time(text);
      v = v * 10 + (text[i] - '0');
    }
    return v;
  };
  auto expect = [&](std::size_t pos, char c) {
    if (pos >= text.size() || (text[pos] != c && !(c == 'T' && text[pos] == 't'))) bad_time(text);
  };
  int y = digits(0, 4);
  expect(4, '-');
  int mo = digits(5, 2);
  expect(7, '-');
  int d = digits(8, 2);
  expect(10, 'T');
  int h = digits(11, 2);
  expect(13, ':');
  int mi = digits(14, 2);
  expect(16, ':');
  int s = digits(17, 2);
  std::size_t pos = 19;
  std::int64_t frac = 0;
  if (pos < text.size() && text[pos] == '.') {
    ++pos;
    int n = 0;
    while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') {
      if (++n > 9) bad_time(text);
      frac = frac * 10 + (text[pos++] - '0');
    }
    if (n == 0) bad_time(text);
    for (; n < 9; ++n) frac *= 10;
  }
  std::string_view zone = text.substr(pos);
  if (zone != "Z" && zone != "z" && zone != "+00:00") bad_time(text);
  static constexpr unsigned kDays[] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (mo < 1 || mo > 12 || d < 1 || static_cast<unsigned>(d) > kDays[mo - 1] || h > 23 || mi > 59 || s > 59) bad_time(text);
  bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  if (mo == 2 && d == 29 && !leap) bad_time(text);
  std::int64_t days = days_from_civil(y, static_cast<unsigned>(mo), static_cast<unsigned>(d));
  return ((days * 86400 + h * 3600 + mi * 60 + s) * kNsPerSecond) + frac;
}

}  // namespace sail::vsl
