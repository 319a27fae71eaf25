#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"

using namespace sail::can;
using Bytes = std::vector<std::uint8_t>;

namespace {

constexpr std::int64_t kOneSecondNs = 1'000'000'000;

Frame fd_frame(std::uint32_t id, std::size_t len, bool brs, bool esi, bool extended = false) {
  Frame f;
  f.id = id;
  f.extended = extended;
  f.fd = true;
  f.brs = brs;
  f.esi = esi;
  f.len = static_cast<std::uint8_t>(len);
  for (std::size_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(i + 1);
  return f;
}

Frame rtr_frame(std::uint32_t id, std::uint8_t dlc, bool extended = false) {
  Frame f;
  f.id = id;
  f.rtr = true;
  f.len = dlc;
  f.extended = extended;
  return f;
}

Frame error_frame() {
  Frame f;
  f.error = true;
  f.id = 0x004;  // CAN_ERR_CTRL
  f.len = 8;
  f.data[1] = 0x04;  // CAN_ERR_CTRL_RX_WARNING
  return f;
}

Bytes encode1(const Frame& f, std::uint8_t seq = 0) { return cannelloni::encode(std::span<const Frame>(&f, 1), seq); }

Frame decode1(const Bytes& b) {
  std::string err;
  auto p = cannelloni::decode(b, &err);
  EXPECT_TRUE(p) << err;
  if (!p || p->frames.size() != 1) {
    ADD_FAILURE() << "expected one frame";
    return {};
  }
  return p->frames[0];
}

std::string decode_error(const Bytes& b) {
  std::string err;
  auto p = cannelloni::decode(b, &err);
  EXPECT_FALSE(p);
  return err;
}

// The port part of "udp://127.0.0.1:PORT..." as bound.
std::string local_of(const Bus& b) {
  std::string u = b.uri();
  auto start = std::string("udp://").size();
  return u.substr(start, u.find('?') - start);
}
std::uint16_t port_of(const Bus& b) {
  auto l = local_of(b);
  return static_cast<std::uint16_t>(std::stoi(l.substr(l.rfind(':') + 1)));
}

// A bare UDP socket to play a remote cannelloni that sends exactly the bytes given.
class RawSender {
 public:
  RawSender() : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {}
  ~RawSender() { ::close(fd_); }
  void send_to(std::uint16_t port, const Bytes& b) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&a), sizeof a),
              static_cast<ssize_t>(b.size()));
  }

 private:
  int fd_;
};

std::optional<Frame> receive_soon(Bus& b) { return b.receive(b.clock().now_ns() + 5 * kOneSecondNs); }

}  // namespace

// ---- the wire format, byte for byte against cannelloni's doc/udp_format.md ----

TEST(UdpCodec, ClassicStandardFrame) {
  Frame f = make_frame(0x343, "0011AABB");
  Bytes want = {0x02, 0x00, 0x07, 0x00, 0x01, 0x00, 0x00, 0x03, 0x43, 0x04, 0x00, 0x11, 0xAA, 0xBB};
  EXPECT_EQ(encode1(f, 7), want);
  EXPECT_EQ(cannelloni::encoded_size(f), want.size() - cannelloni::kHeaderSize);
  EXPECT_EQ(decode1(want), f);
  EXPECT_EQ(cannelloni::decode(want)->seq, 7);
}

TEST(UdpCodec, ExtendedFrame) {
  Frame f = make_frame(0x18DAF110, "DEAD", true);
  Bytes want = {0x02, 0x00, 0x00, 0x00, 0x01, 0x98, 0xDA, 0xF1, 0x10, 0x02, 0xDE, 0xAD};
  EXPECT_EQ(encode1(f), want);
  EXPECT_EQ(decode1(want), f);
}

TEST(UdpCodec, RtrFramesCarryTheDlcButNoData) {
  Frame f = rtr_frame(0x123, 3);
  f.data[0] = 0xFF;  // ignored: an RTR frame has no payload on the wire
  Bytes want = {0x02, 0x00, 0x01, 0x00, 0x01, 0x40, 0x00, 0x01, 0x23, 0x03};
  EXPECT_EQ(encode1(f, 1), want);
  Frame back = decode1(want);
  EXPECT_TRUE(back.rtr);
  EXPECT_EQ(back.len, 3);
  EXPECT_EQ(back.id, 0x123u);
  EXPECT_EQ(back.data[0], 0);

  Frame e = rtr_frame(0x1ABCDEF0, 0, true);
  Bytes want_e = {0x02, 0x00, 0x00, 0x00, 0x01, 0xDA, 0xBC, 0xDE, 0xF0, 0x00};
  EXPECT_EQ(encode1(e), want_e);
  EXPECT_EQ(decode1(want_e), e);
}

