// sail-can monitor and plot as a user runs them: the table printed once at the end of a
// log or a stream, the live table on a terminal (tmux), the plot page's charts and legend,
// and the page rendered by a browser (Chromium, when installed).
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "test_support.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/log.hpp"

namespace fs = std::filesystem;
using namespace sail::can;
using namespace sail::test;

namespace {

const std::string kMonDbc = source("dbc/toyota_rav4_tss2.dbc");
const std::string kMonSample = source("tests/fuzz/seeds/sample.log");

std::size_t mon_count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

// A candump log: SPEED (14.06 km/h) at 50 Hz and ACC_CONTROL (ACCEL_CMD -0.5) at 10 Hz for
// `seconds`, and the unknown id 0x7FF every half second.
void write_mon_log(const std::string& path, double seconds) {
  Codec codec(parse_dbc_file(kMonDbc));
  Frame speed = codec.encode("SPEED", {{"SPEED", 14.06}, {"ENCODER", 221.0}}).frame;
  Frame acc = codec.encode("ACC_CONTROL", {{"ACCEL_CMD", -0.5}, {"ACC_TYPE", 1.0}}).frame;
  Frame other = make_frame(0x7FF, "0102");
  auto w = open_log_writer(path, LogFormat::candump);
  const std::int64_t t0 = 1'436'509'052'000'000'000;
  for (std::int64_t k = 0; k * 0.02 < seconds; ++k) {
    const std::int64_t t = t0 + k * 20'000'000;
    speed.t_ns = t, speed.bus = "vcan0";
    w->write(speed);
    if (k % 5 == 0) acc.t_ns = t + 1'000'000, acc.bus = "vcan0", w->write(acc);
    if (k % 25 == 0) other.t_ns = t + 2'000'000, other.bus = "vcan0", w->write(other);
  }
  w->close();
}

// The line of `screen` that starts with `prefix`, or "".
std::string mon_line(const std::string& screen, const std::string& prefix) {
  std::istringstream in(screen);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(prefix, 0) == 0) return line;
  return "";
}

// A tmux server of its own, its socket in the test's scratch directory (-S: parallel tests
// never share one, and nothing is left in /tmp/tmux-UID), killed with its sessions when the
// test ends.
struct MonTmux {
  explicit MonTmux(const TempDir& d) : socket(d / "tmux.sock") {}
  std::string socket;
  std::string cmd(const std::string& args) const { return "env -u TMUX tmux -S " + socket + " " + args; }
  ~MonTmux() { std::system((cmd("kill-server") + " >/dev/null 2>&1").c_str()); }
  std::string capture() const { return run(cmd("capture-pane -p -t mon")).out; }
  bool alive() const { return run(cmd("has-session -t mon")).status == 0; }
  // A format of the pane's ("#{pane_dead}"), as tmux prints it.
  std::string pane(const std::string& format) const { return run(cmd("display -p -t mon '" + format + "'")).out; }
  // Polls the pane until `done` holds for its text (at most `seconds`); the last capture.
  template <typename F>
  std::string wait_for(F&& done, double seconds) const {
    std::string screen;
    for (auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
         std::chrono::steady_clock::now() < end; std::this_thread::sleep_for(std::chrono::milliseconds(200))) {
      screen = capture();
      if (done(screen)) break;
    }
    return screen;
  }
  bool wait_exit(double seconds) const {
    for (auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
         std::chrono::steady_clock::now() < end; std::this_thread::sleep_for(std::chrono::milliseconds(100)))
      if (!alive()) return true;
    return false;
  }
};

const char* const kMonTmux = "/usr/bin/tmux";
// write_mon_log's 3 s as the table shows them at its end.
const char* const kMonSpeed = "SPEED                        0x0B4           150      50.0     0.000";
const char* const kMonUnknown = "(unknown)                    0x7FF             6       2.0     0.478";

}  // namespace

