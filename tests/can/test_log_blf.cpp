// Vector BLF: our writer to our reader frame for frame; hand-built files for what python-can
// and Vector write that our writer does not (v2 headers, 10 us stamps, CAN_MESSAGE2,
// CAN_FD_MESSAGE, stored containers, objects cut by a container's end, unknown objects);
// damaged and hostile files with their exact messages; python-can's BLFReader on our
// files and our reader on python-can's BLFWriter's, both ways frame for frame.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "log_test_util.hpp"
#include "sail/can/log.hpp"

using namespace sail::can;
using namespace sail::can::test;

namespace {

constexpr std::int64_t kBlfT0 = 1436509052LL * 1'000'000'000;  // Fri Jul 10 06:17:32 2015 UTC

std::string blf_le(std::uint64_t v, int bytes) {
  std::string s;
  for (int i = 0; i < bytes; ++i) s += static_cast<char>(v >> (8 * i) & 0xFF);
  return s;
}

// A file header: SYSTEMTIME start 2015-07-10 06:17:32.000 (UTC) unless `start` says otherwise.
std::string blf_file_header(std::vector<std::uint16_t> start = {2015, 7, 5, 10, 6, 17, 32, 0}) {
  std::string h = "LOGG" + blf_le(144, 4) + std::string(8, '\0') + blf_le(0, 8) + blf_le(0, 8) + blf_le(0, 4) +
                  blf_le(0, 4);
  for (auto v : start) h += blf_le(v, 2);
  h += std::string(16, '\0');
  h.resize(144, '\0');
  return h;
}

// One object inside a container: header v1 (or v2) with time flags (2 = ns, 1 = 10 us).
std::string blf_object(std::uint32_t type, const std::string& body, std::uint64_t stamp, int version = 1,
                       std::uint32_t time_flags = 2) {
  std::size_t header = version == 2 ? 40 : 32;
  std::size_t size = header + body.size();
  std::string o = "LOBJ" + blf_le(header, 2) + blf_le(static_cast<std::uint64_t>(version), 2) + blf_le(size, 4) +
                  blf_le(type, 4) + blf_le(time_flags, 4);
  o += version == 2 ? std::string("\0\0", 2) + blf_le(0, 2) : blf_le(0, 2) + blf_le(0, 2);
  o += blf_le(stamp, 8);
  if (version == 2) o += blf_le(0, 8);
  o += body;
  o += std::string(size % 4, '\0');
  return o;
}

std::string blf_can_message(std::uint16_t channel, std::uint8_t flags, std::uint8_t dlc, std::uint32_t id,
                            const std::string& data8) {
  std::string b = blf_le(channel, 2) + static_cast<char>(flags) + static_cast<char>(dlc) + blf_le(id, 4) + data8;
  b.resize(16, '\0');
  return b;
}

// A top-level object of `type` holding `payload` (LOG_CONTAINER: method, declared size, data).
std::string blf_top(std::uint32_t type, const std::string& payload) {
  std::size_t size = 16 + payload.size();
  return "LOBJ" + blf_le(16, 2) + blf_le(1, 2) + blf_le(size, 4) + blf_le(type, 4) + payload +
         std::string(size % 4, '\0');
}

std::string blf_container(const std::string& data, int method = 2, std::int64_t declared = -1) {
  std::string body = data;
  if (method == 2) {
    uLongf n = compressBound(static_cast<uLong>(data.size()));
    body.assign(n, '\0');
    compress2(reinterpret_cast<Bytef*>(body.data()), &n, reinterpret_cast<const Bytef*>(data.data()),
              static_cast<uLong>(data.size()), 6);
    body.resize(n);
  }
  std::uint64_t d = declared >= 0 ? static_cast<std::uint64_t>(declared) : data.size();
  return blf_top(10, blf_le(static_cast<std::uint64_t>(method), 2) + std::string(6, '\0') + blf_le(d, 4) +
                         std::string(4, '\0') + body);
}

Frame blf_frame(std::int64_t t, const char* bus, std::uint32_t id, std::string_view hex, bool ext = false) {
  Frame f = make_frame(id, hex, ext);
  f.t_ns = t;
  f.bus = bus;
  return f;
}

// Classic, 29-bit, RTR, FD with and without BRS/ESI at every FD length, error frames.
std::vector<Frame> blf_mix() {
  std::vector<Frame> v;
  v.push_back(blf_frame(kBlfT0 + 249'713'123, "can0", 0x343, "0011AABB"));
  v.push_back(blf_frame(kBlfT0 + 249'713'124, "can1", 0x1ABCDEF0, "", true));
  v.push_back(blf_frame(kBlfT0 + 250'000'000, "can0", 0x7FF, "0102030405060708"));
  Frame rtr = blf_frame(kBlfT0 + 251'000'001, "can2", 0x123, "");
  rtr.rtr = true;
  rtr.len = 3;
  v.push_back(rtr);
  Frame rtr_ext = blf_frame(kBlfT0 + 251'000'002, "can0", 0x1FFFFFFF, "", true);
  rtr_ext.rtr = true;
  rtr_ext.len = 8;
  v.push_back(rtr_ext);
  std::int64_t t = kBlfT0 + 300'000'000;
  int k = 0;
  for (std::size_t len : {0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64}) {
    Frame f;
    f.t_ns = t += 1'234'567;
    f.bus = k % 2 ? "can1" : "can3";
    f.id = k % 3 ? 0x18DAF110u + static_cast<std::uint32_t>(k) : 0x100u + static_cast<std::uint32_t>(k);
    f.extended = k % 3 != 0;
    f.fd = true;
    f.brs = k % 2 == 0;
    f.esi = k % 4 == 1;
    f.len = static_cast<std::uint8_t>(len);
    for (std::size_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(i * 7 + static_cast<std::size_t>(k));
    v.push_back(f);
    ++k;
  }
  Frame err = blf_frame(kBlfT0 + 400'000'000, "can0", 0x80, "0000000000000000");
  err.error = true;
  v.push_back(err);
  Frame err2 = blf_frame(kBlfT0 + 400'000'001, "can1", 0x4, "000C000000000000");
  err2.error = true;
  err2.extended = true;
  v.push_back(err2);
  return v;
}

void blf_write(const std::string& path, const std::vector<Frame>& frames) {
  auto w = open_log_writer(path, LogFormat::blf);
  for (const auto& f : frames) w->write(f);
  w->close();
  EXPECT_EQ(w->dropped(), 0u) << w->dropped_reasons();
}

std::vector<Frame> blf_read_strict(const std::string& path) {
  LogReadOptions o;
  o.strict = true;
  auto r = open_log_reader(path, o);
  EXPECT_EQ(r->format(), LogFormat::blf);
  std::vector<Frame> v;
  while (auto f = r->next()) v.push_back(*f);
  return v;
}

void blf_expect_same(const std::vector<Frame>& got, const std::vector<Frame>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i)
    EXPECT_TRUE(got[i] == want[i]) << "frame " << i << ": got " << format_candump_line(got[i]) << " at "
                                   << got[i].t_ns << ", wrote " << format_candump_line(want[i]) << " at "
                                   << want[i].t_ns;
}

std::string blf_strict_error(const std::string& path) {
  try {
    blf_read_strict(path);
  } catch (const LogFormatError& e) {
    return e.what();
  }
  return "(no error)";
}

std::uint16_t blf_u16(const std::string& s, std::size_t at) {
  return static_cast<std::uint16_t>(static_cast<unsigned char>(s[at]) | static_cast<unsigned char>(s[at + 1]) << 8);
}
std::uint64_t blf_u32(const std::string& s, std::size_t at) {
  return std::uint64_t{blf_u16(s, at)} | std::uint64_t{blf_u16(s, at + 2)} << 16;
}

}  // namespace

