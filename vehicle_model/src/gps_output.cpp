#include "sail/vehicle_model/gps_output.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pty.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>
#include <utility>
#include <vector>

namespace sail::vehicle_model {

namespace {

std::string errno_text(int e) { return std::strerror(e); }

[[noreturn]] void bad_uri(std::string_view uri, const std::string& what) {
  throw std::invalid_argument("GPS output \"" + std::string(uri) + "\": " + what);
}

[[noreturn]] void open_failed(const std::string& what, int e) {
  throw std::runtime_error("GPS output " + what + ": " + errno_text(e));
}

bool parse_uint(std::string_view s, unsigned long max, unsigned long& out) {
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size() && out <= max;
}

struct Baud {
  int value;
  speed_t code;
};
constexpr std::array<Baud, 6> kBauds{{{4800, B4800},
                                      {9600, B9600},
                                      {19200, B19200},
                                      {38400, B38400},
                                      {57600, B57600},
                                      {115200, B115200}}};

// One non-blocking descriptor. Data that cannot be written at once is dropped whole; the
// rest of a partial write is kept and goes out before anything new, so the reader never
// sees half a sentence.
class FdWriter {
 public:
  enum class Mode { plain, socket, poll_first };
  FdWriter(int fd, Mode mode) : fd_(fd), mode_(mode) {}

  // false when the descriptor is broken (EPIPE, ECONNRESET, EIO, ...).
  bool offer(std::string_view data, GpsOutputStats& st) {
    if (!pending_.empty()) {
      const Result r = write_some(pending_);
      st.bytes_written += r.written;
      pending_.erase(0, r.written);
      if (r.broken) return false;
      if (!pending_.empty()) {
        ++st.dropped_writes;
        st.dropped_bytes += data.size();
        return true;
      }
    }
    const Result r = write_some(data);
    st.bytes_written += r.written;
    if (r.broken) return false;
    if (r.written == 0) {
      ++st.dropped_writes;
      st.dropped_bytes += data.size();
    } else if (r.written < data.size()) {
      pending_.assign(data.substr(r.written));
    }
    return true;
  }
  int fd() const { return fd_; }
  std::size_t pending() const { return pending_.size(); }
  std::size_t discard_pending() {
    const std::size_t n = pending_.size();
    pending_.clear();
    return n;
  }

 private:
  struct Result {
    std::size_t written = 0;
    bool broken = false;
  };
  Result write_some(std::string_view data) {
    Result r;
    while (r.written < data.size()) {
      if (mode_ == Mode::poll_first) {
        pollfd p{fd_, POLLOUT, 0};
        if (::poll(&p, 1, 0) <= 0 || !(p.revents & POLLOUT)) {
          if (p.revents & (POLLERR | POLLHUP)) r.broken = true;
          return r;
        }
      }
      const ssize_t n = mode_ == Mode::socket
                            ? ::send(fd_, data.data() + r.written, data.size() - r.written, MSG_NOSIGNAL | MSG_DONTWAIT)
                            : ::write(fd_, data.data() + r.written, data.size() - r.written);
      if (n > 0) {
        r.written += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) r.broken = true;
      return r;
    }
    return r;
  }

  int fd_;
  Mode mode_;
  std::string pending_;
};

void set_nonblocking_cloexec(int fd) {
  const int fl = ::fcntl(fd, F_GETFL);
  if (fl >= 0) ::fcntl(fd, F_SETFL, fl | O_NONBLOCK);
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);
}

// ---------------------------------------------------------------------------------------

class SingleFdOutput : public GpsOutput {
 public:
  SingleFdOutput(int fd, FdWriter::Mode mode, bool owned, std::string uri, std::string reader)
      : writer_(fd, mode), owned_(owned), uri_(std::move(uri)), reader_(std::move(reader)) {
    stats_.clients = 1;
  }
  ~SingleFdOutput() override {
    if (owned_) ::close(writer_.fd());
  }
  void write(std::string_view sentences) override {
    ++stats_.writes;
    if (broken_) {
      ++stats_.dropped_writes;
      stats_.dropped_bytes += sentences.size();
      return;
    }
    if (!writer_.offer(sentences, stats_)) {
      // The device went away (unplugged adapter, closed pipe): keep running, count drops.
      broken_ = true;
      stats_.clients = 0;
      ++stats_.dropped_writes;
      stats_.dropped_bytes += sentences.size();
    }
  }
  std::string uri() const override { return uri_; }
  std::string reader_path() const override { return reader_; }
  GpsOutputStats stats() const override {
    GpsOutputStats s = stats_;
    s.pending_bytes = writer_.pending();
    return s;
  }

