#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"

using namespace sail::can;

namespace {

constexpr std::int64_t kUs = 1000;
constexpr std::int64_t kForever = INT64_MAX;

BusOptions on(SimClock& c) {
  BusOptions o;
  o.clock = &c;
  return o;
}

Frame numbered(std::uint32_t id, std::uint32_t n) {
  Frame f;
  f.id = id;
  f.len = 4;
  for (int i = 0; i < 4; ++i) f.data[i] = static_cast<std::uint8_t>(n >> (24 - 8 * i));
  return f;
}
std::uint32_t number_of(const Frame& f) {
  return std::uint32_t{f.data[0]} << 24 | std::uint32_t{f.data[1]} << 16 | std::uint32_t{f.data[2]} << 8 | f.data[3];
}

std::vector<Frame> drain(Bus& b, std::int64_t deadline = kForever) {
  std::vector<Frame> out;
  while (auto f = b.receive(deadline)) out.push_back(*f);
  return out;
}

std::string sim_open_error(const std::string& uri) {
  try {
    open_bus(uri);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(SimBus, DeliversToEveryOtherEndpoint) {
  SimClock clock(5000);
  auto a = open_bus("sim:basic", on(clock));
  auto b = open_bus("sim:basic", on(clock));
  auto c = open_bus("sim:basic", on(clock));
  auto elsewhere = open_bus("sim:other", on(clock));
  a->send(make_frame(0x343, "0011AABB"));
  for (auto* bus : {b.get(), c.get()}) {
    auto got = bus->receive(clock.now_ns());
    ASSERT_TRUE(got);
    EXPECT_EQ(got->t_ns, 5000);
    EXPECT_EQ(got->bus.view(), "basic");
    Frame want = make_frame(0x343, "0011AABB");
    want.t_ns = 5000;
    want.bus = "basic";
    EXPECT_EQ(*got, want);
    EXPECT_FALSE(bus->receive(kForever));
  }
  EXPECT_FALSE(a->receive(kForever));  // like CAN_RAW without recv_own
  EXPECT_FALSE(elsewhere->receive(kForever));
  EXPECT_EQ(a->stats().sent, 1u);
  EXPECT_EQ(b->stats().received, 1u);
  EXPECT_EQ(a->name(), "basic");
  EXPECT_EQ(&a->clock(), &clock);
}

TEST(SimBus, ReceiveOwnWhenAsked) {
  SimClock clock;
  BusOptions o = on(clock);
  o.receive_own = true;
  auto a = open_bus("sim:own", o);
  auto b = open_bus("sim:own?receive_own=1", on(clock));
  a->send(make_frame(0x1, ""));
  b->send(make_frame(0x2, ""));
  auto at_a = drain(*a);
  auto at_b = drain(*b);
  ASSERT_EQ(at_a.size(), 2u);
  ASSERT_EQ(at_b.size(), 2u);
  EXPECT_EQ(at_a[0].id, 1u);
  EXPECT_EQ(at_a[1].id, 2u);
  EXPECT_EQ(at_b[0].id, 1u);
}

TEST(SimBus, DeadlineIsHonouredAndTheClockLeftAlone) {
  SimClock clock(0);
  auto a = open_bus("sim:deadline?latency_us=1000", on(clock));
  auto b = open_bus("sim:deadline", on(clock));  // no keys: joins with the bus's values
  a->send(make_frame(0x10, "01"));
  EXPECT_FALSE(b->receive(999'999));
  EXPECT_EQ(clock.now_ns(), 0);  // receive never moves a simulated clock
  auto got = b->receive(1'000'000);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->t_ns, 1'000'000);
  EXPECT_EQ(clock.now_ns(), 0);
  EXPECT_EQ(b->uri(), "sim:deadline?latency_us=1000&jitter_us=0&drop=0&corrupt=0&seed=0");
}

TEST(SimBus, TimeOrderWithLatencyAndJitterOverManySeeds) {
  constexpr std::int64_t kLatency = 100 * kUs;
  constexpr std::int64_t kJitter = 500 * kUs;
  int reordered_runs = 0;
  for (int seed = 0; seed < 50; ++seed) {
    SimClock clock(1'000'000'000);
    std::string uri = "sim:order?latency_us=100&jitter_us=500&seed=" + std::to_string(seed);
    auto a = open_bus(uri, on(clock));
    auto b = open_bus(uri, on(clock));
    std::mt19937 gaps(static_cast<unsigned>(seed));
    std::vector<std::int64_t> t_send;
    for (std::uint32_t i = 0; i < 300; ++i) {
      // Gaps of 0 too, so several frames share a send time.
      clock.advance_by(static_cast<std::int64_t>(gaps() % 4) * 100 * kUs);
      t_send.push_back(clock.now_ns());
      a->send(numbered(0x100, i));
    }
    auto got = drain(*b);
    ASSERT_EQ(got.size(), 300u) << seed;
    bool reordered = false;
    for (std::size_t k = 0; k < got.size(); ++k) {
      std::uint32_t n = number_of(got[k]);
      ASSERT_LT(n, 300u);
      EXPECT_GE(got[k].t_ns, t_send[n] + kLatency) << seed;
      EXPECT_LE(got[k].t_ns, t_send[n] + kLatency + kJitter) << seed;
      if (k > 0) {
        ASSERT_GE(got[k].t_ns, got[k - 1].t_ns) << "seed " << seed << " index " << k;
        if (got[k].t_ns == got[k - 1].t_ns) {
          EXPECT_GT(n, number_of(got[k - 1])) << "ties go by send order";
        }
        if (n < number_of(got[k - 1])) reordered = true;
      }
    }
    reordered_runs += reordered;
  }
  // Jitter larger than the send gaps must actually reorder frames.
  EXPECT_EQ(reordered_runs, 50);
}

TEST(SimBus, SameSeedSameRunOtherSeedOtherRun) {
  auto run = [](int seed) {
    SimClock clock;
    std::string uri = "sim:determinism?latency_us=10&jitter_us=1000&drop=0.1&corrupt=0.1&seed=" + std::to_string(seed);
    auto a = open_bus(uri, on(clock));
    auto b = open_bus(uri, on(clock));
    for (std::uint32_t i = 0; i < 500; ++i) {
      clock.advance_by(50 * kUs);
      a->send(numbered(0x55, i));
    }
    std::vector<std::pair<std::int64_t, std::uint32_t>> seen;
    for (const Frame& f : drain(*b)) seen.emplace_back(f.t_ns, number_of(f));
    return seen;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
}

TEST(SimBus, DropRateWithinStatisticalBounds) {
  constexpr int kFrames = 20000;
  constexpr double kP = 0.25;
  const double sigma = std::sqrt(kFrames * kP * (1 - kP));
  for (int seed = 1; seed <= 5; ++seed) {
    SimClock clock;
    std::string uri = "sim:drops?drop=0.25&seed=" + std::to_string(seed);
    auto a = open_bus(uri, on(clock));
    auto b = open_bus(uri, on(clock));
    auto c = open_bus(uri, on(clock));
    for (std::uint32_t i = 0; i < kFrames; ++i) a->send(numbered(0x1, i));
    auto got = drain(*b);
    EXPECT_EQ(got.size() + b->stats().dropped, static_cast<std::size_t>(kFrames));
    EXPECT_NEAR(static_cast<double>(b->stats().dropped), kFrames * kP, 5 * sigma) << seed;
    // A drop is a bus event: every receiver misses the same frames.
    auto at_c = drain(*c);
    ASSERT_EQ(at_c.size(), got.size());
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(number_of(at_c[i]), number_of(got[i]));
  }
  SimClock clock;
  auto all = open_bus("sim:dropall?drop=1", on(clock));
  auto rx = open_bus("sim:dropall", on(clock));
  for (std::uint32_t i = 0; i < 100; ++i) all->send(numbered(0x1, i));
  EXPECT_TRUE(drain(*rx).empty());
  EXPECT_EQ(rx->stats().dropped, 100u);
  EXPECT_EQ(all->stats().sent, 100u);
}

TEST(SimBus, CorruptionFlipsExactlyOneBit) {
  SimClock clock;
  auto a = open_bus("sim:corrupt?corrupt=1&seed=3", on(clock));
  auto b = open_bus("sim:corrupt", on(clock));
  std::mt19937_64 rng(11);
  std::vector<Frame> sent;
  for (int i = 0; i < 2000; ++i) {
    Frame f;
    f.id = static_cast<std::uint32_t>(i & 0x7FF);
    if (i % 3 == 0) {
      f.fd = true;
      f.len = 64;
    } else {
      f.len = static_cast<std::uint8_t>(1 + rng() % 8);
    }
    for (std::size_t k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(rng());
    sent.push_back(f);
    a->send(f);
  }
  auto got = drain(*b);
  ASSERT_EQ(got.size(), sent.size());
  std::vector<int> bit_hits(64 * 8, 0);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].id, sent[i].id);
    EXPECT_EQ(got[i].len, sent[i].len);
    int flipped = 0;
    for (std::size_t k = 0; k < kMaxFdLen; ++k) {
      int d = std::popcount(static_cast<unsigned>(got[i].data[k] ^ sent[i].data[k]));
      if (d) {
        EXPECT_LT(k, sent[i].len) << "a bit outside the payload changed";
        for (int bit = 0; bit < 8; ++bit)
          if ((got[i].data[k] ^ sent[i].data[k]) >> bit & 1) ++bit_hits[k * 8 + bit];
      }
      flipped += d;
    }
    EXPECT_EQ(flipped, 1) << i;
  }
  // Bits are spread over the whole payload, not always the first one.
  int distinct = 0;
  for (int h : bit_hits) distinct += h > 0;
  EXPECT_GT(distinct, 300);

  // Frames without payload are left alone; a partial rate corrupts about that share.
  auto c = open_bus("sim:corrupt2?corrupt=0.3&seed=4", on(clock));
  auto d = open_bus("sim:corrupt2", on(clock));
  Frame rtr;
  rtr.id = 0x10;
  rtr.rtr = true;
  rtr.len = 8;
  c->send(rtr);
  Frame empty;
  empty.id = 0x11;
  c->send(empty);
  auto first = drain(*d);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(first[0].data, rtr.data);
  EXPECT_EQ(first[1].data, empty.data);
  int corrupted = 0;
  for (std::uint32_t i = 0; i < 10000; ++i) c->send(numbered(0x12, i));
  std::uint32_t i = 0;
  for (const Frame& f : drain(*d)) corrupted += number_of(f) != i++;
  EXPECT_NEAR(corrupted, 3000, 5 * std::sqrt(10000 * 0.3 * 0.7));
}

TEST(SimBus, FiltersApplyPerEndpoint) {
  SimClock clock;
  auto tx = open_bus("sim:filters", on(clock));
  auto tracks = open_bus("sim:filters", on(clock));
  auto ext_only = open_bus("sim:filters", on(clock));
  auto everything = open_bus("sim:filters", on(clock));
  tracks->set_filters({parse_filter("180:7F0")});
  ext_only->set_filters({parse_filter("00000000:80000000")});
  for (std::uint32_t id : {0x17Fu, 0x180u, 0x18Fu, 0x190u}) tx->send(numbered(id, id));
  tx->send(make_frame(0x18DAF110, "01", true));
  auto t = drain(*tracks);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].id, 0x180u);
  EXPECT_EQ(t[1].id, 0x18Fu);
  auto e = drain(*ext_only);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].id, 0x18DAF110u);
  EXPECT_EQ(drain(*everything).size(), 5u);
  // Filtered-out frames are not losses.
  EXPECT_EQ(tracks->stats().dropped, 0u);
  tracks->set_filters({});
  tx->send(numbered(0x7FF, 0));
  EXPECT_EQ(drain(*tracks).size(), 1u);
}

