// sail-can monitor: the live table of every message's latest signal values, rate and age
// (sail/can/monitor.hpp is the table; this file is its shell: the source, the terminal, the
// keys). On a terminal it redraws at most ten times a second on the alternate screen until
// q or Ctrl-C; otherwise (or with --once) it prints the table once at the end of input.
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/monitor.hpp"
#include "sail/cli/signals.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

namespace {

using SteadyClock = std::chrono::steady_clock;

bool monitor_is_bus(const std::string& source) {
  if (source == "-" || std::filesystem::exists(source)) return false;
  for (const char* prefix : {"socketcan:", "udp://", "sim:"})
    if (source.rfind(prefix, 0) == 0) return true;
  return false;
}

// Where the frames come from: a bus (never ends), or a log read as fast as it goes or
// paced by its time stamps.
class MonitorSource {
 public:
  // `live`: the table is on a terminal. Stdin is then opened by the first next(), on the
  // reading thread, as opening waits for the first line (a quiet bus's candump may send
  // none for a while) and the screen should not.
  MonitorSource(const MonitorArgs& a, bool live, std::atomic<bool>& quit) : a_(a), live_(live), quit_(quit) {
    if (monitor_is_bus(a.source)) bus_ = open_bus(a.source);
    else if (!(live && a.source == "-")) open_log();
  }
  bool is_bus() const { return bus_ != nullptr; }
  Bus& bus() { return *bus_; }

  // The next frame; nullopt when none came within 100 ms (bus), or when it ended or was
  // asked to stop (ended() says which).
  std::optional<Frame> next() {
    if (bus_) return bus_->receive(bus_->clock().now_ns() + 100'000'000);
    if (!reader_) open_log();
    auto f = reader_->next();
    if (!f) {
      ended_ = true;
      return f;
    }
    if (a_.realtime) {
      // Absolute deadlines from the first frame, in slices so q and Ctrl-C stay quick.
      if (!paced_) paced_ = true, t0_ns_ = f->t_ns, wall0_ = SteadyClock::now();
      const auto due = wall0_ + std::chrono::nanoseconds(f->t_ns - t0_ns_);
      while (SteadyClock::now() < due) {
        if (stopping()) return std::nullopt;
        std::this_thread::sleep_for(std::min<SteadyClock::duration>(due - SteadyClock::now(), std::chrono::milliseconds(50)));
      }
    }
    return f;
  }
  bool ended() const { return ended_; }
  bool stopping() const { return quit_.load() || sail::cli::stop_requested().load(); }
  const LogReader* reader() const { return reader_.get(); }
  std::string bad_lines() {
    std::lock_guard lock(bad_mutex_);
    if (!bad_lines_) return {};
    return std::to_string(bad_lines_) + " bad line(s) skipped, the last: " + last_bad_;
  }

 private:
  void open_log() {
    LogReadOptions o = read_options(a_.strict, a_.input_format);
    if (live_) {
      // On the table's screen a line printed to stderr would scroll it: the status line
      // counts them and names the last instead.
      o.on_error = [this](const LogError& e) {
        std::lock_guard lock(bad_mutex_);
        ++bad_lines_;
        last_bad_ = error_position(e) + ": " + e.message;
      };
    }
    reader_ = open_log_reader(a_.source, o);
  }

  const MonitorArgs& a_;
  bool live_;
  std::atomic<bool>& quit_;
  std::unique_ptr<Bus> bus_;
  std::unique_ptr<LogReader> reader_;
  bool ended_ = false, paced_ = false;
  std::int64_t t0_ns_ = 0;
  SteadyClock::time_point wall0_;
  std::mutex bad_mutex_;
  std::uint64_t bad_lines_ = 0;
  std::string last_bad_;
};

// The terminal while the table is shown: the alternate screen, no cursor, keys read one at
// a time without echo from /dev/tty (stdin may be the candump stream). Restored however
// the monitor ends.
class MonitorTerminal {
 public:
  MonitorTerminal() {
    keys_ = ::open("/dev/tty", O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (keys_ >= 0 && tcgetattr(keys_, &saved_) == 0) {
      termios raw = saved_;
      raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);  // ISIG stays: Ctrl-C is SIGINT
      raw.c_cc[VMIN] = 0;
      raw.c_cc[VTIME] = 0;
      restore_ = tcsetattr(keys_, TCSANOW, &raw) == 0;
    }
    write("\x1b[?1049h\x1b[?25l\x1b[H\x1b[2J");
  }
  ~MonitorTerminal() { restore(); }
  MonitorTerminal(const MonitorTerminal&) = delete;
  MonitorTerminal& operator=(const MonitorTerminal&) = delete;

