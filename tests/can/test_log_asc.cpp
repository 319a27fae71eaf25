// Vector ASC reading and writing: headers, absolute and relative time, skipped events,
// the log2asc layout, malformed lines and round trips.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "sail/can/log.hpp"
#include "log_test_util.hpp"

using namespace sail::can;
using namespace sail::can::test;

namespace {

std::string hex(const Frame& f) { return payload_hex(f, /*upper=*/true); }

constexpr std::int64_t kSec = 1'000'000'000;
constexpr std::int64_t kMs = 1'000'000;
// Fri Jul 10 06:17:32 2015 UTC
constexpr std::int64_t kT0 = 1436509052 * kSec;

}  // namespace

TEST(AscRead, VectorStyleFileExactFields) {
  auto r = read_all(write_file("vector.asc",
                               "date Fri Jul 10 06:17:32.249 pm 2015\r\n"
                               "base hex  timestamps absolute\r\n"
                               "internal events logged\r\n"
                               "// version 9.0.0\r\n"
                               "Begin Triggerblock Fri Jul 10 06:17:32.249 pm 2015\r\n"
                               "   0.000000 Start of measurement\r\n"
                               "   0.002000 1  343             Rx   d 8 00 11 22 33 44 55 66 77\r\n"
                               "   0.003000 2  1ABCDEF0x       Tx   d 2 AA BB  Length = 228000 BitCount = 118 ID = 448585456x\r\n"
                               "   0.004000 1  123             Rx   r\r\n"
                               "   0.005000 1  123             Rx   r 5\r\n"
                               "   0.006000 1  Statistic: D 0 R 0 XD 0 XR 0 E 0 O 0 B 0.00%\r\n"
                               "   0.007000 CAN 1 Status:chip status error active\r\n"
                               "   0.008000 1  ErrorFrame\r\n"
                               "   0.009000 CANFD   1 Rx        123                                   1 0 9 12 00 11 22 33 "
                               "44 55 66 77 88 99 AA BB   130000  130     3000 0 0 0 0 0\r\n"
                               "   0.010000 CANFD   2 Tx   1ABx  SomeMessage  0 1 2  2 01 02        0    0     5000        0"
                               "        0        0        0        0\r\n"
                               "   0.011000 CANFD   1 Rx   55  0 0 5  0   130000  130       10 0 0 0 0 0\r\n"
                               "   0.012000 CANFD   1 Rx   56  0 0 3  3 01 02 03   130000  130        0 0 0 0 0 0\r\n"
                               "   0.013000 CANFD   1 Rx   ErrorFrame 1 0 0 0\r\n"
                               "End TriggerBlock\r\n"), {}, LogFormat::asc);
  ASSERT_TRUE(r.errors.empty()) << r.errors[0].line << ": " << r.errors[0].message;
  ASSERT_EQ(r.frames.size(), 8u);
  const std::int64_t base = kT0 + 12 * 3600 * kSec + 249 * kMs;  // 06:17:32.249 pm

  const Frame& a = r.frames[0];
  EXPECT_EQ(a.t_ns, base + 2 * kMs);
  EXPECT_EQ(a.bus.view(), "can0");
  EXPECT_EQ(a.id, 0x343u);
  EXPECT_FALSE(a.extended);
  EXPECT_EQ(hex(a), "0011223344556677");

  const Frame& b = r.frames[1];
  EXPECT_EQ(b.bus.view(), "can1");
  EXPECT_TRUE(b.extended);
  EXPECT_EQ(b.id, 0x1ABCDEF0u);
  EXPECT_EQ(hex(b), "AABB");

  EXPECT_TRUE(r.frames[2].rtr);
  EXPECT_EQ(r.frames[2].len, 0);
  EXPECT_TRUE(r.frames[3].rtr);
  EXPECT_EQ(r.frames[3].len, 5);
  EXPECT_EQ(r.frames[3].t_ns, base + 5 * kMs);

  const Frame& fd = r.frames[4];
  EXPECT_TRUE(fd.fd);
  EXPECT_TRUE(fd.brs);
  EXPECT_FALSE(fd.esi);
  EXPECT_EQ(fd.len, 12);
  EXPECT_EQ(hex(fd), "00112233445566778899AABB");

  const Frame& named = r.frames[5];
  EXPECT_TRUE(named.fd);
  EXPECT_TRUE(named.extended);
  EXPECT_EQ(named.id, 0x1ABu);
  EXPECT_FALSE(named.brs);
  EXPECT_TRUE(named.esi);
  EXPECT_EQ(named.bus.view(), "can1");
  EXPECT_EQ(hex(named), "0102");

  // Classic frames in CANFD lines (log2asc -f): no EDL flag; 0x10 is RTR.
  EXPECT_FALSE(r.frames[6].fd);
  EXPECT_TRUE(r.frames[6].rtr);
  EXPECT_EQ(r.frames[6].len, 5);
  EXPECT_FALSE(r.frames[7].fd);
  EXPECT_EQ(hex(r.frames[7]), "010203");

  EXPECT_EQ(r.stats.frames, 8u);
  EXPECT_EQ(r.stats.skipped, 11u);
  EXPECT_EQ(r.stats.bad_lines, 0u);
}

