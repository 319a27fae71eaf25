#include <gtest/gtest.h>

#include "sail/can/integrity.hpp"

using namespace sail::can;

namespace {
const char* kDbc = R"(VERSION ""
BO_ 384 TRACK: 8 X
 SG_ COUNTER : 7|8@0+ (1,0) [0|255] "" X
 SG_ LONG_DIST : 15|15@0+ (0.01,0) [0|300] "m" X
 SG_ CHECKSUM : 63|8@0+ (1,0) [0|255] "" X
BO_ 100 PLAIN: 2 X
 SG_ A : 0|8@1+ (1,0) [0|255] "" X
BO_ 101 CUSTOM: 2 X
 SG_ CHECKSUM : 15|8@0+ (1,0) [0|255] "" X
BA_DEF_ BO_ "SailChecksum" STRING ;
BA_ "SailChecksum" BO_ 101 "xor";
)";

Frame track(Codec& codec, int counter, std::int64_t t_ns) {
  const CompiledMessage* m = codec.find("TRACK");
  Frame f = codec.encode(*m, {{"COUNTER", static_cast<double>(counter)}, {"LONG_DIST", 42.0}}).frame;
  apply_checksum(f, *m, "toyota");
  f.t_ns = t_ns;
  return f;
}
}  // namespace

TEST(Integrity, ToyotaChecksumOfTheRealFrame) {
  EXPECT_EQ(toyota_checksum(make_frame(180, "00000000dd057e1c")), 0x1c);
  // sum = 0xB4 (id) + 8 (len) + 0xdd + 0x05 + 0x7e = 0x21C
  EXPECT_EQ(toyota_checksum(make_frame(180, "00000000dd057e00")), 0x1c);
  EXPECT_EQ(toyota_checksum(make_frame(0x343, "0000000000000000")), (0x03 + 0x43 + 8) & 0xFF);
}

TEST(Integrity, CounterAndChecksumFailuresAreCountedAndInvalidate) {
  Codec codec(parse_dbc_text(kDbc, "t.dbc"));
  ChecksumRegistry reg = ChecksumRegistry::builtin();
  reg.add("xor", [](const Frame& f, const CompiledMessage&, int) -> std::uint64_t { return f.data[0] ^ 0xFF; });
  MessageMonitor mon(codec, MessageMonitor::Options{.default_checksum = "toyota", .counter_signal = "COUNTER",
                                                     .timeout_cycles = 10, .learn_frames = 5}, reg);
  std::int64_t t = 1'000'000'000;
  for (int i = 0; i < 10; ++i, t += 50'000'000) EXPECT_EQ(mon.on_frame(track(codec, (250 + i) % 256, t)), FrameVerdict::ok) << i;
  const MessageHealth* h = mon.health(384, false);
  ASSERT_NE(h, nullptr);
  EXPECT_TRUE(h->cycle_learned);
  EXPECT_NEAR(*h->cycle_s, 0.05, 1e-12);
  EXPECT_TRUE(mon.valid(384, false, t));
  // Skipped counter value.
  EXPECT_EQ(mon.on_frame(track(codec, 8, t)), FrameVerdict::bad_counter);
  EXPECT_FALSE(mon.valid(384, false, t));
  t += 50'000'000;
  EXPECT_EQ(mon.on_frame(track(codec, 9, t)), FrameVerdict::ok);
  EXPECT_TRUE(mon.valid(384, false, t));
  // Timeout after 10 learned cycles (0.5 s).
  EXPECT_TRUE(mon.valid(384, false, t + 500'000'000));
  EXPECT_FALSE(mon.valid(384, false, t + 500'000'001));
  Frame bad = track(codec, 10, t + 50'000'000);
  bad.data[1] ^= 0x40;
  EXPECT_EQ(mon.on_frame(bad), FrameVerdict::bad_checksum);
  Frame shortf = track(codec, 11, t + 100'000'000);
  shortf.len = 7;
  EXPECT_EQ(mon.on_frame(shortf), FrameVerdict::bad_length);
  EXPECT_EQ(h->bad_counter, 1u);
  EXPECT_EQ(h->bad_checksum, 1u);
  EXPECT_EQ(h->bad_length, 1u);
  EXPECT_EQ(mon.on_frame(make_frame(0x7FF, "00")), FrameVerdict::unknown_message);
}

TEST(Integrity, RegistryAddsSchemesNamedByTheDbc) {
  ChecksumRegistry reg = ChecksumRegistry::builtin();
  reg.add("xor", [](const Frame& f, const CompiledMessage&, int) -> std::uint64_t { return f.data[0] ^ 0xFF; });
  Codec codec(parse_dbc_text(kDbc, "t.dbc"));
  MessageMonitor mon(codec, MessageMonitor::Options{.default_checksum = "", .counter_signal = "", .timeout_cycles = 10, .learn_frames = 5}, reg);
  EXPECT_EQ(mon.on_frame(make_frame(101, "12ED")), FrameVerdict::ok);
  EXPECT_EQ(mon.on_frame(make_frame(101, "12EE")), FrameVerdict::bad_checksum);
  EXPECT_EQ(mon.on_frame(make_frame(100, "1234")), FrameVerdict::ok);  // no checksum signal
  // A scheme the registry lacks is refused up front, naming the message.
  try {
    MessageMonitor m2(codec, MessageMonitor::Options{.default_checksum = "", .counter_signal = "", .timeout_cycles = 10, .learn_frames = 5});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown checksum scheme 'xor' for CUSTOM");
  }
}
