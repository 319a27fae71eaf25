// The codec against exact known frames and against an independent bit-by-bit reference
// decoder, for every message of every third-party DBC.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <array>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>

#include "sail/can/codec.hpp"
#include "sail/can/dbc.hpp"
#include "sail/can/integrity.hpp"

namespace fs = std::filesystem;
using namespace sail::can;

namespace {

// The DBC bit numbering, one bit at a time: obviously right, deliberately slow.
std::uint64_t reference_bits(const Signal& s, const std::uint8_t* d) {
  std::uint64_t v = 0;
  if (s.byte_order == ByteOrder::little_endian) {
    for (std::uint32_t i = 0; i < s.length; ++i) {
      std::uint32_t bit = s.start_bit + i;
      v |= static_cast<std::uint64_t>((d[bit / 8] >> (bit % 8)) & 1) << i;
    }
  } else {
    std::uint32_t bit = s.start_bit;  // MSB first, walking the Motorola sawtooth
    for (std::uint32_t i = 0; i < s.length; ++i) {
      v = (v << 1) | ((d[bit / 8] >> (bit % 8)) & 1);
      if (bit % 8 == 0) bit += 15;
      else --bit;
    }
  }
  return v;
}

// Integers scale as the codec documents: raw / k when the factor is 1/k, else raw * factor.
double scaled(const Signal& s, double raw) {
  if (s.factor > 0 && s.factor < 1) {
    double k = std::round(1.0 / s.factor);
    if (k <= 1e15 && std::fabs(k * s.factor - 1.0) < 1e-12) return raw / k + s.offset;
  }
  return raw * s.factor + s.offset;
}

double reference_value(const Signal& s, std::uint64_t bits) {
  if (s.value_type == ValueType::float32) {
    std::uint32_t u = static_cast<std::uint32_t>(bits);
    float f;
    std::memcpy(&f, &u, 4);
    return static_cast<double>(f) * s.factor + s.offset;
  }
  if (s.value_type == ValueType::float64) {
    double f;
    std::memcpy(&f, &bits, 8);
    return f * s.factor + s.offset;
  }
  if (s.is_signed && s.length < 64 && (bits >> (s.length - 1)) & 1) {
    auto r = static_cast<std::int64_t>(bits | ~((1ull << s.length) - 1));
    return scaled(s, static_cast<double>(r));
  }
  if (s.is_signed) return scaled(s, static_cast<double>(static_cast<std::int64_t>(bits)));
  return scaled(s, static_cast<double>(bits));
}

// A frame of the message's kind and length with random payload bytes.
Frame random_frame(const CompiledMessage& m, std::mt19937_64& rng) {
  Frame f;
  f.id = m.message->id;
  f.extended = m.message->extended;
  f.fd = m.message->fd;
  f.len = static_cast<std::uint8_t>(m.message->fd ? fd_round_up(m.message->length) : m.message->length);
  for (std::size_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
  return f;
}

// Every corpus DBC but the one meant to be rejected.
std::vector<std::string> corpus_files(const fs::path& root) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    auto ext = e.path().extension().string();
    if ((ext == ".dbc" || ext == ".DBC") && e.path().filename() != "bad_message_length.dbc") out.push_back(e.path().string());
  }
  return out;
}

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

Database motohawk() {
  fs::path p = fs::path(SAIL_SHARED_DIR) / "data/dbc/cantools/motohawk.dbc";
  return parse_dbc_file(p.string());
}

}  // namespace

TEST(Codec, ToyotaSpeedFrameDecodesExactly) {
  const char* dbc = R"(VERSION ""
BO_ 180 SPEED: 8 XXX
 SG_ ENCODER : 39|8@0+ (1,0) [0|255] "" XXX
 SG_ SPEED : 47|16@0+ (0.01,0) [0|250] "km/h" XXX
 SG_ CHECKSUM : 63|8@0+ (1,0) [0|255] "" XXX
)";
  Codec codec(parse_dbc_text(dbc, "speed.dbc"));
  Frame f = make_frame(180, "00000000dd057e1c");
  auto values = codec.decode(f);
  ASSERT_EQ(values.size(), 3u);
  EXPECT_EQ(values[0].raw, 0xdd);
  EXPECT_EQ(values[1].raw, 0x057e);
  EXPECT_DOUBLE_EQ(values[1].value, 14.06);
  EXPECT_EQ(format_number(values[1].value), "14.06");
  // 1254 * 0.01 is 12.540000000000001 in binary; the codec divides by 100 instead.
  EXPECT_EQ(format_number(codec.decode(make_frame(180, "0000000000049E00"))[1].value), "11.82");
  EXPECT_EQ(format_number(codec.decode(make_frame(180, "000000000004E600"))[1].value), "12.54");
  EXPECT_EQ(values[2].raw, 0x1c);
  EXPECT_EQ(toyota_checksum(f), 0x1c);
}