TEST(LogBlf, RoundTripsEveryKindOfFrameExactly) {
  auto frames = blf_mix();
  std::string path = temp_path("mix.blf");
  blf_write(path, frames);
  blf_expect_same(blf_read_strict(path), frames);
  auto r = read_all(path);
  EXPECT_EQ(r.stats.frames, frames.size());
  EXPECT_EQ(r.stats.lines, frames.size());  // one object a frame
  EXPECT_EQ(r.stats.bad_lines, 0u);
  EXPECT_EQ(r.stats.skipped, 0u);
}

TEST(LogBlf, TheFileHeaderHoldsCountsSizesAndTimes) {
  auto frames = blf_mix();
  std::string path = temp_path("header.blf");
  blf_write(path, frames);
  std::string s = slurp(path);
  ASSERT_GE(s.size(), 144u);
  EXPECT_EQ(s.substr(0, 4), "LOGG");
  EXPECT_EQ(blf_u32(s, 4), 144u);
  EXPECT_EQ(blf_u32(s, 16), s.size());  // file size
  EXPECT_EQ(blf_u32(s, 32), frames.size());  // objects
  // Start: the first frame's millisecond; stop: the last frame's. SYSTEMTIME, UTC.
  std::vector<std::uint16_t> start, stop;
  for (int i = 0; i < 8; ++i) {
    start.push_back(blf_u16(s, 40 + 2 * static_cast<std::size_t>(i)));
    stop.push_back(blf_u16(s, 56 + 2 * static_cast<std::size_t>(i)));
  }
  EXPECT_EQ(start, (std::vector<std::uint16_t>{2015, 7, 5, 10, 6, 17, 32, 249}));
  EXPECT_EQ(stop, (std::vector<std::uint16_t>{2015, 7, 5, 10, 6, 17, 32, 400}));
  // Then one zlib container.
  EXPECT_EQ(s.substr(144, 4), "LOBJ");
  EXPECT_EQ(blf_u32(s, 144 + 12), 10u);
  EXPECT_EQ(blf_u16(s, 144 + 16), 2u);
}