TEST(UdpCodec, ErrorFrame) {
  Frame f = error_frame();
  Bytes want = {0x02, 0x00, 0x00, 0x00, 0x01, 0x20, 0x00, 0x00, 0x04, 0x08, 0, 0x04, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(encode1(f), want);
  Frame back = decode1(want);
  EXPECT_TRUE(back.error);
  EXPECT_FALSE(back.extended);
  EXPECT_EQ(back, f);
}

TEST(UdpCodec, FdFramesSetTheLengthMsbAndAddFlags) {
  Frame f = fd_frame(0x123, 12, true, false);
  Bytes want = {0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01, 0x23, 0x8C, 0x01,
                1,    2,    3,    4,    5,    6,    7,    8,    9,    10,   11,   12};
  EXPECT_EQ(encode1(f), want);
  EXPECT_EQ(decode1(want), f);

  Frame g = fd_frame(0x1FFFFFFF, 64, true, true, true);
  Bytes want_g = {0x02, 0x00, 0x00, 0x00, 0x01, 0x9F, 0xFF, 0xFF, 0xFF, 0xC0, 0x03};
  for (int i = 1; i <= 64; ++i) want_g.push_back(static_cast<std::uint8_t>(i));
  EXPECT_EQ(encode1(g), want_g);
  EXPECT_EQ(decode1(want_g), g);

  Frame empty = fd_frame(0x10, 0, false, true);
  Bytes want_empty = {0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x10, 0x80, 0x02};
  EXPECT_EQ(encode1(empty), want_empty);
  EXPECT_EQ(decode1(want_empty), empty);

  // A kernel's CANFD_FDF (0x04) in the flags byte is accepted and dropped.
  Bytes fdf = want_empty;
  fdf.back() = 0x06;
  EXPECT_EQ(decode1(fdf), empty);
}

TEST(UdpCodec, MultiFramePacket) {
  std::vector<Frame> frames = {make_frame(0x0B4, "0000000000000000"), rtr_frame(0x7FF, 8),
                               fd_frame(0x100, 8, false, false), make_frame(0x00000001, "", true)};
  Bytes b = cannelloni::encode(frames, 255);
  Bytes want = {0x02, 0x00, 0xFF, 0x00, 0x04,
                0x00, 0x00, 0x00, 0xB4, 0x08, 0, 0, 0, 0, 0, 0, 0, 0,
                0x40, 0x00, 0x07, 0xFF, 0x08,
                0x00, 0x00, 0x01, 0x00, 0x88, 0x00, 1, 2, 3, 4, 5, 6, 7, 8,
                0x80, 0x00, 0x00, 0x01, 0x00};
  EXPECT_EQ(b, want);
  auto p = cannelloni::decode(b);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->seq, 255);
  ASSERT_EQ(p->frames.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(p->frames[i], frames[i]) << i;

  auto none = cannelloni::decode(Bytes{0x02, 0x00, 0x09, 0x00, 0x00});
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->frames.empty());
  EXPECT_EQ(none->seq, 9);
}

TEST(UdpCodec, EncodeRejectsInvalidFrames) {
  Frame bad = make_frame(0x123, "00");
  bad.len = 9;
  EXPECT_THROW(encode1(bad), std::invalid_argument);
  Frame big_id;
  big_id.id = 0x800;
  EXPECT_THROW(encode1(big_id), std::invalid_argument);
}

