#include "sail/cli/progress.hpp"

#include <cmath>
#include <utility>

#include <unistd.h>

namespace sail::cli {

namespace {

std::string amount_text(double x) {
  char b[48];
  if (std::fabs(x - std::round(x)) < 1e-9) std::snprintf(b, sizeof b, "%.0f", x);
  else std::snprintf(b, sizeof b, "%.1f", x);
  return b;
}

}  // namespace

std::string clock_text(double seconds) {
  const long long s = std::isfinite(seconds) && seconds > 0 ? std::llround(seconds) : 0;
  char b[48];
  if (s >= 3600) std::snprintf(b, sizeof b, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  else std::snprintf(b, sizeof b, "%lld:%02lld", s / 60, s % 60);
  return b;
}

std::string progress_text(double done, double total, double elapsed_s, const std::string& unit) {
  std::string t = amount_text(done) + "/" + amount_text(total) + (unit.empty() ? "" : " " + unit) + ", " +
                  clock_text(elapsed_s) + " elapsed";
  if (total > 0 && done >= total) return t + ", done";
  if (done > 0 && total > 0 && elapsed_s > 0) t += ", about " + clock_text(elapsed_s * (total - done) / done) + " left";
  return t;
}

ProgressLine::ProgressLine(std::string prefix, std::string unit, bool force, std::FILE* out)
    : prefix_(std::move(prefix)), unit_(std::move(unit)), out_(out) {
  active_ = force || ::isatty(::fileno(out_)) == 1;
  start_ = std::chrono::steady_clock::now();
  last_ = start_ - std::chrono::hours(1);
}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::update(double done, double total) {
  if (!active_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!started_) {
    started_ = true;
    start_ = now;  // the time counts from the first update: a run's start-up is not its work
  }
  if (done < total && now - last_ < std::chrono::milliseconds(200)) return;
  last_ = now;
  std::string line = prefix_ + progress_text(done, total, std::chrono::duration<double>(now - start_).count(), unit_);
  const std::size_t width = line.size();
  if (width < width_) line.append(width_ - width, ' ');
  width_ = width;
  std::fprintf(out_, "\r%s", line.c_str());
  std::fflush(out_);
  drawn_ = true;
}

void ProgressLine::print(const std::string& line) {
  if (drawn_) {
    std::fprintf(out_, "\r%s\r", std::string(width_, ' ').c_str());
    drawn_ = false;
    last_ = std::chrono::steady_clock::now() - std::chrono::hours(1);  // redraw at the next update
  }
  std::fprintf(out_, "%s\n", line.c_str());
  std::fflush(out_);
}

void ProgressLine::finish() {
  if (!drawn_) return;
  std::fputc('\n', out_);
  std::fflush(out_);
  drawn_ = false;
}

}  // namespace sail::cli
