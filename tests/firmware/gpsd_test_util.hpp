// A real gpsd (/usr/sbin/gpsd, Debian's gpsd package) on a pty, as gpsfake runs it (gpsfake
// itself is in gpsd-clients, which brings GTK and matplotlib): the test writes the
// receiver's NMEA into the pty's master side, gpsd reads the slave side as its receiver
// (-b: read-only, it never configures the "receiver") and serves it on a loopback port.
// gpsd is started under coreutils' timeout, so a test that crashes leaves no gpsd behind
// for longer than kGpsdLifetimeS; its pid comes from its pidfile (-P), so a test can kill
// gpsd itself, as a crash would.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "test_support.hpp"

extern char** environ;

namespace sail::firmware::test {

inline constexpr const char* kGpsdPath = "/usr/sbin/gpsd";
inline constexpr int kGpsdLifetimeS = 300;

inline bool have_gpsd() { return ::access(kGpsdPath, X_OK) == 0; }

// A loopback TCP port nothing listens on now (bound to port 0, read back, closed).
inline int free_tcp_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (s < 0) throw std::runtime_error("free_tcp_port: socket");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(s);
    throw std::runtime_error("free_tcp_port: bind");
  }
  ::close(s);
  return ntohs(a.sin_port);
}

// The pty pair and the gpsd serving it. start() and kill() may alternate: each gpsd
// reads the same pty and listens on the same port.
class GpsdFeed {
 public:
  GpsdFeed() : port_(free_tcp_port()) {
    master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0)
      throw std::runtime_error("GpsdFeed: no pty");
    slave_path_ = ::ptsname(master_);
    // The test keeps the slave open too (and never reads it): a gpsd that dies does not
    // hang up the master, so the receiver keeps "sending" between two gpsds.
    slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (slave_ < 0) throw std::runtime_error("GpsdFeed: cannot open " + slave_path_);
    termios t{};
    ::tcgetattr(slave_, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(slave_, TCSANOW, &t);
  }
  ~GpsdFeed() {
    stop();
    ::close(slave_);
    ::close(master_);
  }
  GpsdFeed(const GpsdFeed&) = delete;
  GpsdFeed& operator=(const GpsdFeed&) = delete;

  int port() const { return port_; }
  std::string uri() const { return "gpsd://127.0.0.1:" + std::to_string(port_); }
  const std::string& device() const { return slave_path_; }
  bool running() const { return timeout_pid_ > 0; }

  // gpsd -N (foreground) -n (reads the receiver without clients) -b (read-only) -S PORT
  // -F control socket -P pidfile DEVICE, its stderr appended to log().
  void start() {
    if (running()) throw std::logic_error("GpsdFeed: gpsd is running");
    ::unlink((dir_ / "gpsd.pid").c_str());
    std::vector<std::string> args = {"timeout", "-s", "KILL", std::to_string(kGpsdLifetimeS), kGpsdPath,
                                     "-N", "-n", "-b", "-S", std::to_string(port_), "-F", dir_ / "gpsd.sock",
                                     "-P", dir_ / "gpsd.pid", slave_path_};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, (dir_ / "gpsd.stderr").c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = 0;
    const int rc = ::posix_spawnp(&pid, "timeout", &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw std::runtime_error("GpsdFeed: cannot start gpsd");
    timeout_pid_ = pid;
  }

  // SIGKILL to gpsd itself: it dies without a word to its clients, as in a crash.
  void kill() {
    if (!running()) return;
    pid_t pid = gpsd_pid();
    for (int i = 0; i < 500 && pid <= 0; ++i) {  // gpsd writes it first thing
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      pid = gpsd_pid();
    }
    if (pid <= 0) {
      stop();
      return;
    }
    ::kill(pid, SIGKILL);
    reap();
  }

  // SIGTERM through timeout (which passes it on), SIGKILL to both if gpsd is not gone in 5 s.
  void stop() {
    if (!running()) return;
    ::kill(timeout_pid_, SIGTERM);
    for (int i = 0; i < 500; ++i) {
      int status = 0;
      if (::waitpid(timeout_pid_, &status, WNOHANG) == timeout_pid_) {
        timeout_pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (const pid_t pid = gpsd_pid(); pid > 0) ::kill(pid, SIGKILL);
    ::kill(timeout_pid_, SIGKILL);
    reap();
  }

  // What the receiver sends: bytes into the master side. False when the pty does not take
  // them all now (nobody has read it for a while).
  bool write(const std::string& bytes) {
    return ::write(master_, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size());
  }

  // gpsd's stderr so far (every gpsd of this feed).
  std::string log() const { return sail::test::slurp(dir_ / "gpsd.stderr"); }

 private:
  // gpsd's pid from its pidfile, or -1 when it has not written it (yet).
  pid_t gpsd_pid() const {
    std::ifstream in(dir_ / "gpsd.pid");
    long pid = -1;
    if (!(in >> pid)) return -1;
    return static_cast<pid_t>(pid);
  }
  void reap() {
    int status = 0;
    ::waitpid(timeout_pid_, &status, 0);
    timeout_pid_ = -1;
  }

  sail::test::TempDir dir_;
  int port_;
  int master_ = -1, slave_ = -1;
  std::string slave_path_;
  pid_t timeout_pid_ = -1;
};

}  // namespace sail::firmware::test