TEST(UdpCodec, MalformedPacketsSayWhy) {
  EXPECT_NE(decode_error({}).find("shorter than the 5-byte header"), std::string::npos);
  EXPECT_NE(decode_error({0x01, 0x00, 0x00, 0x00, 0x00}).find("version 1"), std::string::npos);
  EXPECT_NE(decode_error({0x02, 0x01, 0x00, 0x00, 0x00}).find("op code 1"), std::string::npos);
  EXPECT_NE(decode_error({0x02, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x01, 0x23, 0x00}).find("count 2"), std::string::npos);
  // truncated payload
  EXPECT_NE(decode_error({0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01, 0x23, 0x04, 0xAA}).find("truncated"),
            std::string::npos);
  // trailing bytes
  EXPECT_NE(decode_error({0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01, 0x23, 0x00, 0xAA}).find("after the last frame"),
            std::string::npos);
  // classic length 9, FD length 13, FD RTR, 11-bit id out of range, FD without flags
  EXPECT_NE(decode_error({0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01, 0x23, 0x09, 1, 2, 3, 4, 5, 6, 7, 8, 9})
                .find("length must be 0-8"),
            std::string::npos);
  Bytes fd13 = {0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01, 0x23, 0x8D, 0x00};
  fd13.resize(fd13.size() + 13);
  EXPECT_NE(decode_error(fd13).find("CAN FD length"), std::string::npos);
  EXPECT_NE(decode_error({0x02, 0x00, 0x00, 0x00, 0x01, 0x40, 0x00, 0x01, 0x23, 0x80, 0x00}).find("no RTR"),
            std::string::npos);
  EXPECT_NE(decode_error({0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x08, 0x00, 0x00}).find("id out of range"),
            std::string::npos);
  EXPECT_NE(decode_error({0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01, 0x23, 0x80}).find("flags byte"),
            std::string::npos);
  cannelloni::decode(Bytes{});  // no error sink: must not crash
}

TEST(UdpCodec, RandomValidFramesRoundTrip) {
  std::mt19937_64 rng(42);
  constexpr std::size_t kFdLens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (int round = 0; round < 500; ++round) {
    std::vector<Frame> frames(1 + rng() % 20);
    for (Frame& f : frames) {
      f.extended = rng() & 1;
      f.id = static_cast<std::uint32_t>(rng() & (f.extended ? kMaxExtendedId : kMaxStandardId));
      switch (rng() % 4) {
        case 0: f.rtr = true; f.len = static_cast<std::uint8_t>(rng() % 9); break;
        case 1: f.fd = true; f.brs = rng() & 1; f.esi = rng() & 1; f.len = static_cast<std::uint8_t>(kFdLens[rng() % 16]); break;
        case 2: f.error = true; f.extended = false; f.id &= 0x7FF; f.len = 8; break;
        default: f.len = static_cast<std::uint8_t>(rng() % 9); break;
      }
      if (!f.rtr)
        for (std::size_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
    }
    auto seq = static_cast<std::uint8_t>(rng());
    auto p = cannelloni::decode(cannelloni::encode(frames, seq));
    ASSERT_TRUE(p);
    EXPECT_EQ(p->seq, seq);
    ASSERT_EQ(p->frames.size(), frames.size());
    for (std::size_t i = 0; i < frames.size(); ++i) ASSERT_EQ(p->frames[i], frames[i]) << round << "/" << i;
  }
}

TEST(UdpCodec, GarbageNeverCrashes) {
  std::mt19937_64 rng(7);
  std::size_t accepted = 0;
  for (int i = 0; i < 200000; ++i) {
    Bytes b(rng() % 160);
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    // Half the time a plausible header, so the frame parser is what gets exercised.
    if (b.size() >= 5 && (i & 1)) {
      b[0] = 2;
      b[1] = 0;
      b[3] = 0;
      b[4] = static_cast<std::uint8_t>(rng() % 6);
    }
    std::string err;
    auto p = cannelloni::decode(b, &err);
    if (p) {
      ++accepted;
      for (const Frame& f : p->frames) ASSERT_EQ(validate(f), "");
    } else {
      ASSERT_FALSE(err.empty());
    }
  }
  // Mutations of a valid packet: every single-byte corruption either parses to valid
  // frames or is rejected.
  Bytes good = cannelloni::encode(std::vector<Frame>{make_frame(0x343, "0011AABBCCDD"), fd_frame(0x10, 16, true, false)}, 3);
  for (std::size_t pos = 0; pos < good.size(); ++pos) {
    for (int v = 0; v < 256; ++v) {
      Bytes b = good;
      b[pos] = static_cast<std::uint8_t>(v);
      auto p = cannelloni::decode(b);
      if (p) {
        for (const Frame& f : p->frames) ASSERT_EQ(validate(f), "");
      }
    }
    Bytes cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(pos));
    EXPECT_FALSE(cannelloni::decode(cut));
  }
  EXPECT_GT(accepted, 0u);
}

// ---- the transport on loopback ----

