#include <arpa/inet.h>
#include <fcntl.h>
#include <gps.h>
#include <netdb.h>
#include <netinet/in.h>
#include <pthread.h>
#include <signal.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "sail/firmware/shell.hpp"

namespace sail::firmware {

namespace {

constexpr std::size_t kMaxLine = 164;  // twice NMEA's 82: anything longer is garbage
constexpr std::int64_t kReconnectNs = 1000000000LL;  // tcp, gpsd: one connect attempt a second
constexpr int kGpsdDefaultPort = 2947;

speed_t baud_constant(int baud) {
  switch (baud) {
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    default: break;
  }
  throw std::invalid_argument("gps: baud " + std::to_string(baud) + " not supported (4800, 9600, 19200, 38400, 57600, 115200)");
}

std::string accepted() {
  return "expected serial:/dev/ttyX[?baud=N], a tty or pty path (/dev/..., pty:PATH), tcp://HOST:PORT, "
         "gpsd://HOST[:PORT], file:PATH or none";
}

// gpsd://HOST[:PORT]: HOST a name or an IPv4 address (empty or localhost: 127.0.0.1),
// PORT 1-65535 (default 2947).
void parse_gpsd(const std::string& uri, std::string& host, int& port) {
  const std::string rest = uri.substr(7);
  const auto colon = rest.rfind(':');
  host = rest.substr(0, colon);
  port = kGpsdDefaultPort;
  if (colon != std::string::npos) {
    const std::string digits = rest.substr(colon + 1);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
      throw std::invalid_argument("gps: " + uri + ": the port must be a number (1-65535)");
    port = digits.size() > 5 ? 65536 : std::stoi(digits);
    if (port < 1 || port > 65535) throw std::invalid_argument("gps: " + uri + ": port out of range (1-65535)");
  }
  if (host.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-") != std::string::npos)
    throw std::invalid_argument("gps: " + uri + ": HOST must be a host name or an IPv4 address");
  if (host.empty() || host == "localhost") host = "127.0.0.1";
}

// gps_stream() with SIGPIPE held back: libgps writes the WATCH command with write(2), and a
// gpsd that has just gone away must be a failed connect, not the end of the program.
int stream_without_sigpipe(gps_data_t* data) {
  sigset_t pipe, old, pending;
  sigemptyset(&pipe);
  sigaddset(&pipe, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe, &old);
  sigpending(&pending);
  const bool was_pending = sigismember(&pending, SIGPIPE) == 1;
  const int rc = gps_stream(data, WATCH_ENABLE | WATCH_NMEA, nullptr);
  if (rc != 0 && !was_pending) {
    const timespec zero{};
    sigtimedwait(&pipe, nullptr, &zero);  // ours, if the write raised one
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return rc;
}

}  // namespace

struct GpsReader::Gpsd {
  gps_data_t data{};
  bool open = false;
};

GpsReader::GpsReader(const std::string& uri, int default_baud) : baud_(default_baud) {
  if (uri.empty() || uri == "none") {
    kind_ = Kind::none;
    return;
  }
  std::string rest;
  if (uri.rfind("serial:", 0) == 0) {
    kind_ = Kind::tty;
    rest = uri.substr(7);
    const auto q = rest.find('?');
    if (q != std::string::npos) {
      const std::string query = rest.substr(q + 1);
      rest = rest.substr(0, q);
      if (query.rfind("baud=", 0) != 0) throw std::invalid_argument("gps: " + uri + ": unknown option " + query + " (baud=N)");
      try {
        baud_ = std::stoi(query.substr(5));
      } catch (const std::exception&) {
        throw std::invalid_argument("gps: " + uri + ": baud must be a number");
      }
    }
    path_ = rest;
    baud_constant(baud_);
  } else if (uri.rfind("pty:", 0) == 0) {
    kind_ = Kind::tty;
    path_ = uri.substr(4);
    baud_ = 0;  // a pty has no line speed
  } else if (uri.rfind("/dev/", 0) == 0) {
    kind_ = Kind::tty;
    path_ = uri;
    baud_constant(baud_);
  } else if (uri.rfind("tcp://", 0) == 0) {
    kind_ = Kind::tcp;
    rest = uri.substr(6);
    const auto colon = rest.rfind(':');
    if (colon == std::string::npos) throw std::invalid_argument("gps: " + uri + ": " + accepted());
    host_ = rest.substr(0, colon);
    if (host_ == "localhost" || host_.empty()) host_ = "127.0.0.1";
    try {
      port_ = std::stoi(rest.substr(colon + 1));
    } catch (const std::exception&) {
      throw std::invalid_argument("gps: " + uri + ": the port must be a number");
    }
    if (port_ <= 0 || port_ > 65535) throw std::invalid_argument("gps: " + uri + ": port out of range");
  } else if (uri.rfind("gpsd://", 0) == 0) {
    kind_ = Kind::gpsd;
    parse_gpsd(uri, host_, port_);
    gpsd_ = std::make_unique<Gpsd>();
    return;  // poll() connects
  } else if (uri.rfind("file:", 0) == 0) {
    kind_ = Kind::file;
    path_ = uri.substr(5);
  } else {
    throw std::invalid_argument("gps: " + uri + ": " + accepted());
  }
  if (path_.empty() && kind_ != Kind::tcp) throw std::invalid_argument("gps: " + uri + ": missing path");
  if (kind_ != Kind::tcp) open_source();
}

GpsReader::~GpsReader() {
  if (kind_ == Kind::gpsd) close_gpsd();
  else if (fd_ >= 0) ::close(fd_);
}

void GpsReader::open_source() {
  if (kind_ == Kind::file) {
    fd_ = ::open(path_.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) throw std::runtime_error("gps: cannot open " + path_ + ": " + std::strerror(errno));
    return;
  }
  if (kind_ == Kind::tty) {
    fd_ = ::open(path_.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) throw std::runtime_error("gps: cannot open " + path_ + ": " + std::strerror(errno));
    termios t{};
    if (::tcgetattr(fd_, &t) == 0) {
      ::cfmakeraw(&t);
      t.c_cflag |= CLOCAL | CREAD;
      t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB);
      if (baud_ > 0) {
        ::cfsetispeed(&t, baud_constant(baud_));
        ::cfsetospeed(&t, baud_constant(baud_));
      }
      t.c_cc[VMIN] = 0;
      t.c_cc[VTIME] = 0;
      if (::tcsetattr(fd_, TCSANOW, &t) != 0 && baud_ > 0)
        throw std::runtime_error("gps: cannot configure " + path_ + ": " + std::strerror(errno));
    }
    return;
  }
}

void GpsReader::poll(std::int64_t now_ns, std::vector<std::string>& out) {
  if (kind_ == Kind::none) return;
  if (kind_ == Kind::gpsd) {
    poll_gpsd(now_ns, out);
    return;
  }
  if (kind_ == Kind::tcp && fd_ < 0) {
    if (now_ns < next_connect_ns_) return;
    next_connect_ns_ = now_ns + kReconnectNs;
    const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port_));
    if (s < 0 || ::inet_pton(AF_INET, host_.c_str(), &a.sin_addr) != 1) {
      if (s >= 0) ::close(s);
      ++stats_.read_errors;
      return;
    }
    // A blocking connect on loopback or the LAN is quick; a refused one returns at once.
    if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      ::close(s);
      ++stats_.reconnects;
      return;
    }
    ::fcntl(s, F_SETFL, ::fcntl(s, F_GETFL) | O_NONBLOCK);
    fd_ = s;
    buf_.clear();
    skipping_ = false;
  }
  if (fd_ < 0) return;
  char chunk[4096];
  for (;;) {
    const ssize_t n = ::read(fd_, chunk, sizeof chunk);
    if (n > 0) {
      stats_.bytes += static_cast<std::uint64_t>(n);
      buf_.append(chunk, static_cast<std::size_t>(n));
      split(out);
      continue;
    }
    if (n == 0) {
      if (kind_ == Kind::tcp) {
        ::close(fd_);
        fd_ = -1;
        ++stats_.reconnects;
      }
      // file: at its end; tty: nothing now (VMIN 0).
      return;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return;
    ++stats_.read_errors;
    if (kind_ == Kind::tcp) {
      ::close(fd_);
      fd_ = -1;
    }
    return;
  }
}