TEST(Codec, CantoolsMotohawkExample) {
  if (!fs::exists(fs::path(SAIL_SHARED_DIR) / "data/dbc/cantools/motohawk.dbc")) GTEST_SKIP() << "../shared absent";
  Codec codec(motohawk());
  // cantools' README: Temperature 250.55, AverageRadius 3.2, Enable 1 -> c0 06 e0 00 ...
  auto r = codec.encode("ExampleMessage", {{"Temperature", 250.55}, {"AverageRadius", 3.2}, {"Enable", std::string("Enabled")}});
  EXPECT_EQ(to_cansend(r.frame), "1F0#C006E00000000000");
  auto v = codec.decode(r.frame);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].signal->name, "Temperature");
  EXPECT_EQ(v[0].raw, 55);
  EXPECT_EQ(format_number(v[0].value), "250.55");
  EXPECT_EQ(v[1].raw, 32);
  ASSERT_NE(v[2].label, nullptr);
  EXPECT_EQ(*v[2].label, "Enabled");
}

TEST(Codec, EncodeSaturatesAndStrictRefuses) {
  const char* dbc = R"(VERSION ""
BO_ 835 ACC_CONTROL: 8 XXX
 SG_ ACCEL_CMD : 7|16@0- (0.001,0) [-3.5|2] "m/s^2" XXX
 SG_ CHECKSUM : 63|8@0+ (1,0) [0|255] "" XXX
)";
  Codec codec(parse_dbc_text(dbc, "acc.dbc"));
  auto r = codec.encode("ACC_CONTROL", {{"ACCEL_CMD", -9.0}});
  ASSERT_EQ(r.saturated.size(), 1u);
  EXPECT_EQ(codec.decode(r.frame)[0].value, -3.5);
  auto ok = codec.encode("ACC_CONTROL", {{"ACCEL_CMD", -0.5}});
  EXPECT_EQ(codec.decode(ok.frame)[0].raw, -500);
  EXPECT_EQ(to_cansend(ok.frame).substr(0, 8), "343#FE0C");
  try {
    codec.encode("ACC_CONTROL", {{"ACCEL_CMD", 2.5}}, {.strict = true});
    FAIL() << "no throw";
  } catch (const EncodeError& e) {
    EXPECT_STREQ(e.what(), "ACC_CONTROL.ACCEL_CMD: 2.5 is out of range [-3.5, 2] or its 16-bit field");
  }
  EXPECT_THROW(codec.encode("ACC_CONTROL", {{"NOPE", 1.0}}, {.strict = true}), EncodeError);
  // 0.0005 rounds to 1 (half away from zero), -0.0004 to 0.
  EXPECT_EQ(codec.decode(codec.encode("ACC_CONTROL", {{"ACCEL_CMD", 0.0005}}).frame)[0].raw, 1);
  EXPECT_EQ(codec.decode(codec.encode("ACC_CONTROL", {{"ACCEL_CMD", -0.0004}}).frame)[0].raw, 0);
}

TEST(Codec, ShortFrameIsRefused) {
  const char* dbc = "BO_ 1 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n";
  Codec codec(parse_dbc_text(dbc, "x.dbc"));
  DecodeStatus st;
  auto v = codec.decode(make_frame(1, "0102"), &st);
  EXPECT_TRUE(v.empty());
  EXPECT_EQ(st, DecodeStatus::short_frame);
  codec.decode(make_frame(2, "01"), &st);
  EXPECT_EQ(st, DecodeStatus::unknown_message);
}