TEST(LogBlf, LongLogsSpanManyContainersAndReadBack) {
  std::vector<Frame> frames;
  for (int i = 0; i < 12000; ++i) {
    Frame f = blf_frame(kBlfT0 + i * 1'000'037LL, i % 2 ? "can1" : "can0", static_cast<std::uint32_t>(i % 0x7FF), "");
    f.len = static_cast<std::uint8_t>(i % 9);
    for (std::size_t k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(i * 31 + static_cast<int>(k));
    frames.push_back(f);
  }
  std::string path = temp_path("long.blf");
  blf_write(path, frames);
  std::string s = slurp(path);
  int containers = 0;
  for (std::size_t at = 144; at + 16 <= s.size();) {
    ASSERT_EQ(s.substr(at, 4), "LOBJ") << at;
    std::uint64_t size = blf_u32(s, at + 8);
    EXPECT_LE(blf_u32(s, at + 16 + 8), 128u * 1024) << "uncompressed size of the container at " << at;
    ++containers;
    at += size + size % 4;
  }
  EXPECT_EQ(containers, 5);  // 12000 x 48 bytes in 128 KiB containers
  blf_expect_same(blf_read_strict(path), frames);
}

TEST(LogBlf, DetectedByItsSignatureWhateverTheName) {
  std::string path = temp_path("named.log");  // the name says candump
  blf_write(path, {blf_frame(kBlfT0, "can0", 0x123, "00")});
  auto r = read_all(path, {}, LogFormat::blf);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].id, 0x123u);
}