  void restore() {
    if (done_) return;
    done_ = true;
    write("\x1b[?25h\x1b[?1049l");
    if (restore_) tcsetattr(keys_, TCSANOW, &saved_);
    if (keys_ >= 0) ::close(keys_);
  }
  // Waits up to `ms` for a key; true when it was q.
  bool quit_key(int ms) {
    if (keys_ < 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(ms));
      return false;
    }
    pollfd p{keys_, POLLIN, 0};
    if (::poll(&p, 1, ms) <= 0) return false;
    char buf[64];
    ssize_t n = ::read(keys_, buf, sizeof buf);
    for (ssize_t i = 0; i < n; ++i)
      if (buf[i] == 'q' || buf[i] == 'Q') return true;
    return false;
  }
  static void size(std::size_t& cols, std::size_t& rows) {
    winsize w{};
    cols = 80, rows = 24;
    if (ioctl(STDOUT_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col > 0 && w.ws_row > 0) cols = w.ws_col, rows = w.ws_row;
  }
  static void write(const std::string& s) {
    std::fwrite(s.data(), 1, s.size(), stdout);
    std::fflush(stdout);
  }

 private:
  int keys_ = -1;
  termios saved_{};
  bool restore_ = false, done_ = false;
};

// The screen: the status line, then as many of the table's lines as the terminal holds.
std::string monitor_screen(const std::string& status, const std::vector<std::string>& lines, std::size_t cols,
                           std::size_t rows) {
  std::vector<std::string> shown{status.substr(0, cols)};
  const std::size_t room = rows > 1 ? rows - 1 : 1;
  if (lines.size() <= room) {
    shown.insert(shown.end(), lines.begin(), lines.end());
  } else {
    shown.insert(shown.end(), lines.begin(), lines.begin() + static_cast<std::ptrdiff_t>(room - 1));
    std::string more = "... " + std::to_string(lines.size() - (room - 1)) + " more lines: a taller terminal shows them";
    shown.push_back(more.substr(0, cols));
  }
  std::string s = "\x1b[H";
  for (std::size_t i = 0; i < shown.size(); ++i) {
    s += shown[i];
    s += "\x1b[K";
    if (i + 1 < shown.size()) s += "\r\n";
  }
  return s + "\x1b[J";
}

double monitor_seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

int monitor_once(MonitorSource& source, MonitorTable& table, const MonitorArgs& a) {
  std::int64_t t0 = 0;
  bool first = true;
  double last = 0;
  while (!source.stopping()) {
    auto f = source.next();
    if (!f) {
      if (source.ended()) break;
      continue;
    }
    if (first) t0 = f->t_ns, first = false;
    last = monitor_seconds(f->t_ns - t0);
    table.update(*f, last);
  }
  // A log's table stands at its last frame; a bus's at the moment it was stopped.
  const double now = source.is_bus() && !first ? monitor_seconds(source.bus().clock().now_ns() - t0) : last;
  std::string out;
  for (const auto& l : table.render(now)) out.append(l).append(1, '\n');
  std::fwrite(out.data(), 1, out.size(), stdout);
  if (source.reader()) report_read_stats(*source.reader(), a.source);
  return 0;
}

int monitor_live(MonitorSource& source, MonitorTable& table, const MonitorArgs& a, std::atomic<bool>& quit) {
  // The source is read on a thread of its own (a log on stdin blocks in read), into a
  // bounded queue the screen's loop drains.
  std::mutex m;
  std::condition_variable room;
  std::deque<Frame> queue;
  std::atomic<bool> ended{false}, finished{false};
  constexpr std::size_t kMaxQueued = 1 << 16;
  std::exception_ptr failure;  // what stopped the reading thread (a strict-mode error...)
  std::atomic<bool> failed{false};
  std::thread producer([&] {
    try {
      while (!source.stopping()) {
        auto f = source.next();
        if (!f) {
          if (!source.ended()) continue;  // a quiet bus
          ended = true;
          break;
        }
        std::unique_lock lock(m);
        room.wait(lock, [&] { return queue.size() < kMaxQueued || source.stopping(); });
        queue.push_back(*f);
      }
    } catch (...) {
      failure = std::current_exception();
      failed = true;
    }
    finished = true;
  });

  const std::string name = a.source == "-" ? "stdin" : a.source;
  int rc = 0;
  {
    MonitorTerminal term;
    std::int64_t t0 = 0;
    bool first = true;
    double last = 0;
    auto last_wall = SteadyClock::now(), last_draw = SteadyClock::time_point{};
    std::vector<Frame> batch;
    while (!sail::cli::stop_requested() && !failed) {
      if (term.quit_key(10)) break;
      {
        std::lock_guard lock(m);
        batch.assign(queue.begin(), queue.end());
        queue.clear();
      }
      room.notify_all();
      for (const Frame& f : batch) {
        if (first) t0 = f.t_ns, first = false;
        last = monitor_seconds(f.t_ns - t0);
        table.update(f, last);
      }
      const auto wall = SteadyClock::now();
      if (!batch.empty()) last_wall = wall;
      if (wall - last_draw < std::chrono::milliseconds(100)) continue;
      last_draw = wall;
      // Now: a bus's clock; for a log, its newest frame's time plus the wall time since it
      // arrived (so ages grow while the input is quiet or over).
      double now = 0;
      if (!first)
        now = source.is_bus() ? monitor_seconds(source.bus().clock().now_ns() - t0)
                              : last + std::chrono::duration<double>(wall - last_wall).count();
      std::size_t cols = 80, rows = 24;
      MonitorTerminal::size(cols, rows);
      std::string status = "sail-can monitor: " + name + (ended ? " (end of input)" : "") + "; q quits";
      if (std::string bad = source.bad_lines(); !bad.empty()) status += "; " + bad;
      MonitorTerminal::write(monitor_screen(status, table.render(now, cols), cols, rows));
    }
    quit = true;
    room.notify_all();
    term.restore();
  }
  // A log on stdin or a FIFO may hold the reader in a read nothing will end: give it a
  // moment, then leave without waiting (the terminal is already restored).
  for (int i = 0; i < 50 && !finished; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!finished) {
    std::fflush(stdout);
    std::fflush(stderr);
    std::_Exit(rc);
  }
  producer.join();
  if (failure) std::rethrow_exception(failure);
  if (source.reader()) report_read_stats(*source.reader(), a.source);
  return rc;
}

}  // namespace

int run_monitor(const MonitorArgs& a) {
  if (!(a.window > 0) || a.window > 3600) throw UsageError("--window must be above 0 and at most 3600 s");
  if (a.realtime && monitor_is_bus(a.source))
    throw UsageError("--realtime paces a log by its time stamps; " + a.source + " is a bus, live already");
  if (a.source == "-" && isatty(STDIN_FILENO))
    throw UsageError("monitor reads stdin, which is a terminal: give a bus URI (socketcan:can0) or a log, or pipe "
                     "one in (candump -L can0 | sail-can monitor --dbc FILE)");
  Codec codec(load_dbcs(a.dbcs, a.strict));
  MonitorOptions mo;
  mo.rate_window_s = a.window;
  mo.choices = !a.no_choices;
  MonitorTable table(codec, mo);
  std::atomic<bool> quit{false};
  const bool live = !a.once && isatty(STDOUT_FILENO);
  MonitorSource source(a, live, quit);
  sail::cli::stop_on_signals();
  if (!live) return monitor_once(source, table, a);
  return monitor_live(source, table, a, quit);
}

}  // namespace sail::can_tool