TEST(UdpBus, TwoBusesExchangeFrames) {
  auto a = open_bus("udp://127.0.0.1:0");
  ASSERT_NE(port_of(*a), 0);
  auto b = open_bus("udp://127.0.0.1:0?peer=127.0.0.1:" + std::to_string(port_of(*a)) + "&name=udpb");
  EXPECT_EQ(b->uri(), "udp://" + local_of(*b) + "?peer=127.0.0.1:" + std::to_string(port_of(*a)));
  EXPECT_EQ(a->name(), "udp");
  EXPECT_EQ(b->name(), "udpb");

  std::vector<Frame> sent = {make_frame(0x343, "0011AABB"), make_frame(0x18DAF110, "DEAD", true), rtr_frame(0x123, 2),
                             fd_frame(0x200, 64, true, true)};
  for (const Frame& f : sent) b->send(f);
  for (const Frame& f : sent) {
    const std::int64_t before = a->clock().now_ns();
    auto got = receive_soon(*a);
    ASSERT_TRUE(got);
    EXPECT_GE(got->t_ns, before);  // stamped by the bus's clock on arrival
    EXPECT_EQ(got->bus.view(), "udp");
    Frame want = f;
    want.t_ns = got->t_ns;
    want.bus = "udp";
    EXPECT_EQ(*got, want);
  }
  // a learnt its peer from b's datagrams and can answer without ?peer=.
  a->send(make_frame(0x7FF, "01"));
  auto back = receive_soon(*b);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->id, 0x7FFu);
  EXPECT_EQ(back->bus.view(), "udpb");

  EXPECT_EQ(a->stats().received, 4u);
  EXPECT_EQ(a->stats().sent, 1u);
  EXPECT_EQ(b->stats().sent, 4u);
  EXPECT_EQ(a->stats().dropped, 0u);
  EXPECT_EQ(a->stats().malformed, 0u);
  // nothing else pending: a deadline already past returns at once
  EXPECT_FALSE(a->receive(a->clock().now_ns() - kOneSecondNs));
  EXPECT_FALSE(a->receive(INT64_MIN));
  b->send(make_frame(0x1, ""));
  EXPECT_TRUE(a->receive(INT64_MAX));
}

TEST(UdpBus, ExplicitPeersBothWays) {
  auto a = open_bus("udp://127.0.0.1:0");
  auto b = open_bus("udp://127.0.0.1:0?peer=" + local_of(*a));
  auto c = open_bus("udp://:0?peer=" + local_of(*b));  // empty host: loopback
  EXPECT_EQ(local_of(*c).rfind("127.0.0.1:", 0), 0u);
  c->send(make_frame(0x1, "AA"));
  auto got = receive_soon(*b);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->data[0], 0xAA);
  b->send(make_frame(0x2, "BB"));
  got = receive_soon(*a);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->id, 0x2u);
}

TEST(UdpBus, AcceptsMultiFramePacketsFromCannelloni) {
  auto a = open_bus("udp://127.0.0.1:0");
  RawSender raw;
  std::vector<Frame> frames;
  for (std::uint32_t i = 0; i < 50; ++i) frames.push_back(make_frame(0x100 + i, "0102"));
  raw.send_to(port_of(*a), cannelloni::encode(frames, 0));
  for (std::uint32_t i = 0; i < 50; ++i) {
    auto got = receive_soon(*a);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->id, 0x100 + i);
  }
  EXPECT_EQ(a->stats().received, 50u);
}

TEST(UdpBus, SequenceGapsCountAsDroppedAndGarbageAsMalformed) {
  auto a = open_bus("udp://127.0.0.1:0");
  RawSender raw;
  Frame f = make_frame(0x10, "00");
  for (std::uint8_t seq : {0, 1, 5, 6, 6 /* duplicate: not a loss */, 7}) raw.send_to(port_of(*a), encode1(f, seq));
  raw.send_to(port_of(*a), Bytes{0xDE, 0xAD, 0xBE, 0xEF});
  raw.send_to(port_of(*a), Bytes{});
  std::mt19937 rng(1);
  for (int i = 0; i < 20; ++i) {
    Bytes junk(1 + rng() % 100);
    for (auto& x : junk) x = static_cast<std::uint8_t>(rng());
    junk[0] = 0x07;  // never version 2, so always malformed
    raw.send_to(port_of(*a), junk);
  }
  raw.send_to(port_of(*a), encode1(make_frame(0x11, "01"), 8));  // sentinel after the junk
  int frames = 0;
  for (;;) {
    auto got = receive_soon(*a);
    ASSERT_TRUE(got);
    ++frames;
    if (got->id == 0x11) break;
  }
  EXPECT_EQ(frames, 7);
  EXPECT_EQ(a->stats().dropped, 3u);  // 2, 3, 4
  EXPECT_EQ(a->stats().malformed, 22u);
  // sequence numbers wrap at 255
  RawSender other;
  for (int seq : {254, 255, 0, 1}) other.send_to(port_of(*a), encode1(f, static_cast<std::uint8_t>(seq)));
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(receive_soon(*a));
  EXPECT_EQ(a->stats().dropped, 3u);
}