TEST(LogBlf, ReadsStdin) {
  auto frames = blf_mix();
  std::string path = temp_path("stdin.blf");
  blf_write(path, frames);
  int saved = dup(0);
  int fd = open(path.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  dup2(fd, 0);
  close(fd);
  std::vector<Frame> got;
  {
    auto r = open_log_reader("-");
    EXPECT_EQ(r->format(), LogFormat::blf);
    while (auto f = r->next()) got.push_back(*f);
  }
  dup2(saved, 0);
  close(saved);
  blf_expect_same(got, frames);
}

TEST(LogBlf, AnEmptyFileIsAnEmptyLogAndAnEmptyLogIsAHeader) {
  EXPECT_TRUE(read_all(write_file("empty.blf", ""), {}, LogFormat::blf).frames.empty());
  std::string path = temp_path("none.blf");
  open_log_writer(path, LogFormat::blf)->close();
  std::string s = slurp(path);
  EXPECT_EQ(s, blf_file_header(std::vector<std::uint16_t>(8, 0)).replace(16, 8, blf_le(144, 8)).replace(24, 8, blf_le(144, 8)).replace(12, 4, std::string("\x02\x06\x08\x01", 4)));
  auto r = read_all(path);
  EXPECT_TRUE(r.frames.empty());
  EXPECT_EQ(r.stats.bad_lines, 0u);
}

TEST(LogBlf, FlushLeavesAFileThatReadsToThereWithItsCounts) {
  // What sail-can record relies on: a recorder killed after a flush() leaves a whole file.
  auto frames = blf_mix();
  std::string path = temp_path("flushed.blf");
  auto w = open_log_writer(path, LogFormat::blf);
  for (std::size_t i = 0; i < 5; ++i) w->write(frames[i]);
  w->flush();
  std::string s = slurp(path);
  EXPECT_EQ(blf_u32(s, 16), s.size());
  EXPECT_EQ(blf_u32(s, 32), 5u);
  blf_expect_same(blf_read_strict(path), std::vector<Frame>(frames.begin(), frames.begin() + 5));
  for (std::size_t i = 5; i < frames.size(); ++i) w->write(frames[i]);
  w->close();
  EXPECT_THROW(w->write(frames[0]), std::logic_error);
  s = slurp(path);
  EXPECT_EQ(blf_u32(s, 16), s.size());
  EXPECT_EQ(blf_u32(s, 32), frames.size());
  blf_expect_same(blf_read_strict(path), frames);  // two containers
}

TEST(LogBlf, StampsCountFromTheFirstFramesMillisecond) {
  // A frame stamped before the first one is written at the first one's millisecond.
  std::string path = temp_path("order.blf");
  blf_write(path, {blf_frame(kBlfT0 + 5'000'123, "can0", 1, ""), blf_frame(kBlfT0 + 5'000'001, "can0", 2, ""),
                   blf_frame(kBlfT0 + 4'000'000, "can0", 3, "")});
  auto got = blf_read_strict(path);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].t_ns, kBlfT0 + 5'000'123);
  EXPECT_EQ(got[1].t_ns, kBlfT0 + 5'000'001);
  EXPECT_EQ(got[2].t_ns, kBlfT0 + 5'000'000);
}

TEST(LogBlf, FramesTheChannelsCannotHoldAreDropped) {
  std::string path = temp_path("dropped.blf");
  auto w = open_log_writer(path, LogFormat::blf);
  Frame fd = blf_frame(kBlfT0, "can255", 0x10, "00");
  fd.fd = true;
  w->write(fd);  // CAN FD channels are a byte: bus 255 is channel 256
  w->write(blf_frame(kBlfT0, "can255", 0x10, "00"));  // classic channels are 16 bits
  Frame err = blf_frame(kBlfT0, "can0", 0x80, "00");
  err.error = true;
  err.fd = true;
  w->write(err);
  fd.bus = "can254";
  w->write(fd);
  w->close();
  EXPECT_EQ(w->dropped(), 2u);
  EXPECT_EQ(w->dropped_reasons(),
            "1 error frame(s) marked CAN FD or longer than 8 bytes (CAN_ERROR_EXT holds 8), 1 frame(s) on a bus "
            "numbered beyond BLF's channels (CAN FD: up to 254, classic: up to 65534)");
  auto got = blf_read_strict(path);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].bus.str(), "can255");
  EXPECT_EQ(got[1].bus.str(), "can254");
  EXPECT_TRUE(got[1].fd);
}

TEST(LogBlf, ChannelsNameBusesAfterTheDefaultBus) {
  std::string path = temp_path("vcan.blf");
  blf_write(path, {blf_frame(kBlfT0, "vcan3", 1, ""), blf_frame(kBlfT0, "gw", 2, "")});
  LogReadOptions o;
  o.default_bus = "vcan0";
  auto r = read_all(path, o);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[0].bus.str(), "vcan3");
  EXPECT_EQ(r.frames[1].bus.str(), "vcan0");  // no number: channel 1
}

TEST(LogBlf, RefusesToWriteToAPipe) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  std::string path = "/proc/self/fd/" + std::to_string(fds[1]);
  try {
    open_log_writer(path, LogFormat::blf);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot write BLF to '" + path +
                                         "': it is not seekable (a pipe or terminal), and BLF's file header is "
                                         "patched with the object count and times when the log is closed; write to "
                                         "a file instead");
  }
  close(fds[0]);
  close(fds[1]);
  // A named pipe too, without waiting for a reader to open it.
  std::string fifo = temp_path("fifo.blf");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(open_log_writer(fifo, LogFormat::blf), std::runtime_error);
}

