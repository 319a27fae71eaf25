// candump -L reading and writing: exact fields, exact bytes, malformed input, round trips.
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

Frame parse(std::string_view line) {
  std::string err;
  auto f = parse_candump_line(line, &err);
  EXPECT_TRUE(f) << line << ": " << err;
  return f.value_or(Frame{});
}

std::string parse_error(std::string_view line) {
  std::string err;
  auto f = parse_candump_line(line, &err);
  EXPECT_FALSE(f) << line;
  return err;
}

Frame random_frame(std::mt19937_64& rng) {
  static const char* buses[] = {"can0", "can1", "vcan0", "can15", "slcan_bench_12"};
  std::uniform_int_distribution<int> kind(0, 9);
  std::uniform_int_distribution<int> byte(0, 255);
  Frame f;
  f.bus = buses[rng() % 5];
  f.t_ns = static_cast<std::int64_t>(1'400'000'000'000'000ull + rng() % 400'000'000'000'000ull) / 1000 * 1000;
  int k = kind(rng);
  f.extended = rng() % 2;
  f.id = static_cast<std::uint32_t>(f.extended ? rng() % (kMaxExtendedId + 1) : rng() % (kMaxStandardId + 1));
  if (k <= 4) {
    f.len = static_cast<std::uint8_t>(rng() % 9);
  } else if (k <= 7) {
    static const std::uint8_t fd_lens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    f.fd = true;
    f.brs = rng() % 2;
    f.esi = rng() % 2;
    f.len = fd_lens[rng() % 16];
  } else if (k == 8) {
    f.rtr = true;
    f.len = static_cast<std::uint8_t>(rng() % 9);
    return f;
  } else {
    f.error = true;
    f.extended = false;
    f.id = static_cast<std::uint32_t>(rng() % 0x200);
    f.len = 8;
  }
  for (std::size_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(byte(rng));
  return f;
}

}  // namespace

TEST(CandumpParse, ClassicFrameFields) {
  Frame f = parse("(1436509052.249713) vcan0 343#0011AABB");
  EXPECT_EQ(f.t_ns, 1436509052249713000);
  EXPECT_EQ(f.bus.view(), "vcan0");
  EXPECT_EQ(f.id, 0x343u);
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.fd);
  EXPECT_FALSE(f.rtr);
  EXPECT_FALSE(f.error);
  ASSERT_EQ(f.len, 4);
  EXPECT_EQ(f.data[0], 0x00);
  EXPECT_EQ(f.data[1], 0x11);
  EXPECT_EQ(f.data[2], 0xAA);
  EXPECT_EQ(f.data[3], 0xBB);
}

TEST(CandumpParse, TimestampsAreExactWithoutDouble) {
  EXPECT_EQ(parse("(1436509052.249713123) can0 123#").t_ns, 1436509052249713123);
  EXPECT_EQ(parse("(0000000001.000001) can0 123#").t_ns, 1000001000);
  EXPECT_EQ(parse("(9223372035.999999) can0 123#").t_ns, 9223372035999999000);
  EXPECT_EQ(parse("(12.5) can0 123#").t_ns, 12500000000);
  EXPECT_EQ(parse("(7) can0 123#").t_ns, 7000000000);
  // Digits past the nanosecond are dropped, not rounded.
  EXPECT_EQ(parse("(1.1234567899) can0 123#").t_ns, 1123456789);
}