TEST(Codec, SimpleAndExtendedMultiplexing) {
  const char* dbc = R"(VERSION ""
BO_ 2147483948 MUX: 8 X
 SG_ SW M : 0|4@1+ (1,0) [0|15] "" X
 SG_ A m0 : 8|8@1+ (1,0) [0|255] "" X
 SG_ B m1 : 8|8@1- (1,0) [-128|127] "" X
 SG_ SUB m2M : 8|4@1+ (1,0) [0|15] "" X
 SG_ C : 16|8@1+ (1,0) [0|255] "" X
 SG_ D m2 : 24|8@1+ (1,0) [0|255] "" X
SG_MUL_VAL_ 2147483948 D SUB 3-5, 9-9;
SG_MUL_VAL_ 2147483948 SUB SW 2-2;
)";
  Database db = parse_dbc_text(dbc, "mux.dbc");
  ASSERT_EQ(db.messages.size(), 1u);
  EXPECT_TRUE(db.messages[0].extended);
  EXPECT_EQ(db.messages[0].id, 300u);
  Codec codec(std::move(db));
  auto names = [&](const std::string& hex) {
    Frame f = make_frame(300, hex, true);
    std::string out;
    for (const auto& v : codec.decode(f)) out += v.signal->name + "=" + std::to_string(v.raw) + " ";
    return out;
  };
  EXPECT_EQ(names("0011223300000000"), "SW=0 A=17 C=34 ");
  EXPECT_EQ(names("01FF223300000000"), "SW=1 B=-1 C=34 ");
  EXPECT_EQ(names("0204223300000000"), "SW=2 SUB=4 C=34 D=51 ");
  EXPECT_EQ(names("0206223300000000"), "SW=2 SUB=6 C=34 ");
  EXPECT_EQ(names("0209223300000000"), "SW=2 SUB=9 C=34 D=51 ");
  // Encoding writes only the selected signals.
  auto r = codec.encode("MUX", {{"SW", 1.0}, {"A", 5.0}, {"B", -2.0}, {"C", 7.0}});
  EXPECT_EQ(to_cansend(r.frame), "0000012C#01FE070000000000");
  ASSERT_EQ(r.ignored.size(), 1u);
  EXPECT_EQ(r.ignored[0], "A");
}

// A message of many signals (switches found by a hashed name index, not a scan per
// signal) decodes as a short one: the switch written last still selects.
TEST(Codec, ManyMultiplexedSignalsSwitchLast) {
  std::string dbc = "BO_ 100 MANY: 8 X\n";
  for (int i = 0; i < 1000; ++i) dbc += " SG_ S" + std::to_string(i) + " m" + std::to_string(i) + " : 8|8@1+ (1,0) [0|255] \"\" X\n";
  dbc += " SG_ SW M : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ SUB m7M : 16|8@1+ (1,0) [0|0] \"\" X\n SG_ T : 24|8@1+ (1,0) [0|0] \"\" X\n";
  dbc += "SG_MUL_VAL_ 100 S999 SUB 5-5;\n";
  Codec codec(parse_dbc_text(dbc, "many.dbc"));
  auto names = [&](const std::string& hex) {
    std::string out;
    for (const auto& v : codec.decode(make_frame(100, hex))) out += v.signal->name + "=" + std::to_string(v.raw) + " ";
    return out;
  };
  EXPECT_EQ(names("2A11050900000000"), "S42=17 SW=42 T=9 ");
  EXPECT_EQ(names("0711050900000000"), "S7=17 S999=17 SW=7 SUB=5 T=9 ");
  EXPECT_EQ(names("0711060900000000"), "S7=17 SW=7 SUB=6 T=9 ");
}

TEST(Codec, FloatsAndWideSignals) {
  const char* dbc = R"(VERSION ""
BO_ 10 F: 24 X
 SG_ F32 : 0|32@1- (1,0) [0|0] "" X
 SG_ F64 : 39|64@0- (1,0) [0|0] "" X
 SG_ U64 : 101|60@1+ (1,0) [0|0] "" X
SIG_VALTYPE_ 10 F32 : 1;
SIG_VALTYPE_ 10 F64 : 2;
)";
  Codec codec(parse_dbc_text(dbc, "f.dbc"));
  auto r = codec.encode("F", {{"F32", 1.5}, {"F64", -2.25e100}, {"U64", 1152921504606846975.0}});
  EXPECT_TRUE(r.frame.fd);
  EXPECT_EQ(r.frame.len, 24);
  auto v = codec.decode(r.frame);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].value, 1.5);
  EXPECT_EQ(v[1].value, -2.25e100);
  EXPECT_EQ(static_cast<std::uint64_t>(v[2].raw), (1ull << 60) - 1);
}

