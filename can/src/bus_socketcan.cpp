// socketcan:IFACE — a CAN_RAW socket on a Linux CAN interface (can0, vcan0).
#include "bus_socketcan.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "bus_impl.hpp"

namespace sail::can::detail {

// bus.cpp and bus_udp.cpp spell these out; make sure they agree with the kernel's.
static_assert(CAN_EFF_FLAG == 0x80000000u && CAN_RTR_FLAG == 0x40000000u && CAN_ERR_FLAG == 0x20000000u);
static_assert(CAN_INV_FILTER == 0x20000000u && CANFD_BRS == 0x01 && CANFD_ESI == 0x02);
static_assert(CAN_MTU == 16 && CANFD_MTU == 72);

std::size_t to_kernel_frame(const Frame& f, canfd_frame& out) {
  out = canfd_frame{};
  out.can_id = f.error ? (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG
                       : f.extended ? (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG : f.id & CAN_SFF_MASK;
  if (f.rtr) out.can_id |= CAN_RTR_FLAG;
  out.len = f.len;
  if (!f.fd) {
    if (!f.rtr) std::memcpy(out.data, f.data.data(), std::min<std::size_t>(f.len, CAN_MAX_DLEN));
    return CAN_MTU;
  }
  out.flags = static_cast<__u8>((f.brs ? CANFD_BRS : 0) | (f.esi ? CANFD_ESI : 0));
  std::memcpy(out.data, f.data.data(), std::min<std::size_t>(f.len, CANFD_MAX_DLEN));
  return CANFD_MTU;
}

bool from_kernel_frame(const canfd_frame& in, std::size_t n, Frame& out) {
  if (n != CAN_MTU && n != CANFD_MTU) return false;
  out = Frame{};
  out.fd = n == CANFD_MTU;
  out.error = in.can_id & CAN_ERR_FLAG;
  out.extended = !out.error && (in.can_id & CAN_EFF_FLAG);
  out.rtr = !out.fd && (in.can_id & CAN_RTR_FLAG);
  out.id = out.error ? in.can_id & CAN_ERR_MASK : out.extended ? in.can_id & CAN_EFF_MASK : in.can_id & CAN_SFF_MASK;
  if (out.fd) {
    out.len = static_cast<std::uint8_t>(fd_round_up(std::min<std::size_t>(in.len, CANFD_MAX_DLEN)));
    out.brs = in.flags & CANFD_BRS;
    out.esi = in.flags & CANFD_ESI;
  } else {
    out.len = std::min<std::uint8_t>(in.len, CAN_MAX_DLEN);
  }
  if (!out.rtr) std::memcpy(out.data.data(), in.data, out.len);
  return true;
}

std::vector<can_filter> to_kernel_filters(const std::vector<IdFilter>& filters) {
  std::vector<can_filter> out;
  if (filters.empty()) {
    out.push_back(can_filter{0, 0});
    return out;
  }
  out.reserve(filters.size());
  for (const auto& f : filters) out.push_back(can_filter{f.can_id(), f.can_mask()});
  return out;
}

std::string socket_error_message(std::string_view prefix, int err) {
  std::string p(prefix);
  if (err == EAFNOSUPPORT)
    return p + ": this kernel has no CAN support (AF_CAN: " + std::strerror(err) +
           "); run it on a host with SocketCAN or in tests/qemu";
  if (err == EPROTONOSUPPORT)
    return p + ": CAN_RAW is not available (" + std::strerror(err) + "); load it with `modprobe can-raw`";
  return p + ": socket(AF_CAN, SOCK_RAW, CAN_RAW): " + std::strerror(err);
}

std::string no_such_interface_message(std::string_view prefix, std::string_view iface) {
  std::string i(iface);
  return std::string(prefix) + ": no network interface named '" + i +
         "' (`ip link show` lists them; a virtual bus: `ip link add dev " + i + " type vcan && ip link set " + i +
         " up`)";
}

namespace {

constexpr std::string_view kSocketCanKeys = "fd, receive_own, error_frames";

class SocketCanBus final : public Bus {
 public:
  SocketCanBus(std::string iface, const BusOptions& o, bool fd, bool receive_own, bool error_frames)
      : iface_(std::move(iface)), prefix_("socketcan:" + iface_), bus_name_(iface_), clock_(clock_or_real(o)), fd_enabled_(fd) {
    sock_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (sock_ < 0) throw std::runtime_error(socket_error_message(prefix_, errno));
    try {
      setup(receive_own, error_frames);
    } catch (...) {
      ::close(sock_);
      throw;
    }
  }
  ~SocketCanBus() override { ::close(sock_); }

  void send(const Frame& f) override {
    if (auto why = validate(f); !why.empty())
      throw std::invalid_argument(prefix_ + ": cannot send " + to_cansend(f) + ": " + why);
    if (f.fd && !fd_enabled_)
      throw std::invalid_argument(prefix_ + ": cannot send CAN FD frame " + to_cansend(f) +
                                  " on a bus opened without fd (BusOptions::fd or ?fd=1)");
    canfd_frame kf;
    const std::size_t n = to_kernel_frame(f, kf);
    for (;;) {
      ssize_t w = ::write(sock_, &kf, n);
      if (w == static_cast<ssize_t>(n)) break;
      if (w < 0 && errno == EINTR) continue;
      if (w < 0 && errno == ENOBUFS) {
        // The interface's transmit queue is full: the frame is lost as on a real
        // controller, which a periodic sender must survive rather than die on.
        std::lock_guard lk(mu_);
        ++stats_.dropped;
        return;
      }
      throw std::runtime_error(prefix_ + ": write: " + (w < 0 ? std::strerror(errno) : "short write"));
    }
    std::lock_guard lk(mu_);
    ++stats_.sent;
  }

  std::optional<Frame> receive(std::int64_t deadline_ns) override {
    const bool sim = clock_.simulated();
    for (;;) {
      std::int64_t wait_ns = sim ? 0 : wait_slice_ns(deadline_ns, clock_.now_ns());
      timespec ts{static_cast<time_t>(wait_ns / 1'000'000'000), static_cast<long>(wait_ns % 1'000'000'000)};
      pollfd pfd{sock_, POLLIN, 0};
      int rc = ::ppoll(&pfd, 1, &ts, nullptr);
      if (rc < 0) {
        if (errno == EINTR) continue;
        throw std::runtime_error(prefix_ + ": poll: " + std::strerror(errno));
      }
      if (rc == 0) {
        if (wait_ns == 0) return std::nullopt;
        continue;
      }
      canfd_frame kf{};
      iovec iov{&kf, sizeof kf};
      alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
      msghdr msg{};
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control;
      msg.msg_controllen = sizeof control;
      ssize_t n = ::recvmsg(sock_, &msg, MSG_DONTWAIT);
      if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) continue;
        throw std::runtime_error(prefix_ + ": recvmsg: " + std::strerror(errno));
      }
      Frame f;
      if (!from_kernel_frame(kf, static_cast<std::size_t>(n), f)) {
        std::lock_guard lk(mu_);
        ++stats_.malformed;
        continue;
      }
      bool stamped = false;
      // Kernel time is CLOCK_REALTIME, the same epoch as RealClock; a simulated clock
      // has its own epoch, so there the bus's clock stamps the frame.
      if (!sim) {
        for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
          if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
            timespec t;
            std::memcpy(&t, CMSG_DATA(c), sizeof t);
            f.t_ns = static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
            stamped = true;
          }
        }
      }
      if (!stamped) f.t_ns = clock_.now_ns();
      f.bus = bus_name_;
      std::lock_guard lk(mu_);
      ++stats_.received;
      if (!stamped && !sim) ++stats_.user_stamped;
      return f;
    }
  }

