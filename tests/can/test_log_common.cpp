// Format names, detection, the factories, stdin, and a reader throughput measurement.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "sail/can/log.hpp"
#include "log_test_util.hpp"

using namespace sail::can;
using namespace sail::can::test;

TEST(LogFormatNames, RoundTripAndErrors) {
  for (auto f : {LogFormat::candump, LogFormat::libpanda, LogFormat::asc, LogFormat::blf, LogFormat::csv})
    EXPECT_EQ(parse_log_format(to_string(f)), f);
  EXPECT_EQ(parse_log_format("ASC"), LogFormat::asc);
  EXPECT_EQ(parse_log_format("BLF"), LogFormat::blf);
  try {
    parse_log_format("mf4");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown log format 'mf4': expected one of candump, libpanda, asc, blf, csv");
  }
}

TEST(LogFormatNames, FromExtension) {
  EXPECT_EQ(format_from_extension("drive.log"), LogFormat::candump);
  EXPECT_EQ(format_from_extension("/a.b/drive.LOG"), LogFormat::candump);
  EXPECT_EQ(format_from_extension("x/CAN_Message_.csv"), LogFormat::libpanda);
  EXPECT_EQ(format_from_extension("trace.asc"), LogFormat::asc);
  EXPECT_EQ(format_from_extension("trace.blf"), LogFormat::blf);
  EXPECT_EQ(format_from_extension("TRACE.BLF"), LogFormat::blf);
  EXPECT_EQ(format_from_extension("trace.mf4"), std::nullopt);
  EXPECT_EQ(format_from_extension("dir.log/file"), std::nullopt);
  EXPECT_EQ(format_from_extension(".log"), std::nullopt);
  EXPECT_EQ(format_from_extension("-"), std::nullopt);
}

TEST(LogDetect, FromFirstBytes) {
  EXPECT_EQ(detect_format("(1436509052.249713) vcan0 343#0011AABB\n"), LogFormat::candump);
  EXPECT_EQ(detect_format("\n  (1.0) can0 1#"), LogFormat::candump);
  EXPECT_EQ(detect_format("Time,Bus,MessageID,Message,MessageLength\r\n"), LogFormat::libpanda);
  EXPECT_EQ(detect_format("\xEF\xBB\xBFTime,Bus,MessageID,Message,MessageLength\r\n"), LogFormat::libpanda);
  EXPECT_EQ(detect_format("Bus,MessageID,Message,MessageLength,Time\n"), LogFormat::libpanda);
  EXPECT_EQ(detect_format("date Fri Jul 10 06:17:32 2015\n"), LogFormat::asc);
  EXPECT_EQ(detect_format("base hex  timestamps absolute\n"), LogFormat::asc);
  EXPECT_EQ(detect_format("// version 9.0.0\n"), LogFormat::asc);
  EXPECT_EQ(detect_format(std::string_view("LOGG\x90\0\0\0", 8)), LogFormat::blf);
  EXPECT_EQ(detect_format(" LOGG"), std::nullopt);  // binary: the signature is the first four bytes
  EXPECT_EQ(detect_format(""), std::nullopt);
  EXPECT_EQ(detect_format("time_s,speed_kph\n0,1\n"), std::nullopt);
  EXPECT_EQ(detect_format("\x7F" "ELF"), std::nullopt);
}

TEST(LogOpen, DetectsEachFormatWithoutAHint) {
  auto candump = open_log_reader(write_file("a", "(1.0) can0 123#00\n"));
  EXPECT_EQ(candump->format(), LogFormat::candump);
  EXPECT_EQ(candump->next()->id, 0x123u);
  auto panda = open_log_reader(write_file("b", "Time,Bus,MessageID,Message,MessageLength\n1,0,291,00,1\n"));
  EXPECT_EQ(panda->format(), LogFormat::libpanda);
  EXPECT_EQ(panda->next()->id, 291u);
  auto asc = open_log_reader(write_file("c", "date Fri Jul 10 06:17:32 2015\n   0.5 1 123 Rx d 0\n"));
  EXPECT_EQ(asc->format(), LogFormat::asc);
  EXPECT_EQ(asc->next()->t_ns, 1436509052500000000);
  // Content wins over a misleading name.
  EXPECT_EQ(open_log_reader(write_file("d.asc", "(1.0) can0 123#00\n"))->format(), LogFormat::candump);
}

