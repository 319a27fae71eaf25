// Progress on a terminal: one line on stderr, rewritten with \r, for the work that takes
// minutes (a sweep's jobs, a real-time run, a calibration's folds): what is done of the
// total, the time so far and an estimate of the time left. Silent when stderr is not a
// terminal (a log file, CI, a test), so logs hold no \r lines.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace sail::cli {

// "12/40 jobs, 1:05 elapsed, about 2:32 left" (m:ss, h:mm:ss from an hour). `unit` names
// what is counted ("jobs", "s simulated"); the estimate assumes the rate so far holds, and
// is left out until something is done ("0/40 jobs, 0:03 elapsed"); at done >= total it
// says "done". Whole units are shown as integers, fractions to one decimal.
std::string progress_text(double done, double total, double elapsed_s, const std::string& unit = "");

// "1:05", "1:02:03": seconds as a clock (negative and NaN as 0:00).
std::string clock_text(double seconds);

// The line on stderr. Active only when stderr is a terminal (or `force`, for tests); the
// elapsed time counts from the first update (a real-time run's start-up is not counted);
// update() redraws at most every `min_interval` (the last update always shows), finish()
// ends the line with a newline once anything was drawn.
class ProgressLine {
 public:
  explicit ProgressLine(std::string prefix, std::string unit = "", bool force = false, std::FILE* out = stderr);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  [[nodiscard]] bool active() const noexcept { return active_; }
  void update(double done, double total);
  void finish();
  // Writes `line` and a newline on the stream, clearing the progress line first (it is
  // drawn again at the next update): other messages do not run into it.
  void print(const std::string& line);

 private:
  std::string prefix_, unit_;
  bool active_ = false, drawn_ = false, started_ = false;
  std::FILE* out_;
  std::size_t width_ = 0;  // of the last line drawn: a shorter one is padded over it
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace sail::cli