 protected:
  FdWriter writer_;
  bool owned_;
  bool broken_ = false;
  std::string uri_;
  std::string reader_;
  GpsOutputStats stats_;
};

// The master side of a pty. The slave is not held open here: the master then reports
// POLLHUP while no reader has the slave open, and the sentences of that time are dropped
// instead of piling up in the pty for a reader that opens it minutes later. (The slave
// keeps its raw settings between openers.)
class PtyOutput final : public SingleFdOutput {
 public:
  PtyOutput(int master, std::string slave_path, std::string link)
      : SingleFdOutput(master, FdWriter::Mode::plain, true, "pty:" + slave_path,
                       link.empty() ? slave_path : link),
        slave_path_(std::move(slave_path)),
        link_(std::move(link)) {
    stats_.clients = 0;
  }
  ~PtyOutput() override {
    if (!link_.empty()) {
      std::array<char, 4096> buf{};
      const ssize_t n = ::readlink(link_.c_str(), buf.data(), buf.size() - 1);
      if (n > 0 && std::string_view(buf.data(), static_cast<std::size_t>(n)) == slave_path_) ::unlink(link_.c_str());
    }
  }
  void write(std::string_view sentences) override {
    ++stats_.writes;
    pollfd p{writer_.fd(), POLLOUT, 0};
    ::poll(&p, 1, 0);
    if (p.revents & (POLLHUP | POLLERR)) {  // nobody has the slave open
      stats_.clients = 0;
      stats_.dropped_bytes += writer_.discard_pending();
      ++stats_.dropped_writes;
      stats_.dropped_bytes += sentences.size();
      return;
    }
    stats_.clients = 1;
    if (!writer_.offer(sentences, stats_)) {  // EIO while a reader closes: a drop, not the end
      ++stats_.dropped_writes;
      stats_.dropped_bytes += sentences.size() + writer_.discard_pending();
    }
  }

 private:
  std::string slave_path_;
  std::string link_;
};

std::unique_ptr<GpsOutput> open_pty(const std::string& link) {
  int master = -1, slave = -1;
  std::array<char, 256> name{};
  if (::openpty(&master, &slave, name.data(), nullptr, nullptr) != 0) open_failed("pty: openpty", errno);
  termios tio{};
  if (::tcgetattr(slave, &tio) == 0) {
    ::cfmakeraw(&tio);  // no echo, no CR/LF translation: the reader gets the bytes as sent
    ::tcsetattr(slave, TCSANOW, &tio);
  }
  ::close(slave);
  set_nonblocking_cloexec(master);
  const std::string slave_path = name.data();
  if (!link.empty()) {
    struct stat st {};
    if (::lstat(link.c_str(), &st) == 0) {
      if (!S_ISLNK(st.st_mode)) {
        ::close(master);
        throw std::runtime_error("GPS output pty:" + link + ": exists and is not a symlink (not replaced)");
      }
      ::unlink(link.c_str());
    }
    if (::symlink(slave_path.c_str(), link.c_str()) != 0) {
      const int e = errno;
      ::close(master);
      open_failed("pty:" + link + ": symlink to " + slave_path, e);
    }
  }
  return std::make_unique<PtyOutput>(master, slave_path, link);
}

std::unique_ptr<GpsOutput> open_serial(const GpsOutputUri& u) {
  const std::string what = "serial:" + u.path;
  const int fd = ::open(u.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) open_failed(what + ": cannot open", errno);
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error("GPS output " + what + ": not a serial device (" + errno_text(e) + ")");
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  speed_t code = B115200;
  for (const Baud& b : kBauds)
    if (b.value == u.baud) code = b.code;
  ::cfsetispeed(&tio, code);
  ::cfsetospeed(&tio, code);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int e = errno;
    ::close(fd);
    open_failed(what + ": cannot configure " + std::to_string(u.baud) + " baud raw 8N1", e);
  }
  return std::make_unique<SingleFdOutput>(fd, FdWriter::Mode::plain, true,
                                          what + "?baud=" + std::to_string(u.baud), u.path);
}

std::unique_ptr<GpsOutput> open_file(const GpsOutputUri& u) {
  const int fd = ::open(u.path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_NONBLOCK | O_CLOEXEC, 0644);
  if (fd < 0) open_failed("file:" + u.path + ": cannot open for appending", errno);
  return std::make_unique<SingleFdOutput>(fd, FdWriter::Mode::plain, true, "file:" + u.path, u.path);
}

// ---------------------------------------------------------------------------------------

class TcpOutput final : public GpsOutput {
 public:
  TcpOutput(int listener, std::string host, std::uint16_t port)
      : listener_(listener), host_(std::move(host)), port_(port) {}
  ~TcpOutput() override {
    for (const FdWriter& c : clients_) ::close(c.fd());
    ::close(listener_);
  }
  void poll() override {
    for (;;) {
      const int fd = ::accept4(listener_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) {
        if (errno == EINTR || errno == ECONNABORTED) continue;
        return;  // EAGAIN: nobody waiting (other errors: try again on the next call)
      }
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      clients_.emplace_back(fd, FdWriter::Mode::socket);
    }
  }
  void write(std::string_view sentences) override {
    poll();
    ++stats_.writes;
    for (std::size_t i = 0; i < clients_.size();) {
      if (clients_[i].offer(sentences, stats_)) {
        ++i;
      } else {  // the client went away
        ::close(clients_[i].fd());
        clients_.erase(clients_.begin() + static_cast<std::ptrdiff_t>(i));
      }
    }
  }
  std::string uri() const override { return "tcp://" + host_ + ":" + std::to_string(port_); }
  std::string reader_path() const override { return host_ + ":" + std::to_string(port_); }
  GpsOutputStats stats() const override {
    GpsOutputStats s = stats_;
    s.clients = clients_.size();
    for (const FdWriter& c : clients_) s.pending_bytes += c.pending();
    return s;
  }

