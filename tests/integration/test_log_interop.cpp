// Our log files against the peers that define the formats: python-can reads what we
// write and we read what it writes; can-utils log2asc/asc2log convert our logs and we
// read their output. Frame for frame, every field.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sail/can/log.hpp"
#include "can/log_test_util.hpp"

using namespace sail::can;
using namespace sail::can::test;

namespace {

struct Run {
  int rc = -1;
  std::string out;
};

// Runs a shell command; stdout is captured, stderr goes to the test log.
Run run(const std::string& cmd) {
  Run r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

const char* kPython = "/usr/bin/python3";

bool have_python_can() {
  static const bool ok = std::filesystem::exists(kPython) &&
                         run(std::string(kPython) + " -c 'import can' 2>/dev/null").rc == 0;
  return ok;
}

bool have_tool(const std::string& name) { return run("command -v " + name + " >/dev/null 2>&1").rc == 0; }

#define REQUIRE_PYTHON_CAN() \
  if (!have_python_can()) GTEST_SKIP() << kPython << " with python-can (Debian python3-can) is not installed"
#define REQUIRE_TOOL(name) \
  if (!have_tool(name)) GTEST_SKIP() << name << " (can-utils) is not installed"

std::vector<Frame> read_frames(const std::string& path, LogFormat format) {
  LogReadOptions opts;
  opts.strict = true;
  opts.format = format;
  auto r = open_log_reader(path, opts);
  std::vector<Frame> frames;
  while (auto f = r->next()) frames.push_back(*f);
  return frames;
}

void write_frames(const std::string& path, LogFormat format, const std::vector<Frame>& frames) {
  auto w = open_log_writer(path, format);
  for (const auto& f : frames) w->write(f);
  w->close();
}

constexpr std::int64_t kT0 = 1436509052LL * 1'000'000'000;  // a whole second

struct Mix {
  bool error_frames = true;
  bool fd_empty = true;  // python-can's ASC reader takes an empty CAN FD frame for RTR
};

// Increasing times from a whole second (log2asc counts from the first frame, our
// writer from its second), microsecond steps, buses can0..can3.
std::vector<Frame> interop_frames(std::uint64_t seed, int n, Mix mix) {
  static const std::uint8_t fd_lens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  std::mt19937_64 rng(seed);
  std::vector<Frame> frames;
  std::int64_t t = kT0;
  for (int i = 0; i < n; ++i) {
    Frame f;
    f.t_ns = t;
    t += static_cast<std::int64_t>(1 + rng() % 5000) * 1000;
    f.bus.assign("can" + std::to_string(rng() % 4));
    f.extended = rng() % 2;
    f.id = static_cast<std::uint32_t>(f.extended ? rng() % (kMaxExtendedId + 1) : rng() % (kMaxStandardId + 1));
    switch (rng() % 8) {
      case 0:
        f.rtr = true;
        f.len = static_cast<std::uint8_t>(rng() % 9);
        break;
      case 1:
      case 2:
        f.fd = true;
        f.brs = rng() % 2;
        f.esi = rng() % 2;
        f.len = fd_lens[(mix.fd_empty ? 0 : 1) + rng() % (mix.fd_empty ? 16 : 15)];
        break;
      case 3:
        if (mix.error_frames) {
          // CAN_ERR_BUSERROR (0x80) is what python-can recognises as an error frame.
          f.error = true;
          f.extended = false;
          f.id = 0x80 | static_cast<std::uint32_t>(rng() % 0x100);
          f.len = 8;
          break;
        }
        [[fallthrough]];
      default:
        f.len = static_cast<std::uint8_t>(rng() % 9);
    }
    if (!f.rtr)
      for (std::size_t k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(rng());
    frames.push_back(f);
  }
  return frames;
}

// A python-can Message as one line, the way the python side prints it below.
std::string describe(const Frame& f, const std::string& channel) {
  // python-can keeps only "an error frame" and the time, with Message's defaults.
  if (f.error) return std::to_string(f.t_ns / 1000) + " 0 1 0 1 0 0 0 0 - None";
  char head[160];
  std::snprintf(head, sizeof head, "%lld %x %d %d %d %d %d %d %d ", static_cast<long long>(f.t_ns / 1000),
                f.id, f.extended, f.rtr, f.error, f.fd, f.brs, f.esi, f.len);
  std::string s = head;
  if (f.rtr || f.len == 0) s += "-";
  for (std::size_t i = 0; !f.rtr && i < f.len; ++i) {
    char b[4];
    std::snprintf(b, sizeof b, "%02x", f.data[i]);
    s += b;
  }
  return s + " " + channel;
}

const char* kPrintMessages = R"PY(
def show(m):
    data = m.data.hex() if m.data and not m.is_remote_frame else "-"
    print(round(m.timestamp * 1e6), format(m.arbitration_id, "x"), int(m.is_extended_id), int(m.is_remote_frame),
          int(m.is_error_frame), int(m.is_fd), int(m.bitrate_switch), int(m.error_state_indicator), m.dlc, data,
          m.channel)
)PY";

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

std::string python(const std::string& script, const std::string& args) {
  std::string path = temp_path("script.py");
  std::ofstream(path) << kPrintMessages << script;
  auto r = run("TZ=UTC " + std::string(kPython) + " " + path + " " + args);
  EXPECT_EQ(r.rc, 0) << "python failed";
  return r.out;
}

}  // namespace

TEST(LogInterop, PythonCanReadsOurCandumpLog) {
  REQUIRE_PYTHON_CAN();
  auto frames = interop_frames(1, 3000, {});
  std::string path = temp_path("ours.log");
  write_frames(path, LogFormat::candump, frames);
  auto got = lines_of(python("import can, sys\nfor m in can.LogReader(sys.argv[1]): show(m)\n", path));
  ASSERT_EQ(got.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i)
    ASSERT_EQ(got[i], describe(frames[i], frames[i].bus.str())) << "frame " << i << ": " << format_candump_line(frames[i]);
}

TEST(LogInterop, PythonCanReadsOurAscLog) {
  REQUIRE_PYTHON_CAN();
  auto frames = interop_frames(2, 3000, {.error_frames = false, .fd_empty = false});
  std::string path = temp_path("ours.asc");
  write_frames(path, LogFormat::asc, frames);
  auto got = lines_of(python(
      "import can, sys\nfor m in can.ASCReader(sys.argv[1], relative_timestamp=False): show(m)\n", path));
  ASSERT_EQ(got.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    // python-can numbers ASC channels from 0 (channel 1 = 0), as we name them can0.
    std::string ch = std::string(frames[i].bus.view().substr(3));
    ASSERT_EQ(got[i], describe(frames[i], ch)) << "frame " << i << ": " << format_candump_line(frames[i]);
  }
}

TEST(LogInterop, WeReadPythonCanLogsFrameForFrame) {
  REQUIRE_PYTHON_CAN();
  std::string log = temp_path("py.log"), asc = temp_path("py.asc");
  const char* script = R"PY(
import can, random, sys
random.seed(20240611)
msgs = []
t_us = 1436509052249000  # a whole millisecond: ASCWriter keeps only milliseconds in its date
for i in range(3000):
    ch = random.randrange(3)
    ext = random.random() < 0.5
    aid = random.randrange(0x20000000 if ext else 0x800)
    kind = random.randrange(4)
    ts = t_us / 1e6
    if kind == 0:
        m = can.Message(timestamp=ts, arbitration_id=aid, is_extended_id=ext, is_remote_frame=True,
                        dlc=random.randrange(9), channel=ch)
    elif kind == 1:
        n = random.choice([1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64])
        m = can.Message(timestamp=ts, arbitration_id=aid, is_extended_id=ext, is_fd=True,
                        bitrate_switch=random.random() < 0.5, error_state_indicator=random.random() < 0.5,
                        data=bytes(random.randrange(256) for _ in range(n)), channel=ch)
    else:
        n = random.randrange(9)
        m = can.Message(timestamp=ts, arbitration_id=aid, is_extended_id=ext,
                        data=bytes(random.randrange(256) for _ in range(n)), channel=ch)
    msgs.append(m)
    t_us += random.randrange(1, 5000)
for writer in (can.CanutilsLogWriter(sys.argv[1]), can.ASCWriter(sys.argv[2])):
    for m in msgs:
        writer.on_message_received(m)
    writer.stop()
for m in msgs:
    show(m)
)PY";
  auto expected = lines_of(python(script, log + " " + asc));
  ASSERT_EQ(expected.size(), 3000u);

