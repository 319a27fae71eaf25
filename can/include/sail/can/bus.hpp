// Buses behind one interface, chosen by URI: socketcan:IFACE, udp://HOST:PORT?peer=HOST:PORT,
// sim:NAME.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sail/can/frame.hpp"

namespace sail::can {

class Clock;

// Kernel-style acceptance filter with exactly the semantics of struct can_filter: the
// frame's kernel id (id | CAN_EFF_FLAG if extended | CAN_RTR_FLAG if rtr) passes when
// (kernel_id & can_mask()) == (can_id() & can_mask()), or when it differs if `invert`.
// `id`/`mask` hold the 29 id bits; the flag bits may be given either through the
// booleans or as bits 31 (EFF) and 30 (RTR) of `id`/`mask`, as the kernel spells them.
// Error frames never pass through id filters (the kernel routes them by
// CAN_RAW_ERR_FILTER); see BusOptions::error_frames.
struct IdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool match_extended_flag = false;  // mask includes the EFF bit: id kind must match
  bool extended = false;             // the id kind required when match_extended_flag
  bool match_rtr_flag = false;       // mask includes the RTR bit: RTR-ness must match
  bool rtr = false;                  // the RTR-ness required when match_rtr_flag
  bool invert = false;               // CAN_INV_FILTER: pass frames that do NOT match
  bool matches(const Frame& f) const;

  // struct can_filter form (CAN_EFF_FLAG, CAN_RTR_FLAG, CAN_INV_FILTER included).
  std::uint32_t can_id() const;
  std::uint32_t can_mask() const;
  static IdFilter from_can_filter(std::uint32_t can_id, std::uint32_t can_mask);
};
// Parses candump -f syntax: "ID:MASK" (pass when id & mask == ID & mask) or "ID~MASK"
// (inverted), both hex. As in candump, an 8-digit ID (or bit 31 set) marks an extended
// id; set bit 31 (EFF) / bit 30 (RTR) in MASK to make the id kind / RTR-ness count, e.g.
// "123:C00007FF" passes only the standard data frame 0x123. Throws std::invalid_argument.
IdFilter parse_filter(std::string_view text);
// True when `f` passes `filters` (empty: all pass); error frames pass iff `error_frames`.
bool passes_filters(const std::vector<IdFilter>& filters, const Frame& f, bool error_frames);

struct BusStats {
  std::uint64_t sent = 0;
  std::uint64_t received = 0;
  std::uint64_t dropped = 0;     // lost in the transport (sim drop, UDP sequence gap)
  std::uint64_t malformed = 0;   // wire data that could not be parsed
  // Received on a real clock but stamped by the bus's clock at receive, as the kernel gave
  // no time stamp: socketcan: under qemu-user, which does not translate SO_TIMESTAMPNS.
  std::uint64_t user_stamped = 0;
  // udp: senders whose sequence tracking was given up to make room for a new one (the
  // bus follows at most 64 source addresses, forgetting the least recently heard).
  std::uint64_t senders_evicted = 0;
};

class Bus {
 public:
  virtual ~Bus() = default;
  // Sends one frame; throws std::runtime_error on a transport error and
  // std::invalid_argument for a frame that validate() rejects.
  virtual void send(const Frame& f) = 0;
  // Waits until a frame arrives or the clock reaches `deadline_ns` (the bus's clock).
  // Returns nullopt on timeout. Receive timestamps are filled in (kernel time where
  // the transport has it). With a simulated clock it never blocks.
  virtual std::optional<Frame> receive(std::int64_t deadline_ns) = 0;
  // Replaces the acceptance filters (empty: accept all).
  virtual void set_filters(const std::vector<IdFilter>& filters) = 0;
  // The name received frames carry in Frame::bus (interface, sim bus or udp name).
  virtual std::string name() const = 0;
  virtual BusStats stats() const = 0;
  virtual Clock& clock() = 0;
  // The URI this bus answers to, with resolved values (e.g. the ephemeral UDP port
  // actually bound), so it can be logged or handed to a peer.
  virtual std::string uri() const { return name(); }
};

struct BusOptions {
  bool fd = false;                 // socketcan: enable CAN_RAW_FD_FRAMES
  bool receive_own = false;        // also receive the frames this endpoint sends
  bool error_frames = false;       // receive error frames (socketcan: CAN_RAW_ERR_FILTER)
  Clock* clock = nullptr;          // the bus's clock; nullptr: RealClock::instance()
};

// Opens a bus from its URI; throws std::invalid_argument for a bad URI (message says
// which forms are accepted) and std::runtime_error when the transport cannot open.
//   socketcan:IFACE[?fd=1&receive_own=1&error_frames=1]
//   udp://HOST:PORT[?peer=HOST:PORT&name=NAME&receive_own=1&error_frames=1]
//       binds HOST:PORT (empty HOST: 127.0.0.1, PORT 0: ephemeral); sends to the peer,
//       or without one to whoever sent the last datagram. IPv4 only.
//   sim:NAME[?latency_us=N&jitter_us=N&drop=P&corrupt=P&seed=N&receive_own=1&error_frames=1]
//       the impairments belong to the bus NAME: given keys must agree with the values
//       the bus already has while any endpoint of it is open.
// Boolean query keys (0/1/true/false) are or-ed with `options`.
std::unique_ptr<Bus> open_bus(std::string_view uri, const BusOptions& options = {});

// The text listing the accepted URI forms (used in open_bus's error messages).
std::string accepted_bus_uris();

// cannelloni's UDP wire format (version 2): a 5-byte header (version, op code DATA = 0,
// sequence number, big-endian uint16 frame count), then per frame a big-endian can_id
// with the EFF/RTR/ERR flag bits, a length byte (| 0x80 for CAN FD), for FD one flags
// byte (BRS 0x01, ESI 0x02), and the payload (none for RTR frames, whose length byte is
// the requested DLC).
namespace cannelloni {
inline constexpr std::uint8_t kVersion = 2;
inline constexpr std::uint8_t kOpData = 0;
inline constexpr std::size_t kHeaderSize = 5;
inline constexpr std::uint8_t kFdLenFlag = 0x80;
inline constexpr std::uint8_t kFlagBrs = 0x01;
inline constexpr std::uint8_t kFlagEsi = 0x02;

// Encoded size of one frame (without the packet header).
std::size_t encoded_size(const Frame& f);
// Appends one DATA packet holding `frames`; throws std::invalid_argument for an invalid
// frame or more than 65535 frames.
void encode(std::span<const Frame> frames, std::uint8_t seq, std::vector<std::uint8_t>& out);
std::vector<std::uint8_t> encode(std::span<const Frame> frames, std::uint8_t seq);

struct Packet {
  std::uint8_t seq = 0;
  std::vector<Frame> frames;  // t_ns and bus left empty
};
// Parses one datagram; nullopt when it is not a well-formed DATA packet (then `*error`,
// if given, says why). Every byte must be accounted for.
std::optional<Packet> decode(std::span<const std::uint8_t> bytes, std::string* error = nullptr);
}  // namespace cannelloni

}  // namespace sail::can
