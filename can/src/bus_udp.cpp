// udp://LOCAL?peer=REMOTE — CAN frames in cannelloni's UDP format, so processes can share
// a bus without SocketCAN and a real cannelloni bridge can join.
#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <mutex>
#include <stdexcept>

#include "bus_impl.hpp"

namespace sail::can {
namespace cannelloni {
namespace {
constexpr std::uint32_t kEffFlag = 0x80000000u;
constexpr std::uint32_t kRtrFlag = 0x40000000u;
constexpr std::uint32_t kErrFlag = 0x20000000u;
constexpr std::uint32_t kIdMask = 0x1FFFFFFFu;
}  // namespace

std::size_t encoded_size(const Frame& f) { return 5u + (f.fd ? 1u : 0u) + (f.rtr ? 0u : f.len); }

void encode(std::span<const Frame> frames, std::uint8_t seq, std::vector<std::uint8_t>& out) {
  if (frames.size() > 0xFFFF)
    throw std::invalid_argument("cannelloni packet: " + std::to_string(frames.size()) + " frames, at most 65535");
  std::size_t bytes = kHeaderSize;
  for (const Frame& f : frames) {
    if (auto why = validate(f); !why.empty())
      throw std::invalid_argument("cannelloni packet: cannot encode " + to_cansend(f) + ": " + why);
    bytes += encoded_size(f);
  }
  out.reserve(out.size() + bytes);
  out.push_back(kVersion);
  out.push_back(kOpData);
  out.push_back(seq);
  out.push_back(static_cast<std::uint8_t>(frames.size() >> 8));
  out.push_back(static_cast<std::uint8_t>(frames.size()));
  for (const Frame& f : frames) {
    std::uint32_t id = (f.id & kIdMask) | (f.extended ? kEffFlag : 0) | (f.rtr ? kRtrFlag : 0) |
                       (f.error ? kErrFlag : 0);
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(id >> shift));
    out.push_back(static_cast<std::uint8_t>(f.len | (f.fd ? kFdLenFlag : 0)));
    if (f.fd) out.push_back(static_cast<std::uint8_t>((f.brs ? kFlagBrs : 0) | (f.esi ? kFlagEsi : 0)));
    // An RTR frame's length byte is the requested DLC; it carries no data.
    if (!f.rtr) out.insert(out.end(), f.data.begin(), f.data.begin() + f.len);
  }
}

std::vector<std::uint8_t> encode(std::span<const Frame> frames, std::uint8_t seq) {
  std::vector<std::uint8_t> out;
  encode(frames, seq, out);
  return out;
}

std::optional<Packet> decode(std::span<const std::uint8_t> b, std::string* error) {
  auto fail = [&](std::string why) -> std::optional<Packet> {
    if (error) *error = std::move(why);
    return std::nullopt;
  };
  if (b.size() < kHeaderSize)
    return fail("datagram of " + std::to_string(b.size()) + " bytes is shorter than the 5-byte header");
  if (b[0] != kVersion) return fail("version " + std::to_string(b[0]) + ", expected 2");
  if (b[1] != kOpData) return fail("op code " + std::to_string(b[1]) + " is not DATA (0)");
  Packet p;
  p.seq = b[2];
  const std::size_t count = std::size_t{b[3]} << 8 | b[4];
  // Every frame takes at least 5 bytes: a bound that keeps a hostile count from
  // reserving memory the datagram cannot fill.
  if (count > (b.size() - kHeaderSize) / 5)
    return fail("count " + std::to_string(count) + " does not fit in " + std::to_string(b.size()) + " bytes");
  p.frames.reserve(count);
  std::size_t pos = kHeaderSize;
  for (std::size_t i = 0; i < count; ++i) {
    auto where = [&] { return "frame " + std::to_string(i + 1) + " of " + std::to_string(count) + ": "; };
    if (b.size() - pos < 5) return fail(where() + "truncated header at byte " + std::to_string(pos));
    const std::uint32_t can_id = std::uint32_t{b[pos]} << 24 | std::uint32_t{b[pos + 1]} << 16 |
                                 std::uint32_t{b[pos + 2]} << 8 | b[pos + 3];
    const std::uint8_t len_byte = b[pos + 4];
    pos += 5;
    Frame f;
    f.extended = can_id & kEffFlag;
    f.rtr = can_id & kRtrFlag;
    f.error = can_id & kErrFlag;
    f.id = can_id & kIdMask;
    f.fd = len_byte & kFdLenFlag;
    f.len = len_byte & ~kFdLenFlag;
    if (f.fd) {
      if (pos >= b.size()) return fail(where() + "missing the CAN FD flags byte");
      // Other bits (a kernel's CANFD_FDF) say nothing a Frame keeps.
      f.brs = b[pos] & kFlagBrs;
      f.esi = b[pos] & kFlagEsi;
      ++pos;
    }
    if (!valid_length(f.len, f.fd)) return fail(where() + validate(f));
    if (!f.rtr) {
      if (b.size() - pos < f.len)
        return fail(where() + "payload of " + std::to_string(f.len) + " bytes truncated at byte " + std::to_string(pos));
      std::memcpy(f.data.data(), b.data() + pos, f.len);
      pos += f.len;
    }
    if (auto why = validate(f); !why.empty()) return fail(where() + why);
    p.frames.push_back(f);
  }
  if (pos != b.size()) return fail(std::to_string(b.size() - pos) + " bytes after the last frame");
  return p;
}

}  // namespace cannelloni