TEST(LogBlf, ReadsWhatOtherWritersWrite) {
  // Header v2 and 10 us stamps, CAN_MESSAGE2, CAN_FD_MESSAGE (python-can's FD object), a
  // stored container, an object cut by its container's end, unknown objects inside and
  // between containers, another header size.
  std::string fd_body = blf_le(2, 2) + '\0' + static_cast<char>(9) + blf_le(0x80000123u, 4) + blf_le(0, 4) + '\0' +
                        static_cast<char>(0x3) + static_cast<char>(12) + std::string(5, '\0');
  for (int i = 0; i < 64; ++i) fd_body += static_cast<char>(i < 12 ? 0xA0 + i : 0);
  std::string classic_fd_body = blf_le(1, 2) + '\0' + static_cast<char>(2) + blf_le(0x55, 4) + blf_le(0, 4) + '\0' +
                                '\0' + static_cast<char>(2) + std::string(5, '\0') + "\x01\x02" + std::string(62, '\0');
  std::string marker = blf_object(96, std::string(27, 'm'), 0);  // GLOBAL_MARKER, padded by 27 % 4
  std::string a = blf_object(86, blf_can_message(1, 0, 2, 0x7FF, std::string("\xDE\xAD", 2)), 12345, 2, 1) + marker +
                  blf_object(100, fd_body, 2'000'000'001);
  std::string cut = blf_object(1, blf_can_message(3, 0x81, 4, 0x10, ""), 3'000'000'000);  // Tx RTR, channel 3
  std::string b = blf_object(100, classic_fd_body, 3'000'000'001);
  std::string file = blf_file_header() + blf_top(65, "xyz") + blf_container(a + cut.substr(0, 20)) +
                     blf_container(cut.substr(20) + b, 0);
  std::string path = write_file("others.blf", file);
  auto r = read_all(path, {}, LogFormat::blf);
  EXPECT_TRUE(r.errors.empty()) << r.errors[0].line << ": " << r.errors[0].message;
  std::vector<Frame> want;
  want.push_back(blf_frame(kBlfT0 + 123'450'000, "can0", 0x7FF, "DEAD"));
  Frame fd = blf_frame(kBlfT0 + 2'000'000'001, "can1", 0x123, "A0A1A2A3A4A5A6A7A8A9AAAB", true);
  fd.fd = fd.brs = true;
  want.push_back(fd);
  Frame rtr = blf_frame(kBlfT0 + 3'000'000'000, "can2", 0x10, "");
  rtr.rtr = true;
  rtr.len = 4;
  want.push_back(rtr);
  want.push_back(blf_frame(kBlfT0 + 3'000'000'001, "can0", 0x55, "0102"));
  blf_expect_same(r.frames, want);
  EXPECT_EQ(r.stats.lines, 6u);  // the top-level object, five in the containers
  EXPECT_EQ(r.stats.skipped, 2u);
  EXPECT_EQ(r.stats.events_skipped, 2u);
}

TEST(LogBlf, TruncatedFiles) {
  auto frames = blf_mix();
  std::string path = temp_path("whole.blf");
  blf_write(path, frames);
  std::string s = slurp(path);
  std::uint64_t size = blf_u32(s, 144 + 8);
  std::string cut = write_file("cut.blf", s.substr(0, s.size() - 10));
  auto r = read_all(cut);
  EXPECT_TRUE(r.frames.empty());
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].line, 144u);
  EXPECT_EQ(r.errors[0].message, "truncated container: its " + std::to_string(size) + " bytes end the file after " +
                                     std::to_string(s.size() - 10 - 144));
  EXPECT_EQ(r.stats.bad_lines, 1u);
  EXPECT_EQ(blf_strict_error(cut), cut + ": at byte 144: truncated container: its " + std::to_string(size) +
                                       " bytes end the file after " + std::to_string(s.size() - 10 - 144));

  std::string head = write_file("head.blf", s.substr(0, 50));
  EXPECT_EQ(blf_strict_error(head), head + ": at byte 0: truncated file header: the file ends after 50 of its 144 bytes");
  std::string head2 = write_file("head2.blf", s.substr(0, 100));
  EXPECT_EQ(blf_strict_error(head2), head2 + ": at byte 0: truncated file header: the file ends before the 144 bytes it declares");
  std::string obj = write_file("obj.blf", s.substr(0, 150));
  EXPECT_EQ(blf_strict_error(obj), obj + ": at byte 144: truncated object header: the file ends after 6 of its 16 bytes");

  // An object whose container ends the file before the object does.
  std::string o = blf_object(1, blf_can_message(1, 0, 1, 0x10, "\x01"), 0);
  std::string part = write_file("part.blf", blf_file_header() + blf_container(o + o.substr(0, 40)));
  EXPECT_EQ(blf_strict_error(part), part + ": at byte 144: object 2 (CAN_MESSAGE) of 48 bytes is cut short: the file ends "
                                           "after 40 of them");
  auto pr = read_all(part);
  EXPECT_EQ(pr.frames.size(), 1u);
  EXPECT_EQ(pr.stats.bad_lines, 1u);
}

TEST(LogBlf, CorruptContainersAreSkippedWithTheRestRead) {
  std::string one = blf_object(1, blf_can_message(1, 0, 1, 0x10, "\x01"), 0);
  std::string two = blf_object(1, blf_can_message(1, 0, 1, 0x20, "\x02"), 1000);
  std::string bad = blf_container(one);
  bad[16 + 16] = '\xFF';  // the zlib stream's header
  bad[16 + 17] = '\xFF';
  std::string path = write_file("corrupt.blf", blf_file_header() + bad + blf_container(two));
  auto r = read_all(path);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].id, 0x20u);
  EXPECT_EQ(r.frames[0].t_ns, kBlfT0 + 1000);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].line, 144u);
  EXPECT_EQ(r.errors[0].message, "corrupt zlib data: incorrect header check");
  EXPECT_TRUE(r.errors[0].byte_offset);
  EXPECT_EQ(error_position(r.errors[0]), path + ": at byte 144");
  EXPECT_EQ(blf_strict_error(path), path + ": at byte 144: corrupt zlib data: incorrect header check");

  // Garbage between containers: found the next object.
  std::string junk = write_file("junk.blf", blf_file_header() + "garbage!" + blf_container(two));
  auto j = read_all(junk);
  ASSERT_EQ(j.frames.size(), 1u);
  ASSERT_EQ(j.errors.size(), 1u);
  EXPECT_EQ(j.errors[0].line, 144u);
  EXPECT_EQ(j.errors[0].message, "expected an object signature 'LOBJ', got 'garb' (searching for the next object)");

  // Not BLF at all.
  std::string text = write_file("text.log", "(1.0) can0 123#00\n");
  LogReadOptions o;
  o.format = LogFormat::blf;
  o.strict = true;
  try {
    open_log_reader(text, o)->next();
    ADD_FAILURE() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(std::string(e.what()),
              text + ": at byte 0: truncated file header: the file ends after 18 of its 144 bytes");
  }
  std::string longer = write_file("text2.log", std::string(100, 'x'));
  try {
    open_log_reader(longer, o)->next();
    ADD_FAILURE() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(std::string(e.what()),
              longer + ": at byte 0: not a BLF file: expected the signature 'LOGG', got 'xxxx' (searching for the first object)");
  }
}

TEST(LogBlf, HostileSizesAreRefusedBeforeUse) {
  std::string good = blf_object(1, blf_can_message(1, 0, 1, 0x20, "\x02"), 0);
  struct Case {
    std::string file;
    std::uint64_t at;
    std::string message;
  };
  std::string huge = blf_container(good, 2, 0xFFFFFFFF);
  std::string big_obj = good;
  big_obj.replace(8, 4, blf_le(1u << 20, 4));
  std::string tiny_obj = good;
  tiny_obj.replace(8, 4, blf_le(8, 4));
  std::string short_obj = blf_object(101, std::string(10, '\0'), 0);
  std::string fd64 = blf_object(101, std::string(2, '\0') + static_cast<char>(64) + std::string(37, '\0'), 0);
  std::string std_id = blf_object(1, blf_can_message(1, 0, 0, 0x800, ""), 0);
  std::string fd_rtr = blf_object(101, std::string(12, '\0') + blf_le(0x1010, 4) + std::string(24, '\0'), 0);
  std::string late = blf_object(1, blf_can_message(1, 0, 0, 0x1, ""), ~0ULL);
  std::string method = blf_container(good, 7);
  const Case cases[] = {
      {huge, 144, "container declares 4294967295 uncompressed bytes: a container holds at most 4 MiB (python-can "
                  "writes 128 KiB)"},
      {blf_container(big_obj), 144, "object 1 (CAN_MESSAGE): size 1048576 is beyond the 4096 bytes a frame object "
                                    "may take (searching for the next object)"},
      {blf_container(tiny_obj), 144, "object 1 (CAN_MESSAGE): size 8 is smaller than the object header's 16 bytes "
                                     "(searching for the next object)"},
      {blf_container(short_obj), 144, "object 1 (CAN_FD_MESSAGE_64): size 42 is smaller than its 32-byte header "
                                      "and 40-byte body"},
      {blf_container(fd64), 144, "object 1 (CAN_FD_MESSAGE_64): 64 valid data bytes do not fit the object's 0 bytes "
                                 "of data"},
      {blf_container(std_id), 144, "object 1 (CAN_MESSAGE): 11-bit id 0x800 is above 0x7FF (no 29-bit flag)"},
      {blf_container(fd_rtr), 144, "object 1 (CAN_FD_MESSAGE_64): a CAN FD frame with the remote (RTR) flag: CAN "
                                   "FD has no remote frames"},
      {blf_container(late), 144, "object 1 (CAN_MESSAGE): time stamp 18446744073709551615 ns from the start falls "
                                 "outside the years 1677-2262"},
      {method, 144, "unknown compression method 7 (expected 0, stored, or 2, zlib)"},
      {blf_top(10, "short"), 144, "container of 21 bytes: expected 32 to 4195629 (a container holds at most 4 MiB; "
                                  "python-can writes 128 KiB)"},
  };
  int i = 0;
  for (const auto& c : cases) {
    std::string path = write_file("hostile" + std::to_string(i++) + ".blf",
                                  blf_file_header() + c.file + blf_container(good));
    auto r = read_all(path);
    ASSERT_EQ(r.errors.size(), 1u) << c.message;
    EXPECT_EQ(r.errors[0].line, c.at);
    EXPECT_EQ(r.errors[0].message, c.message);
    ASSERT_EQ(r.frames.size(), 1u) << c.message;  // the next container still reads
    EXPECT_EQ(r.frames[0].id, 0x20u);
  }
  std::string bad_date = write_file("date.blf", blf_file_header({2015, 13, 0, 1, 0, 0, 0, 0}));
  EXPECT_EQ(blf_strict_error(bad_date), bad_date + ": at byte 0: bad start time 2015-13-01 00:00:00.000 in the file header "
                                                   "(expected a date of the years 1678-2261): the stamps count from "
                                                   "1970");
}

// ---- python-can (suite LogBlfIntegration: they run a program, so ctest labels them so) ----

namespace {

const char* kBlfPython = "/usr/bin/python3";

bool blf_have_python_can() {
  static const bool ok = std::filesystem::exists(kBlfPython) &&
                         sail::test::run(std::string(kBlfPython) + " -c 'import can'").status == 0;
  return ok;
}

#define BLF_REQUIRE_PYTHON_CAN()     \
  if (!blf_have_python_can())        \
  GTEST_SKIP() << kBlfPython << " cannot import can (Debian's python3-can is not installed)"

// python-can's fields for one frame, as the scripts below print them: time in us, id,
// extended, dlc (bytes), data, is_fd, bitrate_switch, esi, remote, error, channel.
std::string blf_describe(const Frame& f) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%lld %x %d %d ", static_cast<long long>(f.t_ns / 1000), f.id, f.extended, f.len);
  std::string s = buf;
  s += f.rtr || f.len == 0 ? "-" : payload_hex(f, false);
  std::snprintf(buf, sizeof buf, " %d %d %d %d %d ", f.fd, f.brs, f.esi, f.rtr, f.error);
  s += buf;
  s += std::string(f.bus.view().substr(3));
  return s;
}

const char* kBlfShow = R"PY(
def show(m, t=None):
    data = m.data.hex() if m.data and not m.is_remote_frame else "-"
    print(t if t is not None else round(m.timestamp * 1e6), format(m.arbitration_id, "x"), int(m.is_extended_id),
          m.dlc, data, int(m.is_fd), int(m.bitrate_switch), int(m.error_state_indicator), int(m.is_remote_frame),
          int(m.is_error_frame), m.channel)
)PY";

