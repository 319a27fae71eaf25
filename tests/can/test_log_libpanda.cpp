// libpanda CSV reading and writing, including the real RAV4 recording in ../shared.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "sail/can/log.hpp"
#include "log_test_util.hpp"

using namespace sail::can;
using namespace sail::can::test;

namespace {

std::string panda_hex(const Frame& f) { return payload_hex(f, /*upper=*/false); }

const std::string kSample = std::string(SAIL_SHARED_DIR) + "/data/drives/rav4_speed_libpanda.csv";

#define SKIP_WITHOUT_SAMPLE()                                                                  \
  if (!std::filesystem::exists(kSample))                                                       \
  GTEST_SKIP() << "reference data " << kSample << " is absent (../shared not laid out here)"

// Toyota's checksum: id bytes, length and every payload byte but the last.
bool toyota_checksum_ok(const Frame& f) {
  unsigned sum = (f.id >> 8) + (f.id & 0xFF) + f.len;
  for (std::size_t i = 0; i + 1 < f.len; ++i) sum += f.data[i];
  return f.len > 0 && (sum & 0xFF) == f.data[f.len - 1];
}

}  // namespace

TEST(LibpandaSample, ReadsEveryGoodRowAndNamesLine141) {
  SKIP_WITHOUT_SAMPLE();
  auto r = read_all(kSample, {}, LogFormat::libpanda);
  ASSERT_EQ(r.frames.size(), 947u);
  const Frame& first = r.frames.front();
  EXPECT_EQ(first.id, 180u);
  EXPECT_FALSE(first.extended);
  EXPECT_FALSE(first.fd);
  EXPECT_EQ(first.len, 8);
  EXPECT_EQ(panda_hex(first), "00000000dd057e1c");
  EXPECT_EQ(first.t_ns, 1580765128LL * 1000000000LL);
  EXPECT_EQ(first.bus.view(), "can0");

  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].line, 141u);
  EXPECT_EQ(r.errors[0].source, kSample);
  EXPECT_NE(r.errors[0].message.find("5.90E+90"), std::string::npos) << r.errors[0].message;
  EXPECT_NE(r.errors[0].message.find("expected 'Time,Bus,MessageID,Message,MessageLength'"), std::string::npos);
  EXPECT_EQ(r.stats.lines, 949u);
  EXPECT_EQ(r.stats.bad_lines, 1u);
  EXPECT_EQ(r.stats.skipped, 1u);  // the header
  EXPECT_EQ(r.stats.frames, 947u);
  // Sixteen all-digit payloads lost their leading zeros to a spreadsheet; the Toyota
  // checksum proves the restored bytes right.
  EXPECT_EQ(r.stats.repaired, 16u);
  for (const auto& f : r.frames) EXPECT_TRUE(toyota_checksum_ok(f)) << f.t_ns << " " << panda_hex(f);
}

TEST(LibpandaSample, StrictModeRefusesTheFileAtLine141) {
  SKIP_WITHOUT_SAMPLE();
  LogReadOptions opts;
  opts.strict = true;
  auto reader = open_log_reader(kSample, opts);
  std::size_t frames = 0;
  try {
    while (reader->next()) ++frames;
    FAIL() << "strict mode accepted the damaged line";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(e.error.line, 141u);
    EXPECT_NE(std::string(e.what()).find(":141:"), std::string::npos) << e.what();
  }
  EXPECT_EQ(frames, 139u);  // rows 2..140
}

TEST(LibpandaSample, ConvertsToCandumpAndBackLosslessly) {
  SKIP_WITHOUT_SAMPLE();
  auto r = read_all(kSample, {}, LogFormat::libpanda);
  std::string log = temp_path("rav4.log");
  {
    auto in = open_log_reader(kSample);
    auto out = open_log_writer(log, LogFormat::candump);
    while (auto f = in->next()) out->write(*f);
    out->close();
  }
  LogReadOptions opts;
  opts.strict = true;
  opts.format = LogFormat::candump;
  auto back = read_all(log, opts, LogFormat::libpanda);
  ASSERT_EQ(back.frames.size(), r.frames.size());
  for (std::size_t i = 0; i < r.frames.size(); ++i) EXPECT_EQ(back.frames[i], r.frames[i]) << "frame " << i;
}

