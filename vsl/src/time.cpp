// ISO-8601 UTC text <-> integer nanoseconds, with the civil calendar of <chrono>'s
// sys_days: proleptic Gregorian and UTC, so no time zone or locale can leak in.
#include <chrono>
#include <cstdio>

#include "sail/vsl/snapshot.hpp"

namespace sail::vsl {

namespace {

[[noreturn]] void bad_time(std::string_view text) {
  throw std::invalid_argument("bad time \"" + std::string(text) + "\" (expected ISO-8601 UTC like 2026-12-12T09:00:00Z)");
}

}  // namespace

std::string format_iso8601(std::int64_t t_ns) {
  std::int64_t secs = t_ns / kNsPerSecond, frac = t_ns % kNsPerSecond;
  if (frac < 0) frac += kNsPerSecond, --secs;
  // In seconds, not nanoseconds: the day's start of the earliest times is below int64's range in ns.
  const std::chrono::sys_seconds t{std::chrono::seconds{secs}};
  const auto day = std::chrono::floor<std::chrono::days>(t);
  const std::chrono::year_month_day ymd{day};
  const std::chrono::hh_mm_ss hms{t - day};
  char buf[64];
  int n = std::snprintf(buf, sizeof buf, "%04lld-%02u-%02uT%02d:%02d:%02d", static_cast<long long>(int{ymd.year()}),
                        unsigned{ymd.month()}, unsigned{ymd.day()}, static_cast<int>(hms.hours().count()),
                        static_cast<int>(hms.minutes().count()), static_cast<int>(hms.seconds().count()));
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
  const std::chrono::year_month_day date{std::chrono::year{y}, std::chrono::month{static_cast<unsigned>(mo)},
                                         std::chrono::day{static_cast<unsigned>(d)}};
  if (!date.ok() || h > 23 || mi > 59 || s > 59) bad_time(text);
  const std::int64_t days = std::chrono::sys_days{date}.time_since_epoch().count();
  return ((days * 86400 + h * 3600 + mi * 60 + s) * kNsPerSecond) + frac;
}

}  // namespace sail::vsl