TEST(UdpBus, FiltersErrorFramesAndReceiveOwn) {
  auto a = open_bus("udp://127.0.0.1:0?error_frames=1");
  BusOptions own;
  own.receive_own = true;
  auto b = open_bus("udp://127.0.0.1:0?peer=" + local_of(*a), own);
  a->set_filters({parse_filter("100:700")});
  b->send(make_frame(0x200, "01"));
  b->send(error_frame());
  b->send(make_frame(0x1AB, "02"));
  auto got = receive_soon(*a);
  ASSERT_TRUE(got);
  EXPECT_TRUE(got->error);  // error frames bypass id filters when enabled
  got = receive_soon(*a);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->id, 0x1ABu);
  // receive_own: b sees its own frames, through its own filters (no error frames)
  auto own_first = b->receive(0);
  auto own_last = b->receive(0);
  ASSERT_TRUE(own_first && own_last);
  EXPECT_EQ(own_first->id, 0x200u);
  EXPECT_EQ(own_last->id, 0x1ABu);
  EXPECT_FALSE(b->receive(0));
  // without error_frames, the error frame does not come through
  auto c = open_bus("udp://127.0.0.1:0");
  auto d = open_bus("udp://127.0.0.1:0?peer=" + local_of(*c));
  d->send(error_frame());
  d->send(make_frame(0x5, ""));
  got = receive_soon(*c);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->id, 0x5u);
  EXPECT_FALSE(got->error);
}

TEST(UdpBus, SimulatedClockNeverBlocks) {
  SimClock clock(123);
  BusOptions o;
  o.clock = &clock;
  auto a = open_bus("udp://127.0.0.1:0", o);
  EXPECT_FALSE(a->receive(INT64_MAX));  // nothing there: returns at once
  auto b = open_bus("udp://127.0.0.1:0?peer=" + local_of(*a));
  b->send(make_frame(0x42, "01"));
  std::optional<Frame> got;
  // Loopback delivery is asynchronous; spin on the non-blocking receive.
  for (int i = 0; i < 100000 && !got; ++i) got = a->receive(0);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->t_ns, 123);
  EXPECT_EQ(clock.now_ns(), 123);
}

TEST(UdpBus, ErrorsAreClear) {
  auto a = open_bus("udp://127.0.0.1:0");
  try {
    a->send(make_frame(0x1, ""));
    FAIL() << "sent without a peer";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no peer"), std::string::npos) << e.what();
  }
  Frame bad;
  bad.id = 0x800;
  auto b = open_bus("udp://127.0.0.1:0?peer=" + local_of(*a));
  EXPECT_THROW(b->send(bad), std::invalid_argument);
  try {
    open_bus("udp://127.0.0.1:" + std::to_string(port_of(*a)));
    FAIL() << "bound a port twice";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot bind"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open_bus("udp://127.0.0.1:0?name=a_name_longer_than_15"), std::invalid_argument);
  EXPECT_THROW(open_bus("udp://[::1]:0"), std::invalid_argument);
}

TEST(UdpBus, FollowsAtMost64SendersAndCountsEvictions) {
  // Every source address used to add a tracking entry forever (and a scan per datagram).
  auto a = open_bus("udp://127.0.0.1:0");
  Frame f = make_frame(0x10, "00");
  std::vector<std::unique_ptr<RawSender>> senders;
  for (int i = 0; i < 70; ++i) {
    senders.push_back(std::make_unique<RawSender>());
    senders.back()->send_to(port_of(*a), encode1(f, 0));
    ASSERT_TRUE(receive_soon(*a)) << i;
  }
  EXPECT_EQ(a->stats().senders_evicted, 6u);  // senders 0-5, the least recently heard
  EXPECT_EQ(a->stats().dropped, 0u);
  // The first sender was forgotten: its next datagram starts afresh, no gap counted.
  senders[0]->send_to(port_of(*a), encode1(f, 9));
  ASSERT_TRUE(receive_soon(*a));
  EXPECT_EQ(a->stats().dropped, 0u);
  EXPECT_EQ(a->stats().senders_evicted, 7u);  // it took sender 6's place
  // A sender still followed: its gap counts.
  senders[69]->send_to(port_of(*a), encode1(f, 3));
  ASSERT_TRUE(receive_soon(*a));
  EXPECT_EQ(a->stats().dropped, 2u);
  EXPECT_EQ(a->stats().senders_evicted, 7u);
}