std::vector<std::string> blf_python(const std::string& script, const std::string& args) {
  std::string path = temp_path("blf_script.py");
  std::ofstream(path) << kBlfShow << script;
  auto r = sail::test::run("TZ=UTC " + std::string(kBlfPython) + " " + path + " " + args);
  EXPECT_EQ(r.status, 0) << r.err;
  std::vector<std::string> lines;
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Whole-microsecond stamps (python's float seconds hold about 0.2 us at 1.4e9 s).
std::vector<Frame> blf_python_frames() {
  auto v = blf_mix();
  for (auto& f : v) f.t_ns -= f.t_ns % 1000;
  return v;
}

}  // namespace

TEST(LogBlfIntegration, PythonCanReadsOurFilesFrameForFrame) {
  BLF_REQUIRE_PYTHON_CAN();
  auto frames = blf_python_frames();
  // And enough classic frames for a second container.
  for (int i = 0; i < 3000; ++i)
    frames.push_back(blf_frame(kBlfT0 + 500'000'000 + i * 1000LL, "can1", static_cast<std::uint32_t>(i),
                               "0102030405", true));
  std::string path = temp_path("for_python.blf");
  blf_write(path, frames);
  auto got = blf_python("import can, sys\nfor m in can.BLFReader(sys.argv[1]): show(m)\n", path);
  ASSERT_EQ(got.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i)
    ASSERT_EQ(got[i], blf_describe(frames[i])) << "frame " << i << ": " << format_candump_line(frames[i]);
}

TEST(LogBlfIntegration, WeReadPythonCansFilesFrameForFrame) {
  BLF_REQUIRE_PYTHON_CAN();
  // python-can writes classic frames as CAN_MESSAGE, CAN FD as CAN_FD_MESSAGE, error frames
  // as CAN_ERROR_EXT; small containers cut objects in two. Stamps k/64 s apart are exact
  // in its float seconds; it prints what it wrote, in microseconds.
  const char* script = R"PY(
import can, random, sys
random.seed(18)
w = can.BLFWriter(sys.argv[1], max_container_size=1000)
lens = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]
for k in range(400):
    kind = k % 5
    ext = random.random() < 0.5
    aid = random.randrange(0x20000000 if ext else 0x800)
    kw = dict(timestamp=1436509052 + k / 64, arbitration_id=aid, is_extended_id=ext, channel=k % 4)
    if kind == 0:
        m = can.Message(is_remote_frame=True, dlc=random.randrange(9), **kw)
    elif kind in (1, 2):
        n = random.choice(lens)
        m = can.Message(is_fd=True, bitrate_switch=random.random() < 0.5, error_state_indicator=random.random() < 0.5,
                        data=bytes(random.randrange(256) for _ in range(n)), **kw)
    elif kind == 3:
        m = can.Message(is_error_frame=True, data=bytes(random.randrange(256) for _ in range(8)), **kw)
    else:
        m = can.Message(data=bytes(random.randrange(256) for _ in range(random.randrange(9))), **kw)
    w.on_message_received(m)
    show(m, 1436509052000000 + k * 15625)
w.stop()
)PY";
  std::string path = temp_path("from_python.blf");
  auto wrote = blf_python(script, path);
  ASSERT_EQ(wrote.size(), 400u);
  auto got = blf_read_strict(path);
  ASSERT_EQ(got.size(), wrote.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].t_ns % 1000, 0) << "frame " << i;
    ASSERT_EQ(blf_describe(got[i]), wrote[i]) << "frame " << i;
  }
}
