#include <gtest/gtest.h>

#include <memory>
#include <vector>
#include <optional>

#include "sail/firmware/posted_speed.hpp"

namespace sail::firmware {
namespace {

std::shared_ptr<const VslSnapshot> snap(const std::string& json) {
  auto r = parse_vsl_snapshot(json);
  EXPECT_TRUE(r.snapshot) << r.error;
  return std::make_shared<const VslSnapshot>(*r.snapshot);
}

FetchOutcome ok(const std::string& json) { return FetchOutcome{snap(json), {}}; }
FetchOutcome failed(const std::string& why) { return FetchOutcome{nullptr, why}; }

constexpr double kMpsPerMph = 1609.344 / 3600.0;

TEST(FwPostedSpeed, IdleAsksNothing) {
  PostedSpeed p;
  for (int k = 0; k < 1000; ++k) {
    const auto o = p.step({0, std::nullopt}, 0.01);
    EXPECT_FALSE(o.request_fetch);
    EXPECT_EQ(o.status, VslStatus::idle);
  }
  EXPECT_EQ(p.describe(), "VSL idle: no relevant gantry");
}

TEST(FwPostedSpeed, FetchesOnGantryChangeAndEveryFiveSeconds) {
  PostedSpeed p;
  auto o = p.step({52, std::nullopt}, 0.01);
  EXPECT_TRUE(o.request_fetch);
  EXPECT_EQ(o.status, VslStatus::waiting);
  o = p.step({52, ok(R"({"gantries":[{"id":52,"posted_mph":45}]})")}, 0.01);
  EXPECT_TRUE(o.fresh);
  EXPECT_DOUBLE_EQ(*o.speed_mps, 45 * kMpsPerMph);  // mph -> m/s once
  EXPECT_DOUBLE_EQ(*o.speed_mph, 45.0);
  int requests = 0;
  double first = -1;
  for (int k = 2; k <= 1100; ++k) {  // to t = 11 s
    o = p.step({52, std::nullopt}, 0.01);
    if (o.request_fetch) {
      ++requests;
      if (first < 0) first = k * 0.01;
      p.step({52, ok(R"({"gantries":[{"id":52,"posted_mph":50}]})")}, 0.0);
    }
  }
  EXPECT_EQ(requests, 2);  // at 5 s and 10 s after the first request
  EXPECT_NEAR(first, 5.0, 0.011);
  EXPECT_DOUBLE_EQ(*p.last().speed_mph, 50.0);  // a change at the same gantry is followed
  // Gantry change: the cached snapshot answers at once, and a fetch is asked.
  o = p.step({53, std::nullopt}, 0.01);
  EXPECT_TRUE(o.request_fetch);
  EXPECT_EQ(o.status, VslStatus::unknown_gantry);
  EXPECT_EQ(p.describe(), "VSL unavailable: gantry 53 is not in the snapshot");
}

TEST(FwPostedSpeed, PollModeFetchesEveryFiveSecondsAndAGantryChangeReadsTheCache) {
  PostedSpeedConfig cfg;
  cfg.fetch_mode = FetchMode::poll;
  EXPECT_EQ(to_string(cfg.fetch_mode), "poll");
  EXPECT_EQ(to_string(PostedSpeedConfig{}.fetch_mode), "on_gantry_change");
  PostedSpeed p(cfg);
  // Fetches from the first step, on a 5 s grid, with or without a relevant gantry.
  std::vector<double> asked;
  double t = 0;
  auto step = [&](int gantry, std::optional<FetchOutcome> f = std::nullopt) {
    const auto o = p.step({gantry, std::move(f)}, t == 0 ? 0.0 : 0.01);
    if (o.request_fetch) asked.push_back(t);
    t += 0.01;
    return o;
  };
  auto o = step(0);
  EXPECT_TRUE(o.request_fetch);
  EXPECT_EQ(o.status, VslStatus::idle);
  step(0, ok(R"({"gantries":[{"id":52,"posted_mph":45},{"id":53,"posted_mph":40}]})"));
  while (t < 6.0) step(0);
  ASSERT_EQ(asked.size(), 2u);
  EXPECT_NEAR(asked[1], 5.0, 1e-9);
  step(0, ok(R"({"gantries":[{"id":52,"posted_mph":45},{"id":53,"posted_mph":40}]})"));
  // A gantry change: the cached snapshot answers and no fetch is asked.
  o = step(52);
  EXPECT_FALSE(o.request_fetch);
  EXPECT_TRUE(o.fresh);
  EXPECT_DOUBLE_EQ(*o.speed_mph, 45.0);
  // The feed changes gantry 52 to 35: a new gantry (53) still reads the old cache; the
  // change arrives with the next poll at 10 s.
  while (t < 8.0) step(52);
  o = step(53);
  EXPECT_FALSE(o.request_fetch);
  EXPECT_DOUBLE_EQ(*o.speed_mph, 40.0);
  o = step(52);
  EXPECT_DOUBLE_EQ(*o.speed_mph, 45.0);
  while (asked.size() < 3) step(52);
  EXPECT_NEAR(asked[2], 10.0, 1e-9);
  o = step(52, ok(R"({"gantries":[{"id":52,"posted_mph":35},{"id":53,"posted_mph":40}]})"));
  EXPECT_DOUBLE_EQ(*o.speed_mph, 35.0);
  EXPECT_NEAR(o.value_age_s, 0.0, 1e-12);
}

TEST(FwPostedSpeed, StaleAfterThirtySeconds) {
  // Requests go unanswered (each times out after 3 s and counts as a failure), so a long
  // streak limit shows the age limit alone.
  PostedSpeedConfig lenient;
  lenient.failed_fetch_streak = 1000;
  PostedSpeed q(lenient);
  q.step({52, std::nullopt}, 0.01);
  q.step({52, ok(R"({"gantries":[{"id":52,"posted_mph":45}]})")}, 0.0);
  PostedSpeedOutputs o;
  for (int k = 0; k < 2999; ++k) o = q.step({52, std::nullopt}, 0.01);  // 29.99 s
  EXPECT_TRUE(o.fresh);
  o = q.step({52, std::nullopt}, 0.02);
  EXPECT_FALSE(o.fresh);
  EXPECT_EQ(o.status, VslStatus::stale_age);
  EXPECT_DOUBLE_EQ(*o.speed_mph, 45.0);  // the value stays known, marked stale
  EXPECT_EQ(q.describe().rfind("VSL stale: the last good value is 30.0 s old (limit 30.0 s)", 0), 0u) << q.describe();
  EXPECT_GE(q.timeouts(), 5u);
}

TEST(FwPostedSpeed, StaleAfterAFailedFetchStreak) {
  PostedSpeed p;
  p.step({52, std::nullopt}, 0.01);
  p.step({52, ok(R"({"gantries":[{"id":52,"posted_mph":45}]})")}, 0.01);
  int failures = 0;
  PostedSpeedOutputs o;
  while (failures < 3) {
    o = p.step({52, std::nullopt}, 0.01);
    if (o.request_fetch) {
      o = p.step({52, failed("HTTP 500")}, 0.0);
      ++failures;
      if (failures < 3) {
        EXPECT_TRUE(o.fresh) << failures;  // two failures: the value still holds
      }
    }
  }
  EXPECT_FALSE(o.fresh);
  EXPECT_EQ(o.status, VslStatus::fetch_failures);
  EXPECT_EQ(p.describe(), "VSL stale: 3 failed fetches in a row (last: HTTP 500)");
  // One good fetch ends the episode.
  while (!(o = p.step({52, std::nullopt}, 0.01)).request_fetch) {
  }
  o = p.step({52, ok(R"({"gantries":[{"id":52,"posted_mph":40}]})")}, 0.0);
  EXPECT_TRUE(o.fresh);
  EXPECT_DOUBLE_EQ(*o.speed_mph, 40.0);
}

TEST(FwPostedSpeed, UnansweredRequestTimesOut) {
  PostedSpeed p;
  EXPECT_TRUE(p.step({52, std::nullopt}, 0.01).request_fetch);
  for (int k = 0; k < 299; ++k) EXPECT_FALSE(p.step({52, std::nullopt}, 0.01).request_fetch);
  EXPECT_TRUE(p.in_flight());
  p.step({52, std::nullopt}, 0.011);  // 3 s
  EXPECT_FALSE(p.in_flight());
  EXPECT_EQ(p.fail_streak(), 1);
  EXPECT_EQ(p.timeouts(), 1u);
  EXPECT_EQ(p.last_error(), "no answer within 3.0 s");
}

TEST(FwPostedSpeed, RejectedRowSaysWhy) {
  PostedSpeed p;
  p.step({53, std::nullopt}, 0.01);
  const auto o = p.step({53, ok(R"({"gantries":[{"id":53,"posted_mph":200}]})")}, 0.01);
  EXPECT_EQ(o.status, VslStatus::rejected_row);
  EXPECT_FALSE(o.speed_mps);
  EXPECT_EQ(p.describe(), "VSL unavailable: gantry 53 row rejected: gantries[0] (id 53): posted_mph 200 outside 10..85 mph");
}

TEST(FwPostedSpeed, ConfigChecks) {
  PostedSpeedConfig c;
  c.stale_after_s = 0;
  EXPECT_THROW(PostedSpeed{c}, std::invalid_argument);
  c = {};
  c.failed_fetch_streak = 0;
  EXPECT_THROW(PostedSpeed{c}, std::invalid_argument);
}

}  // namespace
}  // namespace sail::firmware