TEST(LogOpen, DamagedFirstLineFallsBackToTheExtension) {
  auto r = open_log_reader(write_file("damaged.log", "\x01garbage\n(1.0) can0 123#00\n"));
  EXPECT_EQ(r->format(), LogFormat::candump);
  EXPECT_EQ(r->next()->id, 0x123u);
  EXPECT_EQ(r->stats().bad_lines, 1u);
}

TEST(LogOpen, ClearErrors) {
  try {
    open_log_reader(temp_path("missing.log"));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.log"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  try {
    open_log_reader(write_file("mystery", "time_s,speed\n0,1\n"));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot tell the log format"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open_log_reader(std::filesystem::temp_directory_path().string()), std::runtime_error);

  LogReadOptions csv;
  csv.format = LogFormat::csv;
  try {
    open_log_reader(write_file("decoded.csv", "time,speed\n"), csv);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not supported"), std::string::npos) << e.what();
  }
  std::string out = temp_path("decoded_out.csv");
  try {
    open_log_writer(out, LogFormat::csv);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("DBC"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sail-can convert --dbc"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_THROW(open_log_writer(temp_path("no/such/dir.log"), LogFormat::candump), std::runtime_error);
}

TEST(LogOpen, ReadsStdin) {
  std::string path = write_file("stdin.log", "(1.000000) can0 123#00\n(2.000000) can0 124#00\n");
  int saved = dup(0);
  int fd = open(path.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  dup2(fd, 0);
  close(fd);
  std::size_t n = 0;
  {
    LogReadOptions opts;
    auto r = open_log_reader("-", opts);
    while (r->next()) ++n;
  }
  dup2(saved, 0);
  close(saved);
  EXPECT_EQ(n, 2u);
}

TEST(LogOpen, LivePipeYieldsTheFirstFrameBeforeEndOfInput) {
  // Format detection must not wait for more than the first line of a live stream.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  std::atomic<bool> got{false}, closed{false};
  std::thread producer([&] {
    const char line[] = "(1.000000) can0 123#00\n";
    EXPECT_EQ(write(fds[1], line, sizeof line - 1), static_cast<ssize_t>(sizeof line - 1));
    for (int i = 0; i < 500 && !got; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    closed = true;
    close(fds[1]);
  });
  int saved = dup(0);
  dup2(fds[0], 0);
  close(fds[0]);
  {
    auto r = open_log_reader("-");
    auto f = r->next();
    EXPECT_FALSE(closed) << "the reader waited for the end of the stream";
    got = true;
    ASSERT_TRUE(f);
    EXPECT_EQ(f->id, 0x123u);
    EXPECT_FALSE(r->next());
  }
  producer.join();
  dup2(saved, 0);
  close(saved);
}

TEST(LogThroughput, CandumpReaderLinesPerSecond) {
  // A measurement, not a gate: the number is printed so a slow change shows; the bound
  // only catches pathologies (sanitizer and debug builds are far slower than release).
  std::string path = temp_path("throughput.log");
  const int n = 1'000'000;
  {
    std::mt19937_64 rng(1);
    auto w = open_log_writer(path, LogFormat::candump);
    Frame f;
    f.bus = "can0";
    for (int i = 0; i < n; ++i) {
      f.id = static_cast<std::uint32_t>(rng() % 0x800);
      f.len = 8;
      std::uint64_t v = rng();
      std::memcpy(f.data.data(), &v, 8);
      f.t_ns = 1436509052000000000 + i * 1000LL;
      w->write(f);
    }
  }
  auto start = std::chrono::steady_clock::now();
  auto r = open_log_reader(path);
  std::uint64_t sum = 0;
  while (auto f = r->next()) sum += f->id;
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r->stats().frames, static_cast<std::uint64_t>(n));
  std::printf("candump reader: %d lines in %.3f s = %.2f M lines/s (checksum %llu)\n", n, s, n / s / 1e6,
              static_cast<unsigned long long>(sum));
  RecordProperty("candump_lines_per_second", std::to_string(static_cast<long long>(n / s)));
  EXPECT_GT(n / s, 100'000.0);
}