void GpsReader::split(std::vector<std::string>& out) {
  std::size_t start = 0;
  for (;;) {
    const std::size_t lf = buf_.find('\n', start);
    if (lf == std::string::npos) break;
    if (skipping_) {
      skipping_ = false;
    } else {
      std::size_t end = lf;
      if (end > start && buf_[end - 1] == '\r') --end;
      if (end - start > kMaxLine) {
        ++stats_.overlong_lines;
      } else if (end > start) {
        out.emplace_back(buf_, start, end - start);
        ++stats_.lines;
      }
    }
    start = lf + 1;
  }
  buf_.erase(0, start);
  if (buf_.size() > kMaxLine) {
    // No LF in sight: drop up to the next one.
    ++stats_.overlong_lines;
    buf_.clear();
    skipping_ = true;
  }
}

bool GpsReader::connect_gpsd() {
  Gpsd& g = *gpsd_;
  std::memset(&g.data, 0, sizeof g.data);
  // Resolves HOST and connects, blocking (quick on loopback and the LAN; refused at once
  // when no gpsd listens).
  if (gps_open(host_.c_str(), std::to_string(port_).c_str(), &g.data) != 0) return false;
  g.open = true;
  if (stream_without_sigpipe(&g.data) != 0) {
    close_gpsd();
    return false;
  }
  // gps_read() calls recv() whenever its buffer holds no whole line, also after
  // gps_waiting() said yes for a partial one: non-blocking, that recv() cannot stall the loop.
  const int fd = g.data.gps_fd;
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);
  fd_ = fd;
  return true;
}