TEST(LibpandaParse, ExactFields) {
  auto r = read_all(write_file("fields.csv",
                               "Time,Bus,MessageID,Message,MessageLength\r\n"
                               "1580765128.123456789,2,180,00000000dd057e1c,8\r\n"
                               "1580765128.5,0,4000,aabb,2\r\n"
                               "7,1,123456789,0011223344556677889900aabbccddeeff00112233445566778899aabbccddee,32\r\n"
                               "8,0,1,,0\r\n"), {}, LogFormat::libpanda);
  ASSERT_TRUE(r.errors.empty()) << r.errors[0].message;
  ASSERT_EQ(r.frames.size(), 4u);
  EXPECT_EQ(r.frames[0].t_ns, 1580765128123456789);
  EXPECT_EQ(r.frames[0].bus.view(), "can2");
  EXPECT_EQ(r.frames[0].id, 180u);
  EXPECT_EQ(panda_hex(r.frames[0]), "00000000dd057e1c");
  EXPECT_EQ(r.frames[1].t_ns, 1580765128500000000);
  EXPECT_TRUE(r.frames[1].extended);  // above 0x7FF
  EXPECT_EQ(r.frames[1].id, 4000u);
  EXPECT_EQ(r.frames[2].t_ns, 7000000000);
  EXPECT_TRUE(r.frames[2].fd);
  EXPECT_EQ(r.frames[2].len, 32);
  EXPECT_EQ(r.frames[2].id, 123456789u);
  EXPECT_EQ(r.frames[3].len, 0);
}

TEST(LibpandaParse, BusNamesFollowDefaultBus) {
  LogReadOptions opts;
  opts.default_bus = "vcan1";
  auto r = read_all(write_file("bus.csv", "Time,Bus,MessageID,Message,MessageLength\n1,0,1,00,1\n1,2,1,00,1\n"), opts,
                    LogFormat::libpanda);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[0].bus.view(), "vcan1");
  EXPECT_EQ(r.frames[1].bus.view(), "vcan3");
}

TEST(LibpandaParse, OtherColumnOrdersByHeader) {
  LogReadOptions opts;
  opts.format = LogFormat::libpanda;
  auto r = read_all(write_file("order.csv", "Bus,MessageID,Message,MessageLength,Time\n1,0x1b4,0x0102,2,3.25\n"), opts,
                    LogFormat::libpanda);
  ASSERT_TRUE(r.errors.empty()) << r.errors[0].message;
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].id, 0x1B4u);
  EXPECT_EQ(r.frames[0].bus.view(), "can1");
  EXPECT_EQ(r.frames[0].t_ns, 3250000000);
  EXPECT_EQ(panda_hex(r.frames[0]), "0102");
}

TEST(LibpandaParse, BadLinesSayWhatWasExpected) {
  auto r = read_all(write_file("bad.csv",
                               "Time,Bus,MessageID,Message,MessageLength\n"
                               "1,0,180,5.90E+90,8\n"       // 2: spreadsheet number
                               "1,0,180,0011aa,2\n"         // 3: longer than the length
                               "1,0,180,00aa,4\n"           // 4: shorter, has letters
                               "1,0,180,001g,2\n"           // 5: bad hex digit
                               "1,0,180\n"                  // 6: truncated
                               "x,0,180,00,1\n"             // 7: bad time
                               "1,a,180,00,1\n"             // 8: bad bus
                               "1,0,999999999999,00,1\n"    // 9: id out of range
                               "1,0,180,00,9\n"             // 10: not a CAN length
                               "1.58E+09,0,180,00,1\n"      // 11: time in E notation
                               "1,0,180,0011,2\n"),        // 12: good
                    {}, LogFormat::libpanda);
  ASSERT_EQ(r.frames.size(), 1u);
  ASSERT_EQ(r.errors.size(), 10u);
  const char* parts[] = {"bad hex digit '.'", "needs 4",        "needs 8",        "bad hex digit 'g'",
                         "5 fields, got 3",   "bad Time",       "bad Bus",        "bad MessageID",
                         "not a CAN length",  "bad Time"};
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(r.errors[i].line, i + 2);
    EXPECT_NE(r.errors[i].message.find(parts[i]), std::string::npos) << r.errors[i].message;
    EXPECT_EQ(r.errors[i].message.rfind("expected 'Time,Bus,MessageID,Message,MessageLength'", 0), 0u);
  }
}