TEST(CandumpParse, ExtendedRtrFdAndErrorFrames) {
  Frame ext = parse("(1.000000) can1 1ABCDEF0#00FF");
  EXPECT_TRUE(ext.extended);
  EXPECT_EQ(ext.id, 0x1ABCDEF0u);
  EXPECT_EQ(ext.len, 2);
  EXPECT_EQ(ext.data[1], 0xFF);

  Frame short_ext = parse("(1.000000) can1 00000123#");
  EXPECT_TRUE(short_ext.extended);
  EXPECT_EQ(short_ext.id, 0x123u);
  EXPECT_EQ(short_ext.len, 0);

  Frame rtr = parse("(1.000000) can0 123#R");
  EXPECT_TRUE(rtr.rtr);
  EXPECT_EQ(rtr.len, 0);
  Frame rtr5 = parse("(1.000000) can0 123#R5");
  EXPECT_TRUE(rtr5.rtr);
  EXPECT_EQ(rtr5.len, 5);
  Frame rtr_ext = parse("(1.000000) can0 12345678#R");
  EXPECT_TRUE(rtr_ext.rtr);
  EXPECT_TRUE(rtr_ext.extended);

  Frame fd = parse("(1.000000) can0 123##1DEADBEEF");
  EXPECT_TRUE(fd.fd);
  EXPECT_TRUE(fd.brs);
  EXPECT_FALSE(fd.esi);
  EXPECT_EQ(fd.len, 4);
  EXPECT_EQ(fd.data[0], 0xDE);
  Frame fd_esi = parse("(1.000000) can0 123##2");
  EXPECT_TRUE(fd_esi.fd);
  EXPECT_FALSE(fd_esi.brs);
  EXPECT_TRUE(fd_esi.esi);
  EXPECT_EQ(fd_esi.len, 0);
  // FDF (4) as current kernels set it.
  Frame fdf = parse("(1.000000) can0 123##5" + std::string(24, 'A'));
  EXPECT_TRUE(fdf.fd);
  EXPECT_TRUE(fdf.brs);
  EXPECT_FALSE(fdf.esi);
  EXPECT_EQ(fdf.len, 12);

  Frame err = parse("(1.000000) can0 20000004#0004000000000000");
  EXPECT_TRUE(err.error);
  EXPECT_FALSE(err.extended);
  EXPECT_EQ(err.id, 4u);
  EXPECT_EQ(err.len, 8);
  EXPECT_EQ(err.data[1], 0x04);
}

TEST(CandumpParse, ToleratesExtraInfoDotsAndSpacing) {
  Frame dir = parse("(1436509052.249713) can0 343#0011AABB R");
  EXPECT_EQ(dir.len, 4);
  Frame rtr_dir = parse("(1436509052.249713) can0 123#R5 T");
  EXPECT_EQ(rtr_dir.len, 5);
  Frame dots = parse("(1.0) can0 123#11.22.33");
  EXPECT_EQ(dots.len, 3);
  EXPECT_EQ(dots.data[2], 0x33);
  Frame spaced = parse("  (1.0)\tcan0   123#aabb");
  EXPECT_EQ(spaced.bus.view(), "can0");
  EXPECT_EQ(spaced.data[0], 0xAA);
}

TEST(CandumpParse, ErrorsSayWhatWasExpected) {
  auto has = [](const std::string& err, const std::string& part) {
    EXPECT_NE(err.find("expected '(seconds.micros) iface ID#DATA'"), std::string::npos) << err;
    EXPECT_NE(err.find(part), std::string::npos) << "'" << part << "' not in: " << err;
  };
  has(parse_error("(1436509052.249713) vcan0 343#00GG"), "bad hex digit 'G' in data");
  has(parse_error("(1436509052.2497"), "missing ')'");
  has(parse_error("(1436509052.249713)"), "interface");
  has(parse_error("(1436509052.249713) vcan0"), "missing ID#DATA");
  has(parse_error("(1436509052.249713) vcan0 343"), "missing '#'");
  has(parse_error("(1436509052.249713) vcan0 343#001"), "odd number of hex digits");
  has(parse_error("(1436509052.249713) vcan0 343#001122334455667788"), "more than 8 data bytes");
  has(parse_error("(1436509052.249713) vcan0 343##1001122334455667788"), "not a CAN FD length");
  has(parse_error("(1436509052.249713) vcan0 343##"), "flags nibble");
  has(parse_error("(1436509052.249713) vcan0 3433#00"), "3 (11-bit) or 8 (29-bit)");
  has(parse_error("(1436509052.249713) vcan0 123456789#00"), "3 (11-bit) or 8 (29-bit)");
  has(parse_error("(1436509052.249713) vcan0 800#00"), "above 7FF");
  has(parse_error("(1436509052.249713) vcan0 40000000#00"), "above 1FFFFFFF");
  has(parse_error("(1436509052.249713) vcan0 12G#00"), "bad hex digit 'G' in the id");
  has(parse_error("(1436509052.249713) vcan0 123#R9"), "RTR length");
  has(parse_error("(14365x9052.249713) vcan0 123#00"), "bad timestamp");
  has(parse_error("(99999999999.0) vcan0 123#00"), "out of range");
  has(parse_error("1436509052.249713 vcan0 123#00"), "must start with '('");
  has(parse_error("\x01\x02\xFF"), "byte 0x01");
  has(parse_error("(1.0) a_very_long_interface_name 123#00"), "longer than 15");
}