TEST(AscRead, RelativeTimestampsAccumulate) {
  auto r = read_all(write_file("relative.asc",
                               "date Thu Jan  1 00:00:10 1970\n"
                               "base hex  timestamps relative\n"
                               "   0.500000 1  001  Rx d 1 01\n"
                               "   0.250000 1  ErrorFrame\n"
                               "   0.250000 1  002  Rx d 1 02\n"
                               "   1.000001 1  003  Rx d 0\n"), {}, LogFormat::asc);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[0].t_ns, 10'500'000'000);
  EXPECT_EQ(r.frames[1].t_ns, 11'000'000'000);
  EXPECT_EQ(r.frames[2].t_ns, 12'000'001'000);
}

TEST(AscRead, DecimalBaseAndNoDate) {
  auto r = read_all(write_file("dec.asc",
                               "base dec  timestamps absolute\n"
                               "   1.000000 1  291  Rx d 2 255 16\n"
                               "   2.5 3  100x Rx d 1 1\n"), {}, LogFormat::asc);
  ASSERT_TRUE(r.errors.empty()) << r.errors[0].message;
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[0].id, 0x123u);
  EXPECT_EQ(hex(r.frames[0]), "FF10");
  EXPECT_EQ(r.frames[0].t_ns, kSec);
  EXPECT_TRUE(r.frames[1].extended);
  EXPECT_EQ(r.frames[1].id, 100u);
  EXPECT_EQ(r.frames[1].t_ns, 2 * kSec + 500 * kMs);
  EXPECT_EQ(r.frames[1].bus.view(), "can2");
}

TEST(AscRead, BadLinesSayWhatWasExpected) {
  auto r = read_all(write_file("bad.asc",
                               "date Fri Jul 10 06:17:32 2015\n"
                               "   0.1 1 343 Rx d 8 00 11\n"
                               "   0.1 1 343 Rx d 2 00 GG\n"
                               "   0.1 1 800 Rx d 0\n"
                               "   0.1 1 343 Rx x 0\n"
                               "   0.1x 1 343 Rx d 0\n"
                               "   0.1 CANFD 1 Rx 123 1 0 9 9 00 11 22 33 44 55 66 77 88 0 0 3000 0 0 0 0 0\n"
                               "\x01\x02garbage\n"
                               "base oct\n"
                               "   0.2 1 343 Rx d 1 00\n"), {}, LogFormat::asc);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].t_ns, kT0 + 200 * kMs);
  const char* parts[] = {"expected 8 data bytes", "bad data byte 'GG'", "bad id '800'", "after the direction",
                         "bad time '0.1x'",       "not a CAN FD length", "\\x01\\x02garbage", "base hex"};
  ASSERT_EQ(r.errors.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(r.errors[i].line, i + 2);
    EXPECT_NE(r.errors[i].message.find(parts[i]), std::string::npos) << r.errors[i].message;
    EXPECT_EQ(r.errors[i].message.rfind("expected an ASC event", 0), 0u) << r.errors[i].message;
  }
  LogReadOptions strict;
  strict.strict = true;
  try {
    read_all(write_file("bad2.asc", "date Fri Jul 10 06:17:32 2015\n   0.1 1 343 Rx d 2 00 GG\n"), strict,
             LogFormat::asc);
    FAIL() << "strict mode accepted a bad line";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(e.error.line, 2u);
  }
}