namespace detail {
namespace {

constexpr std::string_view kUdpKeys = "peer, name, receive_own, error_frames";

std::string errno_text(int err) { return std::strerror(err); }

std::string addr_text(const sockaddr_in& a) {
  char ip[INET_ADDRSTRLEN] = "?";
  inet_ntop(AF_INET, &a.sin_addr, ip, sizeof ip);
  return std::string(ip) + ":" + std::to_string(ntohs(a.sin_port));
}

// Splits "HOST:PORT" (empty HOST: 127.0.0.1) and resolves HOST to an IPv4 address.
sockaddr_in resolve(std::string_view uri, std::string_view what, std::string_view hostport, bool port_zero_ok) {
  auto colon = hostport.rfind(':');
  auto bad = [&](const std::string& why) {
    throw std::invalid_argument("bad bus URI '" + std::string(uri) + "': " + std::string(what) + " '" +
                                std::string(hostport) + "' " + why + "; " + accepted_bus_uris());
  };
  if (colon == std::string_view::npos) bad("has no :PORT");
  std::string host(hostport.substr(0, colon));
  std::string port(hostport.substr(colon + 1));
  if (host.find(':') != std::string::npos || host.find('[') != std::string::npos) bad("is not IPv4 (IPv6 is not supported)");
  unsigned long n = 0;
  char* end = nullptr;
  if (!port.empty()) n = std::strtoul(port.c_str(), &end, 10);
  if (port.empty() || *end != '\0' || n > 65535 || (n == 0 && !port_zero_ok))
    bad(port_zero_ok ? "needs a PORT 0-65535" : "needs a PORT 1-65535");
  if (host.empty()) host = "127.0.0.1";

  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(n));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) == 1) return a;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  int rc = getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || !res)
    throw std::runtime_error(std::string(uri) + ": cannot resolve " + std::string(what) + " host '" + host +
                             "': " + gai_strerror(rc));
  a.sin_addr = reinterpret_cast<const sockaddr_in*>(res->ai_addr)->sin_addr;
  freeaddrinfo(res);
  return a;
}

bool same_endpoint(const sockaddr_in& a, const sockaddr_in& b) {
  return a.sin_addr.s_addr == b.sin_addr.s_addr && a.sin_port == b.sin_port;
}