TEST(CandumpWrite, ByteForByteAsCandump) {
  Frame f = make_frame(0x343, "0011AABB");
  f.t_ns = 1436509052249713000;
  f.bus = "vcan0";
  EXPECT_EQ(format_candump_line(f), "(1436509052.249713) vcan0 343#0011AABB");

  Frame low = make_frame(0x7, "ff");
  low.t_ns = 1'000'001'999;  // truncated to the microsecond, seconds zero-padded to 10
  low.bus = "can1";
  EXPECT_EQ(format_candump_line(low), "(0000000001.000001) can1 007#FF");

  Frame ext = make_frame(0x1ABCDEF0, "");
  ext.t_ns = 0;
  ext.bus = "can0";
  EXPECT_EQ(format_candump_line(ext), "(0000000000.000000) can0 1ABCDEF0#");
  Frame ext_small = make_frame(0x12, "01", true);
  ext_small.bus = "can0";
  EXPECT_EQ(format_candump_line(ext_small), "(0000000000.000000) can0 00000012#01");

  Frame rtr;
  rtr.id = 0x123;
  rtr.rtr = true;
  rtr.len = 5;
  rtr.bus = "can0";
  EXPECT_EQ(format_candump_line(rtr), "(0000000000.000000) can0 123#R5");
  rtr.len = 0;
  EXPECT_EQ(format_candump_line(rtr), "(0000000000.000000) can0 123#R");

  Frame fd = make_frame(0x123, "DEADBEEF");
  fd.fd = true;
  fd.brs = true;
  fd.bus = "can0";
  EXPECT_EQ(format_candump_line(fd), "(0000000000.000000) can0 123##5DEADBEEF");
  fd.brs = false;
  fd.esi = true;
  EXPECT_EQ(format_candump_line(fd), "(0000000000.000000) can0 123##6DEADBEEF");

  Frame err = make_frame(0x4, "0004000000000000");
  err.error = true;
  err.bus = "can0";
  EXPECT_EQ(format_candump_line(err), "(0000000000.000000) can0 20000004#0004000000000000");

  Frame nobus = make_frame(0x1, "");
  EXPECT_EQ(format_candump_line(nobus), "(0000000000.000000) can0 001#");

  // Not a time candump can see: written as printf would, but refused on reading (a
  // negative stamp is a damaged line, and stamps far apart overflow their difference).
  Frame before = make_frame(0x1, "");
  before.t_ns = -1'500'000'000;
  before.bus = "can0";
  EXPECT_EQ(format_candump_line(before), "(-000000001.500000) can0 001#");
  EXPECT_EQ(parse_error(format_candump_line(before)),
            "expected '(seconds.micros) iface ID#DATA', bad timestamp '-000000001.500000': negative (time counts from "
            "1970)");
}

TEST(CandumpParse, ByteOrderMarkBeforeTheFirstLine) {
  EXPECT_EQ(parse("\xEF\xBB\xBF(1.0) can0 123#00").id, 0x123u);
}

