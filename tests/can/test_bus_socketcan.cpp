#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>

// The conversion helpers are internal to the library; they are tested here because on
// machines without AF_CAN they are the only part of the transport that can run.
#include "../../can/src/bus_socketcan.hpp"
#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"

using namespace sail::can;

namespace {

// errno of socket(AF_CAN, SOCK_RAW, CAN_RAW), or 0 when the kernel has CAN.
int af_can_errno() {
  int s = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0) return errno;
  ::close(s);
  return 0;
}

std::string vcan_name() {
  const char* env = std::getenv("SAIL_VCAN");
  return env && *env ? env : "vcan0";
}

#define SKIP_WITHOUT_VCAN()                                                                                   \
  do {                                                                                                        \
    if (int err = af_can_errno())                                                                             \
      GTEST_SKIP() << "socket(AF_CAN) fails here (" << std::strerror(err) << "); real SocketCAN runs in tests/qemu"; \
    if (if_nametoindex(vcan_name().c_str()) == 0)                                                             \
      GTEST_SKIP() << "no interface " << vcan_name() << " (ip link add dev vcan0 type vcan; or set SAIL_VCAN)"; \
  } while (0)

constexpr std::int64_t kSecond = 1'000'000'000;

}  // namespace

TEST(SocketCanOpen, SaysClearlyWhenTheKernelHasNoCan) {
  int err = af_can_errno();
  if (err != EAFNOSUPPORT) GTEST_SKIP() << "this kernel has AF_CAN; the no-CAN message cannot occur here";
  try {
    open_bus("socketcan:vcan0");
    FAIL() << "opened socketcan:vcan0 without AF_CAN";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "socketcan:vcan0: this kernel has no CAN support (AF_CAN: Address family not supported by "
                 "protocol); run it on a host with SocketCAN or in tests/qemu");
  }
  // Query keys do not leak into the message; FD opt-in fails the same way.
  try {
    BusOptions o;
    o.fd = true;
    open_bus("socketcan:can0?error_frames=1", o);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("socketcan:can0: this kernel has no CAN support", 0), 0u) << e.what();
  }
}

TEST(SocketCanOpen, MessagesForOtherFailures) {
  EXPECT_EQ(detail::socket_error_message("socketcan:can0", EAFNOSUPPORT),
            "socketcan:can0: this kernel has no CAN support (AF_CAN: Address family not supported by protocol); "
            "run it on a host with SocketCAN or in tests/qemu");
  EXPECT_NE(detail::socket_error_message("socketcan:can0", EPROTONOSUPPORT).find("modprobe can-raw"), std::string::npos);
  EXPECT_NE(detail::socket_error_message("socketcan:can0", EACCES).find("Permission denied"), std::string::npos);
  std::string m = detail::no_such_interface_message("socketcan:vcan7", "vcan7");
  EXPECT_NE(m.find("no network interface named 'vcan7'"), std::string::npos) << m;
  EXPECT_NE(m.find("ip link add dev vcan7 type vcan"), std::string::npos) << m;
}

TEST(SocketCanConvert, ClassicFramesUseCanMtu) {
  Frame f = make_frame(0x343, "0011AABB");
  canfd_frame k;
  ASSERT_EQ(detail::to_kernel_frame(f, k), CAN_MTU);
  EXPECT_EQ(k.can_id, 0x343u);
  EXPECT_EQ(k.len, 4);
  EXPECT_EQ(k.flags, 0);
  EXPECT_EQ(k.data[3], 0xBB);
  // The first CAN_MTU bytes must be a valid struct can_frame.
  can_frame c;
  std::memcpy(&c, &k, sizeof c);
  EXPECT_EQ(c.can_id, 0x343u);
  EXPECT_EQ(c.len, 4);
  EXPECT_EQ(c.data[0], 0x00);
  EXPECT_EQ(c.data[2], 0xAA);

  Frame back;
  ASSERT_TRUE(detail::from_kernel_frame(k, CAN_MTU, back));
  EXPECT_EQ(back, f);
  EXPECT_FALSE(detail::from_kernel_frame(k, 8, back));
}

