// sail_cli: what a program's work throws becomes "PROGRAM: reason" on stderr and the exit
// code the README documents; SIGINT and SIGTERM only raise the stop flag.
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <stdexcept>

#include "sail/cli/exit.hpp"
#include "sail/cli/numbers.hpp"
#include "sail/cli/progress.hpp"
#include "sail/cli/signals.hpp"
#include "sail/cli/usage_error.hpp"

namespace sail::cli {
namespace {

TEST(CliRun, ExitCodesOfWhatTheWorkThrows) {
  EXPECT_EQ(run("t", [] { return 0; }), 0);
  EXPECT_EQ(run("t", [] { return 3; }), 3);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run("sail-x", []() -> int { throw UsageError("--rate: expected a number"); }), 2);
  EXPECT_EQ(run("sail-x", []() -> int { throw std::invalid_argument("bad.json:3: expected ]"); }), 2);
  EXPECT_EQ(run("sail-x", []() -> int { throw std::runtime_error("cannot open can0"); }), 1);
  EXPECT_EQ(run("sail-x", []() -> int { throw std::runtime_error("cannot open can0"); }, {.failure_code = 2}), 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "sail-x: --rate: expected a number\n"
            "sail-x: bad.json:3: expected ]\n"
            "sail-x: cannot open can0\n"
            "sail-x: cannot open can0\n");
}

TEST(CliParse, HelpAndVersionEndWith0AndAUsageErrorWith2) {
  auto parse_args = [](std::vector<std::string> args) {
    CLI::App app("test program", "t");
    app.set_version_flag("--version", "t 1");
    int n = 0;
    app.add_option("--n", n)->required();
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    return parse(app, static_cast<int>(argv.size()), argv.data());
  };
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(parse_args({"t", "--n", "4"}), std::nullopt);
  EXPECT_EQ(parse_args({"t", "--help"}), 0);
  EXPECT_EQ(parse_args({"t", "--version"}), 0);
  EXPECT_EQ(parse_args({"t"}), 2);
  EXPECT_EQ(parse_args({"t", "--n", "x"}), 2);
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(out.find("test program"), std::string::npos) << out;
  EXPECT_NE(out.find("t 1"), std::string::npos) << out;
  EXPECT_NE(err.find("--n is required"), std::string::npos) << err;
}

// CLI11's own checks take "nan" (no comparison with NaN is true) and "inf"; these do not.
TEST(CliNumbers, RefuseNanInfinityAndValuesOutsideTheRange) {
  auto error_of = [](const CLI::Validator& check, std::string value) {
    CLI::App app("t", "t");
    double x = 0;
    app.add_option("--x", x)->check(check);
    std::vector<std::string> args = {"t", "--x", value};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    try {
      app.parse(static_cast<int>(argv.size()), argv.data());
    } catch (const CLI::ParseError& e) {
      return std::string(e.what());
    }
    return "ok " + std::to_string(x);
  };
  const auto duration = finite_in(0, kMaxSeconds);
  EXPECT_EQ(error_of(duration, "90"), "ok 90.000000");
  EXPECT_EQ(error_of(duration, "0"), "ok 0.000000");
  EXPECT_EQ(error_of(duration, "1e6"), "ok 1000000.000000");
  EXPECT_EQ(error_of(duration, "nan"), "--x: expected a finite number in [0, 1e+06], got nan");
  EXPECT_EQ(error_of(duration, "inf"), "--x: expected a finite number in [0, 1e+06], got inf");
  EXPECT_EQ(error_of(duration, "-5"), "--x: expected a finite number in [0, 1e+06], got -5");
  EXPECT_EQ(error_of(duration, "1e7"), "--x: expected a finite number in [0, 1e+06], got 1e7");
  EXPECT_EQ(error_of(duration, "12x"), "--x: expected a finite number in [0, 1e+06], got 12x");
  const auto window = finite_above(0.5, 3600);
  EXPECT_EQ(error_of(window, "0.5"), "--x: expected a finite number in (0.5, 3600], got 0.5");
  EXPECT_EQ(error_of(window, "1e-20"), "--x: expected a finite number in (0.5, 3600], got 1e-20");
  EXPECT_EQ(error_of(window, "+20"), "ok 20.000000");
}

TEST(CliSignals, SigintAndSigtermRaiseTheStopFlagOnly) {
  stop_on_signals();
  stop_requested() = false;
  std::raise(SIGINT);
  EXPECT_TRUE(stop_requested());
  stop_requested() = false;
  std::raise(SIGTERM);
  EXPECT_TRUE(stop_requested());
  stop_requested() = false;
}

TEST(CliProgress, DoneTotalElapsedAndTheTimeLeft) {
  EXPECT_EQ(progress_text(0, 40, 3, "jobs"), "0/40 jobs, 0:03 elapsed");
  EXPECT_EQ(progress_text(10, 40, 65, "jobs"), "10/40 jobs, 1:05 elapsed, about 3:15 left");
  EXPECT_EQ(progress_text(40, 40, 260, "jobs"), "40/40 jobs, 4:20 elapsed, done");
  EXPECT_EQ(progress_text(12.34, 60, 12.4, "s"), "12.3/60 s, 0:12 elapsed, about 0:48 left");
  EXPECT_EQ(progress_text(1, 3, 3725), "1/3, 1:02:05 elapsed, about 2:04:10 left");
  EXPECT_EQ(progress_text(0, 0, 0), "0/0, 0:00 elapsed");
  EXPECT_EQ(clock_text(-1), "0:00");
  EXPECT_EQ(clock_text(std::nan("")), "0:00");
  EXPECT_EQ(clock_text(59.6), "1:00");
}

TEST(CliProgress, TheLineIsRewrittenWithCarriageReturnsAndEndsOnce) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressLine line("sweep ", "jobs", /*force=*/true, f);
    EXPECT_TRUE(line.active());
    line.update(0, 2);
    line.update(2, 2);  // the last one always shows
    line.finish();
    line.finish();  // once
  }
  std::rewind(f);
  char buf[256] = {};
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  EXPECT_EQ(std::string(buf, n), "\rsweep 0/2 jobs, 0:00 elapsed\rsweep 2/2 jobs, 0:00 elapsed, done\n");
}

TEST(CliProgress, AMessageClearsTheLineWhichIsDrawnAgain) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressLine line("", "s", /*force=*/true, f);
    line.update(1, 4);
    line.print("sail-bench: killed sail-firmware");
    line.update(1, 4);  // within 200 ms, but the line was cleared: drawn again
  }
  std::rewind(f);
  char buf[256] = {};
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  // The time counts from the first update: no estimate yet at 0 s.
  const std::string first = "1/4 s, 0:00 elapsed";
  EXPECT_EQ(std::string(buf, n), "\r" + first + "\r" + std::string(first.size(), ' ') +
                                     "\rsail-bench: killed sail-firmware\n\r1/4 s, 0:00 elapsed, about 0:00 left\n");
}

TEST(CliProgress, SilentWhenTheStreamIsNotATerminal) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressLine line("sweep ", "jobs", /*force=*/false, f);
    EXPECT_FALSE(line.active());
    line.update(1, 2);
  }
  EXPECT_EQ(std::ftell(f), 0);
  std::fclose(f);
}

}  // namespace
}  // namespace sail::cli