TEST(SimBus, ErrorFramesOnlyWhenEnabled) {
  SimClock clock;
  auto tx = open_bus("sim:errors", on(clock));
  auto plain = open_bus("sim:errors", on(clock));
  auto errs = open_bus("sim:errors?error_frames=1", on(clock));
  errs->set_filters({parse_filter("7FF:7FF")});
  Frame err;
  err.error = true;
  err.id = 0x040;  // CAN_ERR_BUSOFF
  err.len = 8;
  tx->send(err);
  EXPECT_TRUE(drain(*plain).empty());
  auto got = drain(*errs);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].error);
}

TEST(SimBus, ImpairmentsBelongToTheBus) {
  {
    auto a = open_bus("sim:clash?drop=0.1&latency_us=5");
    auto same = open_bus("sim:clash?drop=0.1");
    auto plain = open_bus("sim:clash");
    std::string msg = sim_open_error("sim:clash?drop=0.2");
    EXPECT_NE(msg.find("key 'drop'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("already open with drop=0.1"), std::string::npos) << msg;
    EXPECT_NE(sim_open_error("sim:clash?latency_us=6").find("latency_us=5"), std::string::npos);
  }
  // Once every endpoint has closed the bus is gone and may come back with new values.
  EXPECT_NO_THROW(open_bus("sim:clash?drop=0.2"));
}

TEST(SimBus, RejectsInvalidFrames) {
  SimClock clock;
  auto a = open_bus("sim:invalid", on(clock));
  Frame f;
  f.id = 0x800;
  EXPECT_THROW(a->send(f), std::invalid_argument);
  f.id = 1;
  f.len = 9;
  EXPECT_THROW(a->send(f), std::invalid_argument);
  EXPECT_EQ(a->stats().sent, 0u);
}

TEST(SimBus, QueueOfAReaderThatNeverReadsIsBounded) {
  SimClock clock;
  auto a = open_bus("sim:bounded", on(clock));
  auto idle = open_bus("sim:bounded", on(clock));
  for (std::uint32_t i = 0; i < 70000; ++i) a->send(numbered(0x1, i));
  EXPECT_EQ(idle->stats().dropped, 70000u - 65536u);
  EXPECT_EQ(drain(*idle).size(), 65536u);
}

TEST(SimBus, RealClockWaitsForTheFrame) {
  auto rx = open_bus("sim:realtime");
  auto tx = open_bus("sim:realtime");
  EXPECT_FALSE(rx->receive(rx->clock().now_ns() - 1));
  std::thread sender([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    tx->send(make_frame(0x77, "01"));
  });
  // Generous deadline: the receive must return with the frame, not at the deadline.
  auto got = rx->receive(rx->clock().now_ns() + 30'000'000'000);
  sender.join();
  ASSERT_TRUE(got);
  EXPECT_EQ(got->id, 0x77u);
  EXPECT_LE(got->t_ns, rx->clock().now_ns());
}

TEST(SimBus, ExtremeDeadlinesOnARealClock) {
  auto rx = open_bus("sim:extremes");
  auto tx = open_bus("sim:extremes");
  EXPECT_FALSE(rx->receive(INT64_MIN));
  tx->send(make_frame(0x9, ""));
  auto got = rx->receive(INT64_MAX);  // "forever": returns as soon as the frame is due
  ASSERT_TRUE(got);
  EXPECT_EQ(got->id, 0x9u);
}

TEST(SimBus, RealClockHoldsFramesUntilTheirDeliveryTime) {
  auto tx = open_bus("sim:future?latency_us=3600000000");  // an hour
  auto rx = open_bus("sim:future");
  tx->send(make_frame(0x1, ""));
  EXPECT_FALSE(rx->receive(rx->clock().now_ns()));
}

TEST(SimBus, ConcurrentSendersAllArrive) {
  auto rx = open_bus("sim:threads");
  std::vector<std::unique_ptr<Bus>> txs;
  for (int t = 0; t < 4; ++t) txs.push_back(open_bus("sim:threads"));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (std::uint32_t i = 0; i < 1000; ++i) txs[static_cast<std::size_t>(t)]->send(numbered(static_cast<std::uint32_t>(t), i));
    });
  std::vector<std::uint32_t> next(4, 0);
  int total = 0;
  while (total < 4000) {
    auto f = rx->receive(rx->clock().now_ns() + 30'000'000'000);
    ASSERT_TRUE(f);
    // Per sender, zero latency keeps send order.
    EXPECT_EQ(number_of(*f), next[f->id]++);
    ++total;
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(rx->stats().received, 4000u);
}