TEST(AscWrite, LaysOutLinesAsLog2asc) {
  // The expected lines are what can-utils log2asc prints for the same frames.
  std::string path = temp_path("layout.asc");
  auto w = open_log_writer(path, LogFormat::asc);
  Frame a = make_frame(0x343, "0011AABB");
  a.t_ns = kT0;
  a.bus = "can0";
  w->write(a);
  Frame b;
  b.id = 0x12345678;
  b.extended = true;
  b.rtr = true;
  b.t_ns = kT0 + 287'000;
  b.bus = "can1";
  w->write(b);
  Frame c;
  c.id = 0x123;
  c.rtr = true;
  c.len = 5;
  c.t_ns = kT0 + 10'287'000;
  c.bus = "can0";
  w->write(c);
  Frame e = make_frame(0x4, "0004000000000000");
  e.error = true;
  e.t_ns = kT0 + 20'287'000;
  e.bus = "can0";
  w->write(e);
  Frame fd = make_frame(0x123, "DEADBEEF");
  fd.fd = true;
  fd.brs = true;
  fd.t_ns = kT0 + 30'287'000;
  fd.bus = "can0";
  w->write(fd);
  Frame fd2 = make_frame(0x1234ABCD, "001122334455667788990011", true);
  fd2.brs = fd2.esi = true;
  fd2.t_ns = kT0 + 40'287'000;
  fd2.bus = "can0";
  w->write(fd2);
  Frame z = make_frame(0x7FF, "");
  z.t_ns = kT0 + 50'287'000;
  z.bus = "can0";
  w->write(z);
  w->close();
  EXPECT_EQ(slurp(path),
            "date Fri Jul 10 06:17:32 2015\n"
            "base hex  timestamps absolute\n"
            "no internal events logged\n"
            "Begin Triggerblock Fri Jul 10 06:17:32 2015\n"
            "   0.000000 1  343             Rx   d 4 00 11 AA BB\n"
            "   0.000287 2  12345678x       Rx   r 0\n"
            "   0.010287 1  123             Rx   r 5\n"
            "   0.020287 1  ErrorFrame\n"
            "   0.030287 CANFD   1 Rx        123                                   1 0 4  4 DE AD BE EF   130000  130  "
            "   3000 0 0 0 0 0\n"
            "   0.040287 CANFD   1 Rx   1234ABCDx                                  1 1 9 12 00 11 22 33 44 55 66 77 88 99 "
            "00 11   130000  130     7000 0 0 0 0 0\n"
            "   0.050287 1  7FF             Rx   d 0\n"
            "End TriggerBlock\n");
  // Error frames are written as events but are not frames on reading.
  auto r = read_all(path, {}, LogFormat::asc);
  EXPECT_EQ(r.frames.size(), 6u);
  EXPECT_TRUE(r.errors.empty());
}

TEST(AscWrite, EmptyLogIsStillAnAscFile) {
  std::string path = temp_path("empty.asc");
  open_log_writer(path, LogFormat::asc).reset();  // the destructor finishes the file
  EXPECT_EQ(slurp(path),
            "date Thu Jan  1 00:00:00 1970\nbase hex  timestamps absolute\nno internal events logged\n"
            "Begin Triggerblock Thu Jan  1 00:00:00 1970\nEnd TriggerBlock\n");
  auto r = read_all(path, {}, LogFormat::asc);
  EXPECT_TRUE(r.frames.empty());
  EXPECT_TRUE(r.errors.empty());
}

TEST(AscRoundTrip, RandomFramesAreLossless) {
  std::mt19937_64 rng(31337);
  static const std::uint8_t fd_lens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  std::vector<Frame> frames;
  for (int i = 0; i < 20000; ++i) {
    Frame f;
    // Unsorted on purpose: frames before the first one get negative offsets.
    f.t_ns = static_cast<std::int64_t>(1'500'000'000'000'000ull + rng() % 100'000'000'000'000ull) / 1000 * 1000;
    f.bus.assign("can" + std::to_string(rng() % 12));
    f.extended = rng() % 2;
    f.id = static_cast<std::uint32_t>(f.extended ? rng() % (kMaxExtendedId + 1) : rng() % (kMaxStandardId + 1));
    switch (rng() % 4) {
      case 0:
        f.rtr = true;
        f.len = static_cast<std::uint8_t>(rng() % 9);
        break;
      case 1:
        f.fd = true;
        f.brs = rng() % 2;
        f.esi = rng() % 2;
        f.len = fd_lens[rng() % 16];
        break;
      default:
        f.len = static_cast<std::uint8_t>(rng() % 9);
    }
    if (!f.rtr)
      for (std::size_t k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(rng());
    frames.push_back(f);
  }
  std::string path = temp_path("random.asc");
  {
    auto w = open_log_writer(path, LogFormat::asc);
    for (const auto& f : frames) w->write(f);
    w->close();
  }
  LogReadOptions strict;
  strict.strict = true;
  auto r = read_all(path, strict, LogFormat::asc);
  ASSERT_EQ(r.frames.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) ASSERT_EQ(r.frames[i], frames[i]) << "frame " << i;
}

namespace {
const std::string kAscExpected = "expected an ASC event '<time> <channel> <id>[x] Rx|Tx d <dlc> <bytes>', ";
}  // namespace

TEST(AscRead, TimeBeyondInt64IsOutOfRange) {
  // 2261 plus 9e9 s used to overflow the signed nanosecond sum.
  auto r = read_all(write_file("overflow.asc", "date Fri Dec 31 23:59:59 2261\n"
                                               "9000000000.0 1 343 Rx d 0\n"
                                               "   1.0 1 343 Rx d 0\n"),
                    {}, LogFormat::asc);
  ASSERT_EQ(r.frames.size(), 1u);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].line, 2u);
  EXPECT_EQ(r.errors[0].message,
            kAscExpected + "time out of range: '9000000000.0' from the date falls outside the years 1677-2262");
  auto rel = read_all(write_file("overflow_rel.asc", "base hex  timestamps relative\n"
                                                     "9000000000.0 1 343 Rx d 0\n"
                                                     "9000000000.0 1 343 Rx d 0\n"),
                      {}, LogFormat::asc);
  ASSERT_EQ(rel.frames.size(), 1u);
  ASSERT_EQ(rel.errors.size(), 1u);
  EXPECT_EQ(rel.errors[0].message,
            kAscExpected + "time out of range: '9000000000.0' from the event before falls outside the years 1677-2262");
}