// Every message of every corpus file: the codec agrees with the bit-by-bit reference on
// random frames, and encode(decode(frame)) reproduces every signal's bits.
TEST(Codec, CorpusRandomFramesMatchReference) {
  fs::path root = fs::path(SAIL_SHARED_DIR) / "data" / "dbc";
  if (!fs::exists(root)) GTEST_SKIP() << "../shared/data/dbc is absent";
  std::mt19937_64 rng(20201212);
  std::size_t checked = 0;
  for (const auto& path : corpus_files(root)) {
    SCOPED_TRACE(path);
    Codec codec(parse_dbc_file(path));
    for (const auto& m : codec.messages()) {
      std::vector<double> values(m.size());
      std::vector<std::uint8_t> active(m.size());
      std::vector<std::int64_t> raws(m.size());
      for (int trial = 0; trial < 50; ++trial) {
        Frame f = random_frame(m, rng);
        ASSERT_EQ(codec.decode(m, f, values.data(), active.data(), raws.data()), DecodeStatus::ok);
        for (std::size_t i = 0; i < m.size(); ++i) {
          const Signal& s = m.signal(i);
          std::uint64_t bits = reference_bits(s, f.data.data());
          ASSERT_TRUE(same(values[i], reference_value(s, bits))) << m.message->name << "." << s.name;
          ASSERT_EQ(extract_bits(m.plans[i], f.data.data()), bits) << m.message->name << "." << s.name;
          // Bits written back land exactly where the reference reads them.
          Frame g = f;
          std::uint64_t other = static_cast<std::uint64_t>(rng()) & m.plans[i].mask;
          insert_bits(m.plans[i], other, g.data.data());
          ASSERT_EQ(reference_bits(s, g.data.data()), other) << m.message->name << "." << s.name;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 10000u);
}

// decode -> encode reproduces every active signal's bits, for every message of the corpus
// (integers through the 52-bit double path and the wide path alike; floats bit-exact).
TEST(Codec, CorpusEncodeOfDecodedValuesIsLossless) {
  fs::path root = fs::path(SAIL_SHARED_DIR) / "data" / "dbc";
  if (!fs::exists(root)) GTEST_SKIP() << "../shared/data/dbc is absent";
  std::mt19937_64 rng(99);
  std::size_t checked = 0;
  for (const auto& path : corpus_files(root)) {
    SCOPED_TRACE(path);
    Codec codec(parse_dbc_file(path));
    for (const auto& m : codec.messages()) {
      std::vector<double> values(m.size());
      std::vector<std::uint8_t> active(m.size());
      std::vector<std::int64_t> raws(m.size());
      for (int trial = 0; trial < 20; ++trial) {
        Frame f = random_frame(m, rng);
        codec.decode(m, f, values.data(), active.data(), raws.data());
        // Messages whose active signals share bits (seen in J1939 files) encode the later
        // one over the earlier: no round trip to promise there.
        bool overlap = false;
        std::array<std::uint8_t, 64> used{};
        for (std::size_t i = 0; i < m.size() && !overlap; ++i) {
          if (!active[i]) continue;
          std::array<std::uint8_t, 64> mine{};
          insert_bits(m.plans[i], ~0ull, mine.data());
          for (std::size_t b = 0; b < 64; ++b) overlap |= (used[b] & mine[b]) != 0, used[b] |= mine[b];
        }
        if (overlap) continue;
        Frame g;
        codec.encode(m, values.data(), g);
        for (std::size_t i = 0; i < m.size(); ++i) {
          if (!active[i]) continue;
          const SignalPlan& p = m.plans[i];
          // A factor whose products are not exact in binary (or NaN payloads of floats)
          // can not promise the round trip; everything the bench uses can.
          if (p.value_type == ValueType::integer && p.divisor == 0 && p.factor != std::round(p.factor) && p.factor != 0.5 &&
              p.factor != 0.25 && p.factor != 0.125)
            continue;
          if (p.value_type != ValueType::integer && std::isnan(values[i])) continue;
          if (p.factor == 0) continue;
          // A double holds integers exactly up to 53 bits; wider raw values are exact
          // through the raw API (decode's raw array), not through physical doubles.
          if (p.value_type == ValueType::integer && p.length > 53) continue;
          // Values outside the DBC's [min|max] are saturated on encode, by design.
          if (p.minimum < p.maximum && (values[i] < p.minimum || values[i] > p.maximum)) continue;
          ASSERT_EQ(extract_bits(p, g.data.data()), extract_bits(p, f.data.data())) << m.message->name << "." << m.signal(i).name;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 20000u);
}

// The one-word encode (CompiledMessage::word_only) writes exactly the frame the general
// per-signal path writes, for every message of the corpus and the project DBC that
// qualifies, with values in range, out of range and NaN.
TEST(Codec, WordEncodeMatchesGeneralPath) {
  fs::path root = fs::path(SAIL_SHARED_DIR) / "data" / "dbc";
  std::vector<std::string> files;
  if (fs::exists(root))
    for (const auto& p : corpus_files(root)) files.push_back(p);
  files.push_back(std::string(SAIL_SOURCE_DIR) + "/dbc/toyota_rav4_tss2.dbc");
  std::mt19937_64 rng(424242);
  std::size_t word_messages = 0, frames = 0;
  for (const auto& path : files) {
    SCOPED_TRACE(path);
    Codec codec(parse_dbc_file(path));
    for (const auto& m : codec.messages()) {
      if (!m.word_only) continue;
      ++word_messages;
      CompiledMessage general = m;
      general.word_only = false;
      std::vector<double> values(m.size());
      for (int trial = 0; trial < 40; ++trial) {
        for (std::size_t i = 0; i < m.size(); ++i) {
          const SignalPlan& p = m.plans[i];
          const double lo = p.minimum < p.maximum ? p.minimum : p.offset + p.factor * static_cast<double>(p.raw_min);
          const double hi = p.minimum < p.maximum ? p.maximum : p.offset + p.factor * static_cast<double>(p.raw_max);
          const double span = hi - lo;
          std::uniform_real_distribution<double> u(lo - 0.1 * span, hi + 0.1 * span);
          values[i] = trial % 13 == 12 && i == 0 ? std::nan("") : u(rng);
        }
        Frame a, b;
        a.data.fill(0xA5);  // garbage the encode must overwrite
        b.data.fill(0x5A);
        const int sat_a = codec.encode(m, values.data(), a);
        const int sat_b = codec.encode(general, values.data(), b);
        ASSERT_EQ(sat_a, sat_b) << m.message->name;
        ASSERT_EQ(a.len, b.len) << m.message->name;
        ASSERT_EQ(a.data, b.data) << m.message->name;
        ++frames;
      }
    }
  }
  EXPECT_GT(word_messages, 20u);
  EXPECT_EQ(frames, word_messages * 40);
}

// with_signal_bits on the payload word stamps a field exactly where insert_bits writes it.
TEST(Codec, WithSignalBitsMatchesInsertBits) {
  Codec codec(parse_dbc_file(std::string(SAIL_SOURCE_DIR) + "/dbc/toyota_rav4_tss2.dbc"));
  std::mt19937_64 rng(7);
  std::size_t checked = 0;
  for (const auto& m : codec.messages()) {
    for (const auto& p : m.plans) {
      if (p.word_shift < 0) continue;
      for (int trial = 0; trial < 20; ++trial) {
        std::array<std::uint8_t, 64> bytes{};
        for (auto& x : bytes) x = static_cast<std::uint8_t>(rng());
        const std::uint64_t bits = rng();
        std::uint64_t w;
        std::memcpy(&w, bytes.data(), 8);
        w = with_signal_bits(w, p, bits);
        insert_bits(p, bits, bytes.data());
        std::uint64_t expect;
        std::memcpy(&expect, bytes.data(), 8);
        ASSERT_EQ(w, expect) << m.message->name;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000u);
}

TEST(DecodedCsv, CountsEachKindOfFrameItLeavesOut) {
  // Frames of other ids, of messages not selected and too short to decode used to vanish
  // uncounted (dropped() said 0).
  const char* dbc = R"(VERSION ""
BO_ 256 M: 2 X
 SG_ S : 0|16@1+ (1,0) [0|0] "" X
BO_ 257 N: 1 X
 SG_ T : 0|8@1+ (1,0) [0|0] "" X
)";
  Codec codec(parse_dbc_text(dbc, "m.dbc"));
  std::string path = (fs::temp_directory_path() / ("sail_decoded_csv_" + std::to_string(::getpid()) + ".csv")).string();
  DecodedCsvOptions o;
  o.messages = {"M"};
  auto w = make_decoded_csv_writer(path, codec, o);
  w->write(make_frame(256, "0100"));
  w->write(make_frame(0x200, "01"));
  w->write(make_frame(257, "01"));
  w->write(make_frame(257, "02"));
  w->write(make_frame(256, "01"));
  w->close();
  EXPECT_EQ(w->dropped(), 4u);
  EXPECT_EQ(w->dropped_reasons(), "1 not in the DBC, 2 not among the selected messages, 1 shorter than its message");
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "t,M.S\n0.000000,1\n");
  fs::remove(path);
}
