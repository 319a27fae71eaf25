#include <gtest/gtest.h>

#include <ctime>
#include <thread>
#include <vector>

#include "sail/can/clock.hpp"

using sail::can::RealClock;
using sail::can::SimClock;

namespace {
std::int64_t read_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

TEST(ClockReal, EpochIsUnixTime) {
  RealClock c;
  // A sanity bound on the epoch, not a timing check: the two readings are microseconds
  // apart, so a second of slack only catches a wrong epoch.
  EXPECT_NEAR(static_cast<double>(c.now_ns()), static_cast<double>(read_ns(CLOCK_REALTIME)), 1e9);
  EXPECT_NEAR(static_cast<double>(c.to_steady_ns(c.now_ns())), static_cast<double>(read_ns(CLOCK_MONOTONIC)), 1e9);
  EXPECT_FALSE(c.simulated());
}

TEST(ClockReal, NeverGoesBackwards) {
  RealClock c;
  std::int64_t prev = c.now_ns();
  for (int i = 0; i < 10000; ++i) {
    std::int64_t t = c.now_ns();
    ASSERT_GE(t, prev);
    prev = t;
  }
}

TEST(ClockReal, SleepUntilReachesTheDeadline) {
  RealClock& c = RealClock::instance();
  EXPECT_EQ(&c, &RealClock::instance());
  c.sleep_until(c.now_ns() - 1'000'000'000);  // past deadline: returns at once
  c.sleep_until(0);                           // before the monotonic epoch too
  const std::int64_t deadline = c.now_ns() + 2'000'000;
  c.sleep_until(deadline);
  EXPECT_GE(c.now_ns(), deadline);
}

TEST(ClockReal, PeriodicDeadlinesAreAbsolute) {
  // Each deadline is start + k * period, so no period's lateness carries into the
  // next; the check is only that every wake is at or after its deadline.
  RealClock& c = RealClock::instance();
  const std::int64_t start = c.now_ns();
  for (int k = 1; k <= 5; ++k) {
    c.sleep_until(start + k * 1'000'000);
    EXPECT_GE(c.now_ns(), start + k * 1'000'000);
  }
}

TEST(ClockSim, AdvancesOnlyWhenTold) {
  SimClock c(1000);
  EXPECT_TRUE(c.simulated());
  EXPECT_EQ(c.now_ns(), 1000);
  c.advance_to(5000);
  EXPECT_EQ(c.now_ns(), 5000);
  c.advance_to(4000);  // never backwards
  EXPECT_EQ(c.now_ns(), 5000);
  c.sleep_until(9000);  // sleeping jumps
  EXPECT_EQ(c.now_ns(), 9000);
  c.sleep_until(100);
  EXPECT_EQ(c.now_ns(), 9000);
  c.advance_by(1);
  EXPECT_EQ(c.now_ns(), 9001);
  c.advance_by(-50);
  EXPECT_EQ(c.now_ns(), 9001);
}

TEST(ClockSim, ConcurrentAdvanceEndsAtTheMaximum) {
  SimClock c;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&c, t] {
      for (std::int64_t i = 0; i < 20000; ++i) c.advance_to(i * 4 + t);
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(c.now_ns(), 19999 * 4 + 3);
}