TEST(SocketCanConvert, ExtendedRtrAndErrorFlags) {
  canfd_frame k;
  Frame back;
  Frame e = make_frame(0x18DAF110, "DEAD", true);
  detail::to_kernel_frame(e, k);
  EXPECT_EQ(k.can_id, 0x18DAF110u | CAN_EFF_FLAG);
  ASSERT_TRUE(detail::from_kernel_frame(k, CAN_MTU, back));
  EXPECT_EQ(back, e);

  Frame r;
  r.id = 0x123;
  r.rtr = true;
  r.len = 3;
  detail::to_kernel_frame(r, k);
  EXPECT_EQ(k.can_id, 0x123u | CAN_RTR_FLAG);
  EXPECT_EQ(k.len, 3);
  ASSERT_TRUE(detail::from_kernel_frame(k, CAN_MTU, back));
  EXPECT_EQ(back, r);

  Frame er;
  er.error = true;
  er.id = 0x40;  // CAN_ERR_BUSOFF
  er.len = 8;
  detail::to_kernel_frame(er, k);
  EXPECT_EQ(k.can_id, CAN_ERR_FLAG | 0x40u);
  ASSERT_TRUE(detail::from_kernel_frame(k, CAN_MTU, back));
  EXPECT_TRUE(back.error);
  EXPECT_FALSE(back.extended);
  EXPECT_EQ(back.id, 0x40u);
}

TEST(SocketCanConvert, FdFramesUseCanFdMtuAndFlags) {
  Frame f;
  f.id = 0x1ABCDEF0;
  f.extended = true;
  f.fd = true;
  f.brs = true;
  f.esi = true;
  f.len = 48;
  for (int i = 0; i < 48; ++i) f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  canfd_frame k;
  ASSERT_EQ(detail::to_kernel_frame(f, k), CANFD_MTU);
  EXPECT_EQ(k.flags, CANFD_BRS | CANFD_ESI);
  EXPECT_EQ(k.len, 48);
  k.flags |= 0x04;  // CANFD_FDF as newer kernels set it
  Frame back;
  ASSERT_TRUE(detail::from_kernel_frame(k, CANFD_MTU, back));
  EXPECT_EQ(back, f);
}

TEST(SocketCanConvert, FiltersMapToStructCanFilter) {
  auto none = detail::to_kernel_filters({});
  ASSERT_EQ(none.size(), 1u);
  EXPECT_EQ(none[0].can_id, 0u);
  EXPECT_EQ(none[0].can_mask, 0u);
  auto k = detail::to_kernel_filters({parse_filter("123:C00007FF"), parse_filter("18DAF110:9FFFFFFF"),
                                      parse_filter("100~700")});
  ASSERT_EQ(k.size(), 3u);
  EXPECT_EQ(k[0].can_id, 0x123u);
  EXPECT_EQ(k[0].can_mask, CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_SFF_MASK);
  EXPECT_EQ(k[1].can_id, CAN_EFF_FLAG | 0x18DAF110u);
  EXPECT_EQ(k[1].can_mask, CAN_EFF_FLAG | CAN_EFF_MASK);
  EXPECT_EQ(k[2].can_id, CAN_INV_FILTER | 0x100u);
  EXPECT_EQ(k[2].can_mask, 0x700u);
}

// ---- against a real vcan (tests/qemu, or a host with SocketCAN) ----