  // Back from python's lines to frames.
  auto frames_from = [&](bool candump) {
    std::vector<Frame> out;
    for (const auto& line : expected) {
      std::istringstream in(line);
      long long us;
      std::string id, data, ch;
      int ext, rtr, err, fd, brs, esi, dlc;
      in >> us >> id >> ext >> rtr >> err >> fd >> brs >> esi >> dlc >> data >> ch;
      Frame f;
      f.t_ns = us * 1000;
      f.id = static_cast<std::uint32_t>(std::stoul(id, nullptr, 16));
      f.extended = ext;
      f.rtr = rtr;
      f.fd = fd;
      f.brs = brs;
      f.esi = esi;
      // python-can's candump writer drops the RTR length ("123#R").
      f.len = static_cast<std::uint8_t>(rtr && candump ? 0 : dlc);
      for (std::size_t i = 0; data != "-" && i < f.len; ++i)
        f.data[i] = static_cast<std::uint8_t>(std::stoul(data.substr(2 * i, 2), nullptr, 16));
      f.bus.assign("can" + ch);
      out.push_back(f);
    }
    return out;
  };

  auto want_log = frames_from(true);
  auto got_log = read_frames(log, LogFormat::candump);
  ASSERT_EQ(got_log.size(), want_log.size());
  for (std::size_t i = 0; i < want_log.size(); ++i)
    ASSERT_EQ(got_log[i], want_log[i]) << "candump frame " << i << ": " << expected[i] << " read as "
                                       << format_candump_line(got_log[i]);