 private:
  int listener_;
  std::string host_;
  std::uint16_t port_;
  std::vector<FdWriter> clients_;
  GpsOutputStats stats_;
};

std::unique_ptr<GpsOutput> open_tcp(const GpsOutputUri& u) {
  const std::string what = "tcp://" + u.host + ":" + std::to_string(u.port);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(u.port);
  ::inet_pton(AF_INET, u.host == "localhost" ? "127.0.0.1" : u.host.c_str(), &addr.sin_addr);
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) open_failed(what + ": socket", errno);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 16) != 0) {
    const int e = errno;
    ::close(fd);
    open_failed(what + ": cannot listen", e);
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
  return std::make_unique<TcpOutput>(fd, u.host, ntohs(bound.sin_port));
}

}  // namespace

GpsOutputUri parse_gps_output_uri(std::string_view uri) {
  GpsOutputUri u;
  if (uri == "-") {
    u.kind = GpsOutputKind::standard_output;
    return u;
  }
  if (uri.starts_with("pty:")) {
    u.kind = GpsOutputKind::pty;
    u.path = std::string(uri.substr(4));
    if (u.path.find('?') != std::string::npos) bad_uri(uri, "pty takes no options (expected pty: or pty:/path/symlink)");
    return u;
  }
  if (uri.starts_with("file:")) {
    u.kind = GpsOutputKind::file;
    u.path = std::string(uri.substr(5));
    if (u.path.empty()) bad_uri(uri, "expected file:PATH");
    return u;
  }
  if (uri.starts_with("serial:")) {
    u.kind = GpsOutputKind::serial;
    std::string_view rest = uri.substr(7);
    const std::size_t q = rest.find('?');
    u.path = std::string(rest.substr(0, q));
    if (u.path.empty()) bad_uri(uri, "expected serial:/dev/DEVICE[?baud=N]");
    if (q != std::string_view::npos) {
      std::string_view query = rest.substr(q + 1);
      while (!query.empty()) {
        const std::size_t amp = query.find('&');
        const std::string_view kv = query.substr(0, amp);
        query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
        const std::size_t eq = kv.find('=');
        const std::string_view key = kv.substr(0, eq);
        const std::string_view value = eq == std::string_view::npos ? std::string_view() : kv.substr(eq + 1);
        if (key != "baud") bad_uri(uri, "unknown option \"" + std::string(key) + "\" (expected baud)");
        unsigned long v = 0;
        bool ok = parse_uint(value, 10000000, v);
        bool known = false;
        for (const Baud& b : kBauds) known = known || (ok && b.value == static_cast<int>(v));
        if (!known)
          bad_uri(uri, "baud: expected 4800, 9600, 19200, 38400, 57600 or 115200, got \"" + std::string(value) + "\"");
        u.baud = static_cast<int>(v);
      }
    }
    return u;
  }
  if (uri.starts_with("tcp://")) {
    u.kind = GpsOutputKind::tcp;
    const std::string_view rest = uri.substr(6);
    const std::size_t colon = rest.rfind(':');
    if (colon == std::string_view::npos) bad_uri(uri, "expected tcp://HOST:PORT");
    u.host = std::string(rest.substr(0, colon));
    in_addr a{};
    if (u.host != "localhost" && ::inet_pton(AF_INET, u.host.c_str(), &a) != 1)
      bad_uri(uri, "host: expected a dotted IPv4 address or localhost, got \"" + u.host + "\"");
    unsigned long port = 0;
    if (!parse_uint(rest.substr(colon + 1), 65535, port))
      bad_uri(uri, "port: expected 0..65535, got \"" + std::string(rest.substr(colon + 1)) + "\"");
    u.port = static_cast<std::uint16_t>(port);
    return u;
  }
  bad_uri(uri, "expected pty:[LINK], serial:DEVICE[?baud=N], tcp://HOST:PORT, file:PATH or -");
}

std::unique_ptr<GpsOutput> open_gps_output(std::string_view uri) {
  const GpsOutputUri u = parse_gps_output_uri(uri);
  switch (u.kind) {
    case GpsOutputKind::pty: return open_pty(u.path);
    case GpsOutputKind::serial: return open_serial(u);
    case GpsOutputKind::tcp: return open_tcp(u);
    case GpsOutputKind::file: return open_file(u);
    case GpsOutputKind::standard_output:
      return std::make_unique<SingleFdOutput>(STDOUT_FILENO, FdWriter::Mode::poll_first, false, "-", "-");
  }
  bad_uri(uri, "unsupported");
}

}  // namespace sail::vehicle_model