class UdpBus final : public Bus {
 public:
  UdpBus(std::string uri, sockaddr_in local, std::optional<sockaddr_in> peer, std::string name,
         const BusOptions& o, bool receive_own, bool error_frames)
      : clock_(clock_or_real(o)),
        name_(std::move(name)),
        bus_name_(name_),
        fixed_peer_(peer.has_value()),
        receive_own_(receive_own),
        error_frames_(error_frames),
        peer_(peer) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error(uri + ": socket(AF_INET, SOCK_DGRAM): " + errno_text(errno));
    // Room for bursts (a plant emits a few hundred frames per 10 ms step); the kernel
    // caps it at net.core.rmem_max.
    int rcvbuf = 1 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) < 0) {
      int err = errno;
      ::close(fd_);
      throw std::runtime_error(uri + ": cannot bind " + addr_text(local) + ": " + errno_text(err));
    }
    socklen_t len = sizeof local_;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&local_), &len);
  }
  ~UdpBus() override { ::close(fd_); }

  void send(const Frame& f) override {
    std::lock_guard lk(mu_);
    if (auto why = validate(f); !why.empty())
      throw std::invalid_argument(uri_locked() + ": cannot send " + to_cansend(f) + ": " + why);
    if (!peer_)
      throw std::runtime_error(uri_locked() +
                               ": no peer to send to yet (give ?peer=HOST:PORT, or wait until the peer has sent)");
    tx_buf_.clear();
    cannelloni::encode(std::span<const Frame>(&f, 1), tx_seq_, tx_buf_);
    for (;;) {
      ssize_t n = ::sendto(fd_, tx_buf_.data(), tx_buf_.size(), 0, reinterpret_cast<const sockaddr*>(&*peer_),
                           sizeof *peer_);
      if (n >= 0) break;
      if (errno == EINTR) continue;
      throw std::runtime_error(uri_locked() + ": sendto " + addr_text(*peer_) + ": " + errno_text(errno));
    }
    ++tx_seq_;
    ++stats_.sent;
    if (receive_own_) {
      Frame own = f;
      own.t_ns = clock_.now_ns();
      own.bus = bus_name_;
      pending_.push_back(own);
    }
  }

  std::optional<Frame> receive(std::int64_t deadline_ns) override {
    const bool sim = clock_.simulated();
    for (;;) {
      if (auto f = pop_pending()) return f;
      std::int64_t wait_ns = 0;
      if (!sim) wait_ns = wait_slice_ns(deadline_ns, clock_.now_ns());
      timespec ts{static_cast<time_t>(wait_ns / 1'000'000'000), static_cast<long>(wait_ns % 1'000'000'000)};
      pollfd pfd{fd_, POLLIN, 0};
      int rc = ::ppoll(&pfd, 1, &ts, nullptr);
      if (rc < 0) {
        if (errno == EINTR) continue;
        throw std::runtime_error(uri() + ": poll: " + errno_text(errno));
      }
      if (rc == 0) {
        // ppoll may wake a little early; only a zero wait means the deadline has passed.
        if (wait_ns == 0) return std::nullopt;
        continue;
      }
      read_datagram();
    }
  }

  void set_filters(const std::vector<IdFilter>& filters) override {
    std::lock_guard lk(mu_);
    filters_ = filters;
  }
  std::string name() const override { return name_; }
  BusStats stats() const override {
    std::lock_guard lk(mu_);
    return stats_;
  }
  Clock& clock() override { return clock_; }
  std::string uri() const override {
    std::lock_guard lk(mu_);
    return uri_locked();
  }

 private:
  std::string uri_locked() const {
    std::string u = "udp://" + addr_text(local_);
    if (fixed_peer_) u += "?peer=" + addr_text(*peer_);
    return u;
  }

  std::optional<Frame> pop_pending() {
    std::lock_guard lk(mu_);
    while (!pending_.empty()) {
      Frame f = pending_.front();
      pending_.pop_front();
      // Filtering here rather than on arrival lets set_filters act at once on frames
      // that came in the same datagram.
      if (passes_filters(filters_, f, error_frames_)) {
        ++stats_.received;
        return f;
      }
    }
    return std::nullopt;
  }

  void read_datagram() {
    sockaddr_in from{};
    socklen_t from_len = sizeof from;
    ssize_t n = ::recvfrom(fd_, rx_buf_.data(), rx_buf_.size(), MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from),
                           &from_len);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
      // ICMP errors from an earlier send surface here; they are not about this read.
      if (errno == ECONNREFUSED) return;
      throw std::runtime_error(uri() + ": recvfrom: " + errno_text(errno));
    }
    const std::int64_t t = clock_.now_ns();
    auto packet = cannelloni::decode(std::span<const std::uint8_t>(rx_buf_.data(), static_cast<std::size_t>(n)));
    std::lock_guard lk(mu_);
    if (!packet) {
      ++stats_.malformed;
      return;
    }
    if (!fixed_peer_) peer_ = from;
    count_gap(from, packet->seq);
    for (Frame& f : packet->frames) {
      f.t_ns = t;
      f.bus = bus_name_;
      pending_.push_back(f);
    }
  }

  // Sequence numbers are per sender. A step back of more than half the range is taken
  // as a restarted or reordered sender rather than 200-odd losses.
  // At most kMaxSenders are followed, so a flood of source addresses costs a bounded scan
  // per datagram and bounded memory; the least recently heard one makes room, counted.
  void count_gap(const sockaddr_in& from, std::uint8_t seq) {
    ++heard_;
    Sender* oldest = nullptr;
    for (auto& s : senders_) {
      if (same_endpoint(s.addr, from)) {
        auto gap = static_cast<std::uint8_t>(seq - s.last - 1);
        if (gap < 128) stats_.dropped += gap;
        s.last = seq;
        s.heard = heard_;
        return;
      }
      if (!oldest || s.heard < oldest->heard) oldest = &s;
    }
    if (senders_.size() < kMaxSenders) {
      senders_.push_back(Sender{from, seq, heard_});
      return;
    }
    *oldest = Sender{from, seq, heard_};
    ++stats_.senders_evicted;
  }

  static constexpr std::size_t kMaxSenders = 64;
  struct Sender {
    sockaddr_in addr;
    std::uint8_t last;
    std::uint64_t heard;  // heard_ at its latest datagram
  };
  std::uint64_t heard_ = 0;  // datagrams counted into senders_, under mu_

  Clock& clock_;
  const std::string name_;
  const BusName bus_name_;
  const bool fixed_peer_;
  int fd_ = -1;
  sockaddr_in local_{};
  const bool receive_own_;
  const bool error_frames_;
  std::array<std::uint8_t, 65536> rx_buf_{};  // only touched by the receiving thread

  mutable std::mutex mu_;
  std::optional<sockaddr_in> peer_;
  std::vector<IdFilter> filters_;
  std::deque<Frame> pending_;
  std::vector<Sender> senders_;
  std::vector<std::uint8_t> tx_buf_;
  std::uint8_t tx_seq_ = 0;
  BusStats stats_;
};

}  // namespace

std::unique_ptr<Bus> open_udp_bus(std::string_view uri, std::string_view rest, const BusOptions& o) {
  auto q = rest.find('?');
  std::string_view local_text = rest.substr(0, q);
  UriQuery query(uri, q == std::string_view::npos ? std::string_view{} : rest.substr(q + 1));
  auto peer_text = query.take("peer");
  auto name = query.take("name").value_or("udp");
  bool receive_own = query.take_bool("receive_own").value_or(false) || o.receive_own;
  bool error_frames = query.take_bool("error_frames").value_or(false) || o.error_frames;
  query.finish(kUdpKeys);
  if (name.empty() || name.size() > BusName::kCapacity) query.fail("name", "1-15 characters", name);
  sockaddr_in local = resolve(uri, "local address", local_text, true);
  std::optional<sockaddr_in> peer;
  if (peer_text) peer = resolve(uri, "peer", *peer_text, false);
  return std::make_unique<UdpBus>(std::string(uri), local, peer, std::move(name), o, receive_own, error_frames);
}

}  // namespace detail
}  // namespace sail::can