  auto want_asc = frames_from(false);
  auto got_asc = read_frames(asc, LogFormat::asc);
  ASSERT_EQ(got_asc.size(), want_asc.size());
  for (std::size_t i = 0; i < want_asc.size(); ++i)
    ASSERT_EQ(got_asc[i], want_asc[i]) << "asc frame " << i << ": " << expected[i] << " read as "
                                       << format_candump_line(got_asc[i]);
}

TEST(LogInterop, Log2ascConvertsOurCandumpLogIntoOurAscBytes) {
  REQUIRE_TOOL("log2asc");
  auto frames = interop_frames(3, 3000, {});
  std::string log = temp_path("l2a.log"), theirs = temp_path("l2a_theirs.asc"), ours = temp_path("l2a_ours.asc");
  write_frames(log, LogFormat::candump, frames);
  write_frames(ours, LogFormat::asc, frames);
  auto r = run("TZ=UTC log2asc -I " + log + " -O " + theirs + " can0 can1 can2 can3");
  ASSERT_EQ(r.rc, 0) << "log2asc could not read our candump log";
  // log2asc writes no trigger block lines; everything else is the same bytes.
  std::string ours_text;
  for (const auto& line : lines_of(slurp(ours)))
    if (line.rfind("Begin Triggerblock", 0) != 0 && line != "End TriggerBlock") ours_text += line + "\n";
  auto theirs_lines = lines_of(slurp(theirs));
  auto ours_lines = lines_of(ours_text);
  ASSERT_EQ(theirs_lines.size(), ours_lines.size());
  for (std::size_t i = 0; i < ours_lines.size(); ++i) ASSERT_EQ(ours_lines[i], theirs_lines[i]) << "line " << i + 1;

  // And their ASC reads back as our frames (error frames are skipped on reading).
  std::vector<Frame> want;
  for (const auto& f : frames)
    if (!f.error) want.push_back(f);
  auto got = read_frames(theirs, LogFormat::asc);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) ASSERT_EQ(got[i], want[i]) << "frame " << i;
}

TEST(LogInterop, Asc2logReadsOurAscLog) {
  REQUIRE_TOOL("asc2log");
  auto frames = interop_frames(4, 3000, {.error_frames = false, .fd_empty = true});
  std::string asc = temp_path("a2l.asc"), back = temp_path("a2l.log");
  write_frames(asc, LogFormat::asc, frames);
  auto r = run("TZ=UTC asc2log -I " + asc + " -O " + back + " 2>/dev/null");
  ASSERT_EQ(r.rc, 0);
  auto got = read_frames(back, LogFormat::candump);
  ASSERT_EQ(got.size(), frames.size());
  // asc2log cannot read our (or any) date line without a de_DE/en_US locale and stamps
  // from the current time instead: compare times relative to the first frame.
  const std::int64_t shift = got[0].t_ns - frames[0].t_ns;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    Frame g = got[i];
    g.t_ns -= shift;
    ASSERT_EQ(g, frames[i]) << "frame " << i << ": " << format_candump_line(frames[i]) << " came back as "
                            << format_candump_line(got[i]);
  }
}