  void set_filters(const std::vector<IdFilter>& filters) override {
    if (filters.size() > CAN_RAW_FILTER_MAX)
      throw std::invalid_argument(prefix_ + ": " + std::to_string(filters.size()) + " filters, the kernel takes at most " +
                                  std::to_string(CAN_RAW_FILTER_MAX));
    auto k = to_kernel_filters(filters);
    if (::setsockopt(sock_, SOL_CAN_RAW, CAN_RAW_FILTER, k.data(), static_cast<socklen_t>(k.size() * sizeof(can_filter))) < 0)
      throw std::runtime_error(prefix_ + ": setsockopt(CAN_RAW_FILTER): " + std::strerror(errno));
  }
  std::string name() const override { return iface_; }
  BusStats stats() const override {
    std::lock_guard lk(mu_);
    return stats_;
  }
  Clock& clock() override { return clock_; }
  std::string uri() const override { return prefix_ + (fd_enabled_ ? "?fd=1" : ""); }

 private:
  void setup(bool receive_own, bool error_frames) {
    ifreq ifr{};
    std::memcpy(ifr.ifr_name, iface_.data(), iface_.size());
    if (::ioctl(sock_, SIOCGIFINDEX, &ifr) < 0) {
      if (errno == ENODEV) throw std::runtime_error(no_such_interface_message(prefix_, iface_));
      throw std::runtime_error(prefix_ + ": SIOCGIFINDEX: " + std::strerror(errno));
    }
    const int ifindex = ifr.ifr_ifindex;
    if (::ioctl(sock_, SIOCGIFFLAGS, &ifr) == 0 && !(ifr.ifr_flags & IFF_UP))
      throw std::runtime_error(prefix_ + ": interface is down (`ip link set " + iface_ + " up`)");
    if (fd_enabled_) {
      if (::ioctl(sock_, SIOCGIFMTU, &ifr) == 0 && ifr.ifr_mtu < static_cast<int>(CANFD_MTU))
        throw std::runtime_error(prefix_ + ": interface does not do CAN FD (MTU " + std::to_string(ifr.ifr_mtu) +
                                 "; `ip link set " + iface_ + " mtu 72` for vcan, or a CAN FD controller)");
      set_int(CAN_RAW_FD_FRAMES, 1, "CAN_RAW_FD_FRAMES");
    }
    if (receive_own) set_int(CAN_RAW_RECV_OWN_MSGS, 1, "CAN_RAW_RECV_OWN_MSGS");
    if (error_frames) {
      can_err_mask_t mask = CAN_ERR_MASK;
      if (::setsockopt(sock_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) < 0)
        throw std::runtime_error(prefix_ + ": setsockopt(CAN_RAW_ERR_FILTER): " + std::strerror(errno));
    }
    int on = 1;
    // Every kernel since 2.6.22 has SO_TIMESTAMPNS; qemu-user (Debian's 7.2) does not
    // translate it and answers ENOPROTOOPT, which is how the aarch64 build runs on this
    // bench's VM harness. There the bus's clock stamps each frame at receive instead
    // (BusStats::user_stamped counts them); any other failure is an error.
    if (::setsockopt(sock_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0 && errno != ENOPROTOOPT)
      throw std::runtime_error(prefix_ + ": setsockopt(SO_TIMESTAMPNS): " + std::strerror(errno));
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (::bind(sock_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
      if (errno == ENODEV) throw std::runtime_error(prefix_ + ": '" + iface_ + "' is not a CAN interface");
      throw std::runtime_error(prefix_ + ": bind: " + std::strerror(errno));
    }
  }

  void set_int(int opt, int value, const char* what) {
    if (::setsockopt(sock_, SOL_CAN_RAW, opt, &value, sizeof value) < 0)
      throw std::runtime_error(prefix_ + ": setsockopt(" + what + "): " + std::strerror(errno));
  }

  const std::string iface_;
  const std::string prefix_;
  const BusName bus_name_;
  Clock& clock_;
  const bool fd_enabled_;
  int sock_ = -1;
  mutable std::mutex mu_;
  BusStats stats_;
};

bool valid_iface(std::string_view s) {
  if (s.empty() || s.size() >= IFNAMSIZ) return false;
  return std::none_of(s.begin(), s.end(), [](char c) { return c == '/' || c == ':' || c <= ' ' || c == '?'; });
}

}  // namespace

std::unique_ptr<Bus> open_socketcan_bus(std::string_view uri, std::string_view rest, const BusOptions& o) {
  auto q = rest.find('?');
  std::string_view iface = rest.substr(0, q);
  if (!valid_iface(iface))
    throw std::invalid_argument("bad bus URI '" + std::string(uri) +
                                "': IFACE must be an interface name of 1-15 characters; " + accepted_bus_uris());
  UriQuery query(uri, q == std::string_view::npos ? std::string_view{} : rest.substr(q + 1));
  bool fd = query.take_bool("fd").value_or(false) || o.fd;
  bool receive_own = query.take_bool("receive_own").value_or(false) || o.receive_own;
  bool error_frames = query.take_bool("error_frames").value_or(false) || o.error_frames;
  query.finish(kSocketCanKeys);
  return std::make_unique<SocketCanBus>(std::string(iface), o, fd, receive_own, error_frames);
}

}  // namespace sail::can::detail