TEST(AscRead, FrameLikeLinesItCannotReadAreNamed) {
  std::string path = write_file("framelike.asc",
                                "date Fri Jul 10 06:17:32 2015\n"
                                "   0.1 CAN1 343 Rx d 8 00 11 22 33 44 55 66 77\n"
                                "   0.2 1 343 Rz d 1 00\n"
                                "   0.3 CANFD 1 Rq 123 1 0 1 1 00 0 0 1000 0 0 0 0 0\n"
                                "   0.4 1 Statistic: D 0 R 0 XD 0 XR 0 E 0 O 0 B 0.00%\n"
                                "   0.5 1 ErrorFrame\n"
                                "   0.6 CAN 1 Status:chip status error active\n"
                                "   0.7 SV: 1 0 1 ::Var = 1\n"
                                "   0.75 Start of measurement\n"
                                "   0.8 1 343 Rx d 1 01\n");
  auto r = read_all(path, {}, LogFormat::asc);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].t_ns, kT0 + 800 * kMs);
  ASSERT_EQ(r.errors.size(), 3u);
  EXPECT_EQ(r.errors[0].line, 2u);
  EXPECT_EQ(r.errors[0].message,
            kAscExpected + "bad channel 'CAN1': expected a channel number (or CANFD, or a known event)");
  EXPECT_EQ(r.errors[1].line, 3u);
  EXPECT_EQ(r.errors[1].message, kAscExpected + "expected Rx or Tx after the id, got 'Rz'");
  EXPECT_EQ(r.errors[2].line, 4u);
  EXPECT_EQ(r.errors[2].message, kAscExpected + "expected Rx or Tx after the CAN FD channel, got 'Rq'");
  // The known events are skipped without a word, and counted; the measurement's start
  // marker is skipped like a header.
  EXPECT_EQ(r.stats.events_skipped, 4u);
  EXPECT_EQ(r.stats.skipped, 6u);  // and the date line and the marker
  EXPECT_EQ(r.stats.bad_lines, 3u);
  LogReadOptions strict;
  strict.strict = true;
  try {
    read_all(path, strict, LogFormat::asc);
    FAIL() << "strict mode accepted a non-numeric channel";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ":2: " + kAscExpected + "bad channel 'CAN1': expected a channel number (or CANFD, or a known event)");
  }
}

TEST(AscRead, ADateThatDoesNotParseIsABadLine) {
  // It used to leave every stamp counting from 1970 without a word.
  auto r = read_all(write_file("baddate.asc", "date Frob 99 2015\n"
                                              "Begin Triggerblock Fri Jul 10 06:17:32 2015 junk\n"
                                              "Begin Triggerblock\n"
                                              "   0.1 1 343 Rx d 0\n"),
                    {}, LogFormat::asc);
  ASSERT_EQ(r.frames.size(), 1u);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].line, 1u);
  EXPECT_EQ(r.errors[0].message, kAscExpected +
                                     "bad date 'Frob 99 2015' after 'date': expected e.g. 'Fri Jul 10 06:17:32 2015' "
                                     "(years 1678-2261); the stamps would count from 1970");
  // The trigger block's date parsed (words after the year are ignored), a bare one keeps it.
  EXPECT_EQ(r.frames[0].t_ns, kT0 + 100 * kMs);
}
