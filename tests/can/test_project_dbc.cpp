// dbc/toyota_rav4_tss2.dbc, the bench's own DBC: every signal decodes exactly as
// opendbc's RAV4 TSS2 files decode it, and every message has a cycle time.
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <filesystem>
#include <random>

#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"

namespace fs = std::filesystem;
using namespace sail::can;

namespace {
Database project_dbc() {
  return parse_dbc_file(std::string(SAIL_SOURCE_DIR) + "/dbc/toyota_rav4_tss2.dbc",
                        DbcParseOptions{.strict = true, .resolve_imports = true, .on_warning = {}, .on_skipped = {}});
}
}  // namespace

TEST(ProjectDbc, ParsesStrictlyWithCycleTimes) {
  Database db = project_dbc();
  // The message set of PAPER_FACTS.md: 8 messages plus TRACK_A_0..15.
  EXPECT_EQ(db.messages.size(), 24u);
  for (std::uint32_t id : {0x343u, 0x1D2u, 0x1D3u, 0xB4u, 0xAAu, 0x365u, 0x226u, 0x2C1u}) EXPECT_NE(db.find(id, false), nullptr) << id;
  for (std::uint32_t id = 0x180; id <= 0x18F; ++id) EXPECT_NE(db.find(id, false), nullptr) << id;
  for (const auto& m : db.messages) {
    ASSERT_TRUE(m.cycle_time_s.has_value()) << m.name;
    EXPECT_GT(*m.cycle_time_s, 0.0);
  }
  EXPECT_DOUBLE_EQ(*db.find("ACC_CONTROL")->cycle_time_s, 0.033);
  EXPECT_DOUBLE_EQ(*db.find("WHEEL_SPEEDS")->cycle_time_s, 0.012);
  EXPECT_DOUBLE_EQ(*db.find("BRAKE_MODULE")->cycle_time_s, 0.025);
  EXPECT_EQ(checksum_scheme_for(*db.find("SPEED"), ""), "toyota");
  EXPECT_EQ(checksum_scheme_for(*db.find("WHEEL_SPEEDS"), ""), "");
}

TEST(ProjectDbc, DecodesIdenticallyToOpendbc) {
  fs::path pt = fs::path(SAIL_SHARED_DIR) / "data/dbc/opendbc/toyota_nodsu_pt.dbc";
  fs::path adas = fs::path(SAIL_SHARED_DIR) / "data/dbc/opendbc/toyota_tss2_adas.dbc";
  if (!fs::exists(pt) || !fs::exists(adas)) GTEST_SKIP() << "../shared/data/dbc/opendbc is absent";
  Codec ours(project_dbc());
  Codec ref_pt(parse_dbc_file(pt.string()));
  Codec ref_adas(parse_dbc_file(adas.string()));
  std::mt19937_64 rng(7);
  std::size_t compared = 0;
  for (const auto& m : ours.messages()) {
    const Codec& ref = m.message->id >= 0x180 && m.message->id <= 0x18F ? ref_adas : ref_pt;
    const CompiledMessage* r = ref.find(m.message->id, false);
    ASSERT_NE(r, nullptr) << m.message->name << " is not in opendbc";
    EXPECT_EQ(r->message->name, m.message->name);
    EXPECT_EQ(r->message->length, m.message->length);
    std::vector<double> a(m.size()), b(r->size());
    for (int trial = 0; trial < 2000; ++trial) {
      Frame f;
      f.id = m.message->id;
      f.len = static_cast<std::uint8_t>(m.message->length);
      for (std::size_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
      ASSERT_EQ(ours.decode(m, f, a.data()), DecodeStatus::ok);
      ASSERT_EQ(ref.decode(*r, f, b.data()), DecodeStatus::ok);
      for (std::size_t i = 0; i < m.size(); ++i) {
        int j = r->index_of(m.signal(i).name);
        ASSERT_GE(j, 0) << m.message->name << "." << m.signal(i).name << " is not in opendbc";
        ASSERT_EQ(a[i], b[static_cast<std::size_t>(j)]) << m.message->name << "." << m.signal(i).name;
        ++compared;
      }
    }
    for (std::size_t i = 0; i < m.size(); ++i) {
      const Signal& s = m.signal(i);
      const Signal& o = r->signal(static_cast<std::size_t>(r->index_of(s.name)));
      for (const auto& [v, label] : s.choices) EXPECT_EQ(o.choices.at(v), label) << s.name;
    }
  }
  EXPECT_EQ(compared, 2000u * 149u);
}

TEST(ProjectDbc, EncodedFramesCarryValidToyotaChecksums) {
  Codec codec(project_dbc());
  MessageMonitor monitor(codec, MessageMonitor::Options{.default_checksum = "", .counter_signal = "COUNTER",
                                                         .timeout_cycles = 10, .learn_frames = 20});
  const CompiledMessage* speed = codec.find("SPEED");
  Frame f = codec.encode(*speed, {{"SPEED", 14.06}, {"ENCODER", 221.0}}).frame;
  apply_checksum(f, *speed, "");
  EXPECT_EQ(to_cansend(f), "0B4#00000000DD057E1C");  // the real frame of PAPER_FACTS.md
  f.t_ns = 1'000'000'000;
  EXPECT_EQ(monitor.on_frame(f), FrameVerdict::ok);
  EXPECT_TRUE(monitor.valid(0xB4, false, f.t_ns + 200'000'000));   // 10 cycles of 20 ms
  EXPECT_FALSE(monitor.valid(0xB4, false, f.t_ns + 200'000'001));
  f.data[7] ^= 1;
  f.t_ns += 20'000'000;
  EXPECT_EQ(monitor.on_frame(f), FrameVerdict::bad_checksum);
  EXPECT_FALSE(monitor.valid(0xB4, false, f.t_ns));
}

// The inline word decode (can::integer_word_physical, what the firmware reads its signals
// with) must give the codec's own values bit for bit, for every signal it accepts.
TEST(ProjectDbc, InlineWordDecodeIsTheCodecsDecode) {
  Codec codec(project_dbc());
  std::mt19937_64 rng(835);
  int checked = 0;
  for (const CompiledMessage& m : codec.messages()) {
    for (int trial = 0; trial < 500; ++trial) {
      Frame f;
      f.id = m.message->id;
      f.len = static_cast<std::uint8_t>(m.message->length);
      const std::uint64_t word = rng();
      std::memcpy(f.data.data(), &word, 8);
      const std::uint64_t be = __builtin_bswap64(word);
      for (const SignalPlan& p : m.plans) {
        if (!word_decodable(p)) continue;
        const double want = Codec::to_physical(p, extract_bits(p, f.data.data()));
        const double got = integer_word_physical(p, word, be);
        ASSERT_EQ(std::bit_cast<std::uint64_t>(got), std::bit_cast<std::uint64_t>(want)) << m.message->name;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 50000);  // most of the DBC's signals are word-decodable
}