TEST(CandumpWrite, RejectsFramesNoLogCanHold) {
  Frame f = make_frame(0x123, "00");
  f.len = 9;
  EXPECT_THROW(format_candump_line(f), std::invalid_argument);
  Frame id = make_frame(0x123, "00");
  id.id = 0x800;
  EXPECT_THROW(format_candump_line(id), std::invalid_argument);
  auto w = open_log_writer(write_file("reject.log", ""), LogFormat::candump);
  EXPECT_THROW(w->write(f), std::invalid_argument);
}

TEST(CandumpRoundTrip, RandomFramesAreLossless) {
  std::mt19937_64 rng(20240611);
  std::vector<Frame> frames;
  // Enough lines that the reader's buffer refills mid-line many times.
  for (int i = 0; i < 60000; ++i) frames.push_back(random_frame(rng));
  std::string path = write_file("random.log", "");
  {
    auto w = open_log_writer(path, LogFormat::candump);
    for (const auto& f : frames) w->write(f);
    w->close();
  }
  EXPECT_GT(std::filesystem::file_size(path), std::size_t{2} << 20);
  auto r = read_all(path);
  ASSERT_TRUE(r.errors.empty()) << r.errors[0].message;
  ASSERT_EQ(r.frames.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i)
    ASSERT_EQ(r.frames[i], frames[i]) << "frame " << i << ": " << format_candump_line(frames[i]) << " read back as "
                                      << format_candump_line(r.frames[i]);
  EXPECT_EQ(r.stats.frames, frames.size());
  EXPECT_EQ(r.stats.lines, frames.size());
  EXPECT_EQ(r.stats.bad_lines, 0u);
}

TEST(CandumpRoundTrip, WriterOutputIsStable) {
  // Write, read, write again: the same bytes.
  std::mt19937_64 rng(7);
  std::string a = write_file("stable_a.log", ""), b = write_file("stable_b.log", "");
  {
    auto w = open_log_writer(a, LogFormat::candump);
    for (int i = 0; i < 2000; ++i) w->write(random_frame(rng));
  }
  {
    auto r = open_log_reader(a);
    auto w = open_log_writer(b, LogFormat::candump);
    while (auto f = r->next()) w->write(*f);
  }
  EXPECT_EQ(slurp(a), slurp(b));
}

TEST(CandumpRead, LenientSkipsAndCountsStrictThrows) {
  std::string path = write_file("mixed.log",
                                "(1.000000) can0 123#00\n"
                                "(1.000001) can0 123#0G\n"
                                "\n"
                                "garbage\x01\x02\n"
                                "(1.000002) can0 124#01\r\n"
                                "(1.000003) can0 125#");
  auto r = read_all(path);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[2].id, 0x125u);  // the last line has no newline
  EXPECT_EQ(r.frames[1].data[0], 0x01);
  ASSERT_EQ(r.errors.size(), 2u);
  EXPECT_EQ(r.errors[0].line, 2u);
  EXPECT_EQ(r.errors[0].source, path);
  EXPECT_NE(r.errors[0].message.find("bad hex digit 'G' in data"), std::string::npos);
  EXPECT_EQ(r.errors[1].line, 4u);
  EXPECT_EQ(r.stats.lines, 6u);
  EXPECT_EQ(r.stats.bad_lines, 2u);
  EXPECT_EQ(r.stats.skipped, 1u);
  EXPECT_EQ(r.stats.frames, 3u);

  LogReadOptions strict;
  strict.strict = true;
  auto reader = open_log_reader(path, strict);
  EXPECT_TRUE(reader->next());
  try {
    reader->next();
    FAIL() << "strict mode read a bad line";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(e.error.line, 2u);
    EXPECT_NE(std::string(e.what()).find(path + ":2: expected '(seconds.micros) iface ID#DATA'"), std::string::npos)
        << e.what();
  }
}

