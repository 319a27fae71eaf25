// sail_cli: what a program's work throws becomes "PROGRAM: reason" on stderr and the exit
// code the README documents; SIGINT and SIGTERM only raise the stop flag.
#include <gtest/gtest.h>

#include <csignal>
#include <stdexcept>

#include "sail/cli/exit.hpp"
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

}  // namespace
}  // namespace sail::cli