TEST(SailCanMonitor, OncePrintsTheTableAtTheEndOfALog) {
  RunResult r = run(bin("sail-can") + " monitor --once --dbc " + kMonDbc + " " + kMonSample);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out,
            "4 frames, 1 message, 2 unknown ids, 0 error frames\n"
            "MESSAGE                      ID           FRAMES   RATE Hz     AGE s\n"
            "ACC_CONTROL                  0x343             1         -     0.020\n"
            "  ACCEL_CMD                  -0.500 m/s^2\n"
            "  ACC_MALFUNCTION            ok (0)\n"
            "  MINI_CAR                   0\n"
            "  ACC_TYPE                   0\n"
            "  CANCEL_REQ                 0\n"
            "  PERMIT_BRAKING             0\n"
            "  RELEASE_STANDSTILL         0\n"
            "  ACCEL_CMD_ALT              0.00 m/s^2\n"
            "  CHECKSUM                   0\n"
            "(unknown)                    0x123             2     100.0     0.000\n"
            "(unknown)                    0x1ABCDEF0        1         -     0.020\n");
  EXPECT_EQ(r.err, "");
}

TEST(SailCanMonitor, AStreamOnStdinNotATerminalPrintsTheTableOnce) {
  TempDir d;
  write_mon_log(d / "drive.log", 3.0);
  // stdout is a file, not a terminal: no --once needed.
  RunResult r = run("(cat " + (d / "drive.log") + " | " + bin("sail-can") + " monitor --dbc " + kMonDbc + ")");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(mon_line(r.out, "ACC_CONTROL "), "ACC_CONTROL                  0x343            30      10.0     0.079");
  EXPECT_EQ(mon_line(r.out, "SPEED "), kMonSpeed);
  EXPECT_EQ(mon_line(r.out, "  SPEED "), "  SPEED                      14.06 km/h");
  EXPECT_EQ(mon_line(r.out, "  ACC_TYPE "), "  ACC_TYPE                   ok (1)");
  EXPECT_EQ(mon_line(r.out, "(unknown) "), kMonUnknown);
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')), "186 frames, 2 messages, 1 unknown id, 0 error frames");
}