void GpsReader::close_gpsd() {
  if (gpsd_ && gpsd_->open) gps_close(&gpsd_->data);
  if (gpsd_) gpsd_->open = false;
  fd_ = -1;
}

void GpsReader::poll_gpsd(std::int64_t now_ns, std::vector<std::string>& out) {
  if (fd_ < 0) {
    if (now_ns < next_connect_ns_) return;
    next_connect_ns_ = now_ns + kReconnectNs;
    if (!connect_gpsd()) {
      ++stats_.reconnects;
      return;
    }
  }
  // gpsd's lines, one per gps_read(): its JSON (VERSION on connect, DEVICES and WATCH
  // answering the WATCH, ...) and, with WATCH_NMEA, the receiver's sentences with CR LF.
  char line[512];  // a longer line is overlong anyway (or JSON, skipped either way)
  while (gps_waiting(&gpsd_->data, 0)) {
    line[0] = '\0';
    const int n = gps_read(&gpsd_->data, line, static_cast<int>(sizeof line));
    if (n == 0) return;  // no whole line yet
    if (n < 0 && line[0] == '\0') {
      // gpsd went away (or sent a line longer than libgps' buffer): reconnect, at most
      // once a second.
      close_gpsd();
      ++stats_.reconnects;
      return;
    }
    // (n < 0 with a line: libgps could not unpack it; the line itself is what counts.)
    std::size_t len = ::strnlen(line, sizeof line);
    const bool truncated = len == sizeof line - 1;
    stats_.bytes += n > 0 ? static_cast<std::uint64_t>(n) : len + 1;
    if (!truncated && len > 0 && line[len - 1] == '\r') --len;
    if (len == 0) continue;
    if (line[0] == '{') {
      ++stats_.json_lines;
    } else if (truncated || len > kMaxLine) {
      ++stats_.overlong_lines;
    } else if (line[0] != '$' && line[0] != '!') {
      ++stats_.other_lines;
    } else {
      out.emplace_back(line, len);
      ++stats_.lines;
    }
  }
}

}  // namespace sail::firmware