TEST(CandumpRead, TenMegabyteLineIsReportedAndSkipped) {
  std::string huge = "(1.000000) can0 123#" + std::string(10 << 20, 'A');
  std::string path = write_file("huge.log", "(1.000000) can0 001#01\n" + huge + "\n(1.000000) can0 002#02\n" + huge);
  auto r = read_all(path);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[0].id, 1u);
  EXPECT_EQ(r.frames[1].id, 2u);
  ASSERT_EQ(r.errors.size(), 2u);
  EXPECT_EQ(r.errors[0].line, 2u);
  EXPECT_EQ(r.errors[1].line, 4u);
  EXPECT_NE(r.errors[0].message.find("line longer than"), std::string::npos) << r.errors[0].message;
}

TEST(CandumpRead, LongButLegalLinesAcrossBufferRefills) {
  // 60 kB of trailing blanks and a direction flag is under the line cap and must be read
  // whole, also where a line straddles the reader's buffer boundary.
  std::string content;
  for (int i = 0; i < 60; ++i)
    content += "(1.000000) can0 " + std::string(i % 2 ? "7FF" : "001") + "#01" + std::string(60000, ' ') + "R\n";
  auto r = read_all(write_file("long.log", content));
  EXPECT_TRUE(r.errors.empty());
  ASSERT_EQ(r.frames.size(), 60u);
  EXPECT_EQ(r.frames[59].id, 0x7FFu);
}

TEST(CandumpRead, BinaryGarbageIsBadLinesNotACrash) {
  std::mt19937_64 rng(99);
  std::string junk;
  for (int i = 0; i < 200000; ++i) junk += static_cast<char>(rng() % 256);
  std::string path = write_file("junk.log", "(1.000000) can0 123#00\n" + junk + "\n(1.000000) can0 124#00\n");
  auto r = read_all(path);
  ASSERT_GE(r.frames.size(), 2u);
  EXPECT_EQ(r.frames.front().id, 0x123u);
  EXPECT_EQ(r.frames.back().id, 0x124u);
  EXPECT_GT(r.stats.bad_lines, 0u);
}

TEST(CandumpRead, EmptyFileHasNoFrames) {
  auto r = read_all(write_file("empty.log", ""));
  EXPECT_TRUE(r.frames.empty());
  EXPECT_TRUE(r.errors.empty());
  EXPECT_EQ(r.stats.lines, 0u);
  LogReadOptions opts;
  opts.format = LogFormat::candump;
  EXPECT_TRUE(read_all(write_file("empty_explicit", ""), opts).frames.empty());
}

TEST(CandumpParse, OnlyADirectionMayFollowTheData) {
  // A blank inside the data used to end it: 343#00112233 44556677 read as 4 bytes.
  EXPECT_EQ(parse_error("(1.000000) can0 343#00112233 44556677"),
            "expected '(seconds.micros) iface ID#DATA', unexpected '44556677' after the data: only a ' R' or ' T' "
            "direction may follow");
  EXPECT_EQ(parse_error("(1.000000) can0 343#0011 Rx"),
            "expected '(seconds.micros) iface ID#DATA', unexpected 'Rx' after the data: only a ' R' or ' T' direction "
            "may follow");
  EXPECT_EQ(parse_error("(1.000000) can0 123#R5 T extra"),
            "expected '(seconds.micros) iface ID#DATA', unexpected 'T' after the data: only a ' R' or ' T' direction "
            "may follow");
  EXPECT_EQ(parse("(1.000000) can0 343#0011 T  ").len, 2);
  EXPECT_EQ(parse("(1.000000) can0 343#0011   ").len, 2);
  EXPECT_EQ(parse("(1.000000) can0 123#R R").len, 0);
}

TEST(CandumpParse, NegativeTimeIsRefused) {
  EXPECT_EQ(parse_error("(-1.000000) can0 343#00"),
            "expected '(seconds.micros) iface ID#DATA', bad timestamp '-1.000000': negative (time counts from 1970)");
  auto r = read_all(write_file("negative.log", "(-0.000001) can0 343#00\n(1.000000) can0 343#01\n"));
  ASSERT_EQ(r.frames.size(), 1u);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].line, 1u);
}