TEST(SailCanMonitor, OnceOnABusPrintsTheTableWhenStopped) {
  // A free UDP port for the monitor: bind one, note it, release it.
  int probe = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(probe, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(probe, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ::getsockname(probe, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(probe);
  const std::string port = std::to_string(ntohs(addr.sin_port));
  char hex_port[8];
  std::snprintf(hex_port, sizeof hex_port, "%04X", static_cast<unsigned>(ntohs(addr.sin_port)));
  // The monitor listens; five cannelloni datagrams of two frames come; SIGTERM stops it.
  TempDir d;
  std::ofstream(d / "bus.sh") << bin("sail-can") << " monitor --once --dbc " << kMonDbc << " udp://127.0.0.1:" << port
                              << " & m=$!\n"
                              // Until the monitor's socket is bound (/proc/net/udp: local address 0100007F:PORT).
                              << "for i in $(seq 100); do grep -q ':" << hex_port << " ' /proc/net/udp && break; sleep 0.1; done\n"
                              << "for i in 1 2 3 4 5; do " << bin("sail-can")
                              << " send --bus 'udp://127.0.0.1:0?peer=127.0.0.1:" << port
                              << "' 343#FE0C000000000000 7FF#01; sleep 0.1; done\nkill -TERM $m\nwait $m\n";
  RunResult r = run("sh " + (d / "bus.sh"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')), "10 frames, 1 message, 1 unknown id, 0 error frames") << r.out;
  // Rates and ages follow the sends' timing; the counts and values do not.
  EXPECT_EQ(mon_line(r.out, "ACC_CONTROL ").substr(0, 48), "ACC_CONTROL                  0x343             5") << r.out;
  EXPECT_EQ(mon_line(r.out, "  ACCEL_CMD "), "  ACCEL_CMD                  -0.500 m/s^2") << r.out;
  EXPECT_EQ(mon_line(r.out, "(unknown) ").substr(0, 48), "(unknown)                    0x7FF             5") << r.out;
}

TEST(SailCanMonitor, RealtimePacesALogByItsTimeStamps) {
  TempDir d;
  write_mon_log(d / "short.log", 0.6);  // 0.58 s from the first frame to the last
  const auto start = std::chrono::steady_clock::now();
  RunResult r = run(bin("sail-can") + " monitor --once --realtime --dbc " + kMonDbc + " " + (d / "short.log"));
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_GE(took, 0.58);
  EXPECT_EQ(mon_line(r.out, "SPEED "), "SPEED                        0x0B4            30      50.0     0.000");
}

TEST(SailCanMonitor, UsageErrorsNameWhatIsWrong) {
  RunResult rt = run(bin("sail-can") + " monitor --realtime --dbc " + kMonDbc + " sim:mon");
  EXPECT_EQ(rt.status, 2);
  EXPECT_EQ(rt.err, "sail-can: --realtime paces a log by its time stamps; sim:mon is a bus, live already\n");
  RunResult w = run(bin("sail-can") + " monitor --window 0 --dbc " + kMonDbc + " " + kMonSample);
  EXPECT_EQ(w.status, 2);
  EXPECT_EQ(w.err, "sail-can: --window must be above 0 and at most 3600 s\n");
  RunResult missing = run(bin("sail-can") + " monitor --dbc " + kMonDbc + " /nonexistent/drive.log");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("/nonexistent/drive.log"), std::string::npos) << missing.err;
  RunResult help = run(bin("sail-can") + " monitor --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("candump -L can0 | sail-can monitor --dbc dbc/toyota_rav4_tss2.dbc"), std::string::npos)
      << help.out;
}

TEST(SailCanMonitor, LiveInTmuxShowsTheLatestValuesAndRatesAndQuitsOnQ) {
  if (!fs::exists(kMonTmux)) GTEST_SKIP() << "tmux is absent (" << kMonTmux << ", Debian package tmux)";
  TempDir d;
  write_mon_log(d / "paced.log", 60.0);
  MonTmux tmux(d);
  // After the monitor the script prints its exit status and stays a while, so the terminal
  // the monitor leaves behind can be read (tmux's own #{pane_dead_status} is not always set).
  std::ofstream(d / "paced.sh") << bin("sail-can") << " monitor --realtime --dbc " << kMonDbc << " "
                                << (d / "paced.log") << "\necho \"monitor exit status $?\"\nsleep 30\n";
  ASSERT_EQ(run(tmux.cmd("new-session -d -s mon -x 120 -y 40 'sh " + (d / "paced.sh") + "'"))
                .status,
            0);
  // Two seconds in, the rate window is full: SPEED at 50 Hz, ACC_CONTROL at 10 Hz.
  std::this_thread::sleep_for(std::chrono::milliseconds(2200));
  const std::string screen = tmux.wait_for(
      [](const std::string& s) {
        return mon_line(s, "SPEED ").find(" 50.0 ") != std::string::npos &&
               mon_line(s, "ACC_CONTROL ").find(" 10.0 ") != std::string::npos;
      },
      10);
  EXPECT_EQ(mon_line(screen, "sail-can monitor: "), "sail-can monitor: " + (d / "paced.log") + "; q quits") << screen;
  EXPECT_NE(mon_line(screen, "SPEED ").find(" 50.0 "), std::string::npos) << screen;
  EXPECT_NE(mon_line(screen, "ACC_CONTROL ").find(" 10.0 "), std::string::npos) << screen;
  EXPECT_EQ(mon_line(screen, "  SPEED "), "  SPEED                      14.06 km/h") << screen;
  EXPECT_EQ(mon_line(screen, "  ENCODER "), "  ENCODER                    221") << screen;
  EXPECT_EQ(mon_line(screen, "  ACCEL_CMD "), "  ACCEL_CMD                  -0.500 m/s^2") << screen;
  EXPECT_EQ(mon_line(screen, "  ACC_TYPE "), "  ACC_TYPE                   ok (1)") << screen;
  EXPECT_EQ(mon_line(screen, "(unknown) ").substr(0, 39), std::string(kMonUnknown).substr(0, 39)) << screen;
  EXPECT_EQ(mon_line(screen, "MESSAGE "), "MESSAGE                      ID           FRAMES   RATE Hz     AGE s") << screen;
  EXPECT_EQ(tmux.pane("#{alternate_on}"), "1\n");

  // q: exit status 0, the alternate screen left (the shell's screen is back, no table on it).
  ASSERT_EQ(run(tmux.cmd("send-keys -t mon q")).status, 0);
  const std::string after =
      tmux.wait_for([](const std::string& s) { return !mon_line(s, "monitor exit status").empty(); }, 5);
  EXPECT_EQ(mon_line(after, "monitor exit status"), "monitor exit status 0") << "still running after q?\n" << after;
  EXPECT_EQ(after.find("MESSAGE "), std::string::npos) << after;
  EXPECT_EQ(tmux.pane("#{alternate_on}"), "0\n");
}

TEST(SailCanMonitor, LiveInTmuxFromAStreamOnStdinQuitsOnQ) {
  if (!fs::exists(kMonTmux)) GTEST_SKIP() << "tmux is absent (" << kMonTmux << ", Debian package tmux)";
  TempDir d;
  write_mon_log(d / "drive.log", 3.0);
  // The stream stays open (blank lines, which readers skip) until the monitor is gone.
  std::ofstream(d / "stream.sh") << "(cat " << (d / "drive.log") << "; while echo; do sleep 0.2; done) | "
                                 << bin("sail-can") << " monitor --dbc " << kMonDbc << "\n";
  MonTmux tmux(d);
  ASSERT_EQ(run(tmux.cmd("new-session -d -s mon -x 120 -y 40 'sh " + (d / "stream.sh") + "'")).status, 0);
  const std::string screen =
      tmux.wait_for([](const std::string& s) { return !mon_line(s, "  ACC_TYPE ").empty(); }, 10);
  EXPECT_EQ(mon_line(screen, "sail-can monitor: "), "sail-can monitor: stdin; q quits") << screen;
  EXPECT_EQ(mon_line(screen, "186 frames"), "186 frames, 2 messages, 1 unknown id, 0 error frames") << screen;
  EXPECT_EQ(mon_line(screen, "  SPEED "), "  SPEED                      14.06 km/h") << screen;
  EXPECT_EQ(mon_line(screen, "  ACC_TYPE "), "  ACC_TYPE                   ok (1)") << screen;
  // The rates read 50.0 for the first two seconds of the screen, then "-": the frames all
  // came at once and the stream went quiet.
  EXPECT_EQ(mon_line(screen, "SPEED ").substr(0, 48), std::string(kMonSpeed).substr(0, 48)) << screen;
  ASSERT_EQ(run(tmux.cmd("send-keys -t mon q")).status, 0);
  EXPECT_TRUE(tmux.wait_exit(5)) << "sail-can monitor still runs after q:\n" << tmux.capture();
}

TEST(SailCanMonitor, LiveInASmallTmuxPaneClipsTheTableAndCtrlCQuits) {
  if (!fs::exists(kMonTmux)) GTEST_SKIP() << "tmux is absent (" << kMonTmux << ", Debian package tmux)";
  TempDir d;
  write_mon_log(d / "paced.log", 60.0);
  // The shell ignores SIGINT (the monitor installs its own handler), so it lives to print
  // the monitor's exit status.
  std::ofstream(d / "paced.sh") << "trap '' INT\n"
                                << bin("sail-can") << " monitor --realtime --dbc " << kMonDbc << " "
                                << (d / "paced.log") << "\necho \"monitor exit status $?\"\nsleep 30\n";
  MonTmux tmux(d);
  ASSERT_EQ(run(tmux.cmd("new-session -d -s mon -x 60 -y 12 'sh " + (d / "paced.sh") + "'")).status, 0);
  // 60 columns, 12 rows: the status line, 10 of the table's 17 lines, then what is left out.
  const std::string screen = tmux.wait_for(
      [](const std::string& s) { return !mon_line(s, "... 7 more lines").empty(); }, 10);
  EXPECT_EQ(mon_line(screen, "... "), "... 7 more lines: a taller terminal shows them") << screen;
  EXPECT_EQ(mon_line(screen, "MESSAGE "), "MESSAGE                      ID           FRAMES   RATE Hz") << screen;  // 60 columns
  EXPECT_EQ(mon_line(screen, "  ACCEL_CMD "), "  ACCEL_CMD                  -0.500 m/s^2") << screen;
  EXPECT_EQ(mon_line(screen, "SPEED "), "") << "SPEED's lines are below the pane's last row:\n" << screen;
  ASSERT_EQ(run(tmux.cmd("send-keys -t mon C-c")).status, 0);
  const std::string after =
      tmux.wait_for([](const std::string& s) { return !mon_line(s, "monitor exit status").empty(); }, 5);
  EXPECT_EQ(mon_line(after, "monitor exit status"), "monitor exit status 0") << "still running after Ctrl-C?\n" << after;
  EXPECT_EQ(after.find("MESSAGE "), std::string::npos) << after;
}

TEST(SailCanMonitor, LiveInTmuxAStrictModeErrorEndsTheScreenAndIsReported) {
  if (!fs::exists(kMonTmux)) GTEST_SKIP() << "tmux is absent (" << kMonTmux << ", Debian package tmux)";
  TempDir d;
  std::ofstream(d / "bad.sh") << "printf '(1.0) vcan0 343#FE0C000000000000\\ngarbage\\n' | " << bin("sail-can")
                              << " monitor --strict --dbc " << kMonDbc << "\necho \"monitor exit status $?\"\nsleep 30\n";
  MonTmux tmux(d);
  ASSERT_EQ(run(tmux.cmd("new-session -d -s mon -x 120 -y 40 'sh " + (d / "bad.sh") + "'")).status, 0);
  const std::string after =
      tmux.wait_for([](const std::string& s) { return !mon_line(s, "monitor exit status").empty(); }, 10);
  EXPECT_EQ(mon_line(after, "sail-can: "),
            "sail-can: -:2: expected '(seconds.micros) iface ID#DATA', the line must start with '(' and the timestamp, "
            "got 'g'")
      << after;
  EXPECT_EQ(mon_line(after, "monitor exit status"), "monitor exit status 1") << after;
  EXPECT_EQ(tmux.pane("#{alternate_on}"), "0\n");
}

TEST(SailCanPlot, OneSvgChartPerUnitWithTheLegendAndNoUrl) {
  TempDir d;
  write_mon_log(d / "drive.log", 3.0);
  RunResult r = run(bin("sail-can") + " plot --dbc " + kMonDbc + " " + (d / "drive.log") +
                    " 'SPEED.*' '*WHEEL*' ACC_CONTROL.ACCEL_CMD -o " + (d / "p.html"));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string html = slurp(d / "p.html");
  // Units: "" (ENCODER, CHECKSUM), km/h (SPEED and the four wheel speeds), m/s^2.
  EXPECT_EQ(mon_count(html, "<svg "), 3u);
  EXPECT_EQ(mon_count(html, "<h2>"), 3u);
  for (const char* legend : {">SPEED.ENCODER</text>", ">SPEED.SPEED</text>", ">SPEED.CHECKSUM</text>",
                             ">ACC_CONTROL.ACCEL_CMD</text>", ">WHEEL_SPEEDS.WHEEL_SPEED_FR (no samples)</text>",
                             ">WHEEL_SPEEDS.WHEEL_SPEED_RL (no samples)</text>"})
    EXPECT_EQ(mon_count(html, legend), 1u) << legend;
  std::string no_xmlns = html;
  for (auto p = no_xmlns.find("xmlns=\"http://www.w3.org/2000/svg\""); p != std::string::npos;
       p = no_xmlns.find("xmlns=\"http://www.w3.org/2000/svg\""))
    no_xmlns.erase(p, 34);
  EXPECT_EQ(no_xmlns.find("http"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  // The WHEEL_SPEEDS signals the log lacks are named on stderr.
  EXPECT_NE(r.err.find("sail-can: WHEEL_SPEEDS.WHEEL_SPEED_FR: no sample in " + (d / "drive.log") + "\n"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("sail-can: wrote " + (d / "p.html") +
                       ": 3 chart(s), one per unit; 186 frames over 2.98 s; 8 signals\n"),
            std::string::npos)
      << r.err;

  // -o - writes the same page to stdout; no SIGNAL plots what the log carries.
  RunResult out = run(bin("sail-can") + " plot --dbc " + kMonDbc + " " + (d / "drive.log") +
                      " 'SPEED.*' '*WHEEL*' ACC_CONTROL.ACCEL_CMD -o -");
  ASSERT_EQ(out.status, 0) << out.err;
  EXPECT_EQ(out.out, html);
  RunResult all = run(bin("sail-can") + " plot --dbc " + kMonDbc + " " + (d / "drive.log") + " -o -");
  ASSERT_EQ(all.status, 0) << all.err;
  EXPECT_NE(all.out.find("<p>186 frames over 2.98 s; 12 signals</p>"), std::string::npos);  // SPEED 3 + ACC_CONTROL 9
  EXPECT_EQ(all.out.find("WHEEL"), std::string::npos);
}

TEST(SailCanPlot, APatternMatchingNothingIsAUsageErrorNamingIt) {
  RunResult r = run(bin("sail-can") + " plot --dbc " + kMonDbc + " " + kMonSample + " 'SPEED.*' 'NOPE*'");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-can: signal pattern 'NOPE*' matches no signal name in " + kMonDbc + "\n");
  RunResult q = run(bin("sail-can") + " plot --dbc " + kMonDbc + " " + kMonSample + " 'SPEED.NOPE'");
  EXPECT_EQ(q.status, 2);
  EXPECT_EQ(q.err, "sail-can: signal pattern 'SPEED.NOPE' matches no MESSAGE.SIGNAL in " + kMonDbc + "\n");
}

TEST(SailCanPlot, ChromiumRendersThePage) {
  const char* chromium = "/usr/bin/chromium";
  if (!fs::exists(chromium)) GTEST_SKIP() << "Chromium is absent (" << chromium << ", Debian package chromium)";
  TempDir d;
  write_mon_log(d / "drive.log", 3.0);
  ASSERT_EQ(run(bin("sail-can") + " plot --dbc " + kMonDbc + " " + (d / "drive.log") + " 'SPEED.*' -o " +
                (d / "p.html"))
                .status,
            0);
  fs::create_directory(d / "profile");
  const std::string flags = std::string(chromium) +
                            " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                            "--disable-background-networking --disable-component-update --disable-sync "
                            "--user-data-dir=" + (d / "profile") + " --window-size=1200,900 ";
  RunResult shot = run(flags + "--screenshot=" + (d / "p.png") + " file://" + (d / "p.html"));
  ASSERT_EQ(shot.status, 0) << shot.err;
  const std::string png = slurp(d / "p.png");
  ASSERT_GT(png.size(), 1000u) << shot.err;
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  RunResult dom = run(flags + "--dump-dom file://" + (d / "p.html"));
  ASSERT_EQ(dom.status, 0) << dom.err;
  EXPECT_EQ(mon_count(dom.out, "<svg "), 2u) << dom.out.substr(0, 2000);
  EXPECT_NE(dom.out.find("SPEED.SPEED"), std::string::npos);
}