TEST(SocketCanVcan, ExchangeWithKernelTimestamps) {
  SKIP_WITHOUT_VCAN();
  auto a = open_bus("socketcan:" + vcan_name());
  auto b = open_bus("socketcan:" + vcan_name());
  EXPECT_EQ(b->name(), vcan_name());
  Frame f = make_frame(0x343, "0011AABB");
  a->send(f);
  auto got = b->receive(b->clock().now_ns() + 5 * kSecond);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->id, 0x343u);
  EXPECT_EQ(got->bus.view(), vcan_name());
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  // Kernel receive time, Unix epoch: a sanity bound, not a latency check.
  EXPECT_NEAR(static_cast<double>(got->t_ns), static_cast<double>(now.tv_sec) * 1e9 + static_cast<double>(now.tv_nsec), 10e9);
  EXPECT_FALSE(a->receive(0));  // own frames not looped back to the sender by default

  for (Frame x : {make_frame(0x18DAF110, "DEAD", true), make_frame(0x7FF, "")}) {
    a->send(x);
    got = b->receive(b->clock().now_ns() + 5 * kSecond);
    ASSERT_TRUE(got);
    x.t_ns = got->t_ns;
    x.bus = got->bus;
    EXPECT_EQ(*got, x);
  }
  Frame r;
  r.id = 0x123;
  r.rtr = true;
  r.len = 2;
  a->send(r);
  got = b->receive(b->clock().now_ns() + 5 * kSecond);
  ASSERT_TRUE(got);
  EXPECT_TRUE(got->rtr);
  EXPECT_EQ(got->len, 2);
  EXPECT_GE(b->stats().received, 4u);
  // A real kernel stamps every frame (qemu-user would not: tests/qemu/bench_hil.sh).
  EXPECT_EQ(b->stats().user_stamped, 0u);
}

TEST(SocketCanVcan, KernelFiltersAndReceiveOwn) {
  SKIP_WITHOUT_VCAN();
  BusOptions own;
  own.receive_own = true;
  auto a = open_bus("socketcan:" + vcan_name(), own);
  auto b = open_bus("socketcan:" + vcan_name());
  b->set_filters({parse_filter("180:7F0")});
  for (std::uint32_t id : {0x17Fu, 0x185u, 0x190u}) a->send(make_frame(id, "01"));
  auto got = b->receive(b->clock().now_ns() + 5 * kSecond);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->id, 0x185u);
  EXPECT_FALSE(b->receive(b->clock().now_ns() + kSecond / 10));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(a->receive(a->clock().now_ns() + 5 * kSecond)) << i;
}

TEST(SocketCanVcan, FdOptIn) {
  SKIP_WITHOUT_VCAN();
  BusOptions fd;
  fd.fd = true;
  auto a = open_bus("socketcan:" + vcan_name(), fd);
  auto b = open_bus("socketcan:" + vcan_name() + "?fd=1");
  auto classic = open_bus("socketcan:" + vcan_name());
  Frame f;
  f.id = 0x100;
  f.fd = true;
  f.brs = true;
  f.len = 64;
  f.data[63] = 0x5A;
  a->send(f);
  auto got = b->receive(b->clock().now_ns() + 5 * kSecond);
  ASSERT_TRUE(got);
  EXPECT_TRUE(got->fd);
  EXPECT_TRUE(got->brs);
  EXPECT_EQ(got->len, 64);
  EXPECT_EQ(got->data[63], 0x5A);
  EXPECT_FALSE(classic->receive(classic->clock().now_ns() + kSecond / 10));  // the kernel hides FD from it
  EXPECT_THROW(classic->send(f), std::invalid_argument);
}

TEST(SocketCanVcan, SimulatedClockNeverBlocks) {
  SKIP_WITHOUT_VCAN();
  SimClock clock(42);
  BusOptions o;
  o.clock = &clock;
  auto a = open_bus("socketcan:" + vcan_name(), o);
  EXPECT_FALSE(a->receive(INT64_MAX));
}

TEST(SocketCanVcan, UnknownInterface) {
  if (int err = af_can_errno()) GTEST_SKIP() << "socket(AF_CAN) fails here (" << std::strerror(err) << ")";
  try {
    open_bus("socketcan:nosuchcan9");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no network interface named 'nosuchcan9'"), std::string::npos) << e.what();
  }
  try {
    open_bus("socketcan:lo");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a CAN interface"), std::string::npos) << e.what();
  }
}