TEST(LibpandaParse, RestoresLeadingZerosASpreadsheetDropped) {
  auto r = read_all(write_file("zeros.csv", "Time,Bus,MessageID,Message,MessageLength\n1,0,180,71053062,8\n1,0,180,5,2\n"),
                    {}, LogFormat::libpanda);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(panda_hex(r.frames[0]), "0000000071053062");
  EXPECT_EQ(panda_hex(r.frames[1]), "0005");
  EXPECT_EQ(r.stats.repaired, 2u);
}

TEST(LibpandaWrite, ExactText) {
  std::string path = temp_path("exact.csv");
  auto w = open_log_writer(path, LogFormat::libpanda);
  Frame a = make_frame(180, "00000000DD057E1C");
  a.t_ns = 1580765128000000000;
  a.bus = "can0";
  w->write(a);
  Frame b = make_frame(0x1ABCDEF0, "01");
  b.t_ns = 1580765128123456789;
  b.bus = "vcan3";
  w->write(b);
  Frame c = make_frame(5, "");
  c.t_ns = 1500;
  c.bus = "bench";  // no number: bus 0
  w->write(c);
  Frame rtr = make_frame(5, "");
  rtr.rtr = true;
  w->write(rtr);
  Frame err = make_frame(5, "");
  err.error = true;
  w->write(err);
  w->close();
  EXPECT_EQ(w->dropped(), 2u);
  EXPECT_EQ(slurp(path),
            "Time,Bus,MessageID,Message,MessageLength\n"
            "1580765128.000000,0,180,00000000dd057e1c,8\n"
            "1580765128.123456789,3,448585456,01,1\n"
            "0.000001500,0,5,,0\n");
}

TEST(LibpandaRoundTrip, RandomFramesAreLossless) {
  std::mt19937_64 rng(424242);
  static const std::uint8_t fd_lens[] = {12, 16, 20, 24, 32, 48, 64};
  std::vector<Frame> frames;
  for (int i = 0; i < 20000; ++i) {
    Frame f;
    f.t_ns = static_cast<std::int64_t>(rng() % 4'000'000'000'000'000'000ull);
    f.bus.assign("can" + std::to_string(rng() % 4));
    bool ext = rng() % 3 == 0;
    f.id = static_cast<std::uint32_t>(ext ? 0x800 + rng() % (kMaxExtendedId - 0x7FF) : rng() % 0x800);
    f.extended = ext;
    if (rng() % 4 == 0) {
      f.fd = true;
      f.len = fd_lens[rng() % 7];
    } else {
      f.len = static_cast<std::uint8_t>(rng() % 9);
    }
    for (std::size_t k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(rng());
    frames.push_back(f);
  }
  std::string path = temp_path("random.csv");
  {
    auto w = open_log_writer(path, LogFormat::libpanda);
    for (const auto& f : frames) w->write(f);
  }
  LogReadOptions strict;
  strict.strict = true;
  auto r = read_all(path, strict, LogFormat::libpanda);
  ASSERT_EQ(r.frames.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) ASSERT_EQ(r.frames[i], frames[i]) << "frame " << i;
}

TEST(LibpandaParse, NamesEachRepairedLineAsAWarning) {
  std::vector<LogError> warnings;
  LogReadOptions opts;
  opts.on_warning = [&](const LogError& e) { warnings.push_back(e); };
  std::string path = write_file("zeros_named.csv", "Time,Bus,MessageID,Message,MessageLength\n1,0,180,0102,2\n1,0,180,5,2\n");
  auto r = read_all(path, opts, LogFormat::libpanda);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_TRUE(r.errors.empty());
  EXPECT_EQ(r.stats.repaired, 1u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].source, path);
  EXPECT_EQ(warnings[0].line, 3u);
  EXPECT_EQ(warnings[0].message,
            "Message '5' repaired: 1 hex digits for MessageLength 2, read as 0005 (a spreadsheet dropped its leading zeros)");
}

TEST(LibpandaParse, NegativeTimeIsABadLine) {
  auto r = read_all(write_file("negative.csv", "Time,Bus,MessageID,Message,MessageLength\n-1.5,0,180,00,1\n2,0,180,00,1\n"),
                    {}, LogFormat::libpanda);
  ASSERT_EQ(r.frames.size(), 1u);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].line, 2u);
  EXPECT_EQ(r.errors[0].message,
            "expected 'Time,Bus,MessageID,Message,MessageLength' (e.g. 1580765128.5,0,180,00000000dd057e1c,8), "
            "bad Time '-1.5': negative (time counts from 1970)");
}
