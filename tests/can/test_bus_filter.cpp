#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "sail/can/bus.hpp"

using namespace sail::can;

namespace {
Frame std_frame(std::uint32_t id, bool rtr = false) {
  Frame f;
  f.id = id;
  f.rtr = rtr;
  return f;
}
Frame ext_frame(std::uint32_t id) {
  Frame f;
  f.id = id;
  f.extended = true;
  return f;
}
std::string error_of(std::string_view text) {
  try {
    parse_filter(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}
std::string open_error(std::string_view uri) {
  try {
    open_bus(uri);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no invalid_argument";
}
}  // namespace

TEST(BusFilter, PlainIdMask) {
  IdFilter f = parse_filter("123:7FF");
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(f.mask, 0x7FFu);
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.match_extended_flag);
  EXPECT_FALSE(f.invert);
  EXPECT_EQ(f.can_id(), 0x123u);
  EXPECT_EQ(f.can_mask(), 0x7FFu);
  EXPECT_TRUE(f.matches(std_frame(0x123)));
  EXPECT_FALSE(f.matches(std_frame(0x124)));
  // Kernel semantics: without the EFF bit in the mask the id kind does not count, so a
  // 29-bit id with the same low bits passes, and so does an RTR frame.
  EXPECT_TRUE(f.matches(ext_frame(0x1F000123)));
  EXPECT_TRUE(f.matches(std_frame(0x123, true)));
}

TEST(BusFilter, FlagBitsInTheMaskMakeKindAndRtrCount) {
  IdFilter f = parse_filter("123:C00007FF");
  EXPECT_TRUE(f.match_extended_flag);
  EXPECT_TRUE(f.match_rtr_flag);
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.rtr);
  EXPECT_EQ(f.can_mask(), 0xC00007FFu);
  EXPECT_TRUE(f.matches(std_frame(0x123)));
  EXPECT_FALSE(f.matches(std_frame(0x123, true)));
  EXPECT_FALSE(f.matches(ext_frame(0x123)));
}

TEST(BusFilter, EightDigitIdIsExtended) {
  IdFilter f = parse_filter("18DAF110:1FFFFFFF");
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.id, 0x18DAF110u);
  EXPECT_EQ(f.can_id(), 0x98DAF110u);
  EXPECT_EQ(f.can_mask(), 0x1FFFFFFFu);
  EXPECT_TRUE(f.matches(ext_frame(0x18DAF110)));
  EXPECT_FALSE(f.matches(ext_frame(0x18DAF111)));

  IdFilter g = parse_filter("00000123:DFFFFFFF");  // extended only, no RTR
  EXPECT_TRUE(g.extended);
  EXPECT_TRUE(g.match_extended_flag);
  EXPECT_TRUE(g.matches(ext_frame(0x123)));
  EXPECT_FALSE(g.matches(std_frame(0x123)));
  // bit 31 in the id spells "extended" as well
  EXPECT_TRUE(parse_filter("80000123:7FF").extended);
}

TEST(BusFilter, InvertedFilter) {
  IdFilter f = parse_filter("123~7FF");
  EXPECT_TRUE(f.invert);
  EXPECT_EQ(f.can_id(), 0x20000123u);  // CAN_INV_FILTER
  EXPECT_FALSE(f.matches(std_frame(0x123)));
  EXPECT_TRUE(f.matches(std_frame(0x124)));
}

TEST(BusFilter, AcceptAllAndMaskedRanges) {
  IdFilter all = parse_filter("0:0");
  EXPECT_TRUE(all.matches(std_frame(0x7FF)));
  EXPECT_TRUE(all.matches(ext_frame(0x1FFFFFFF)));
  IdFilter tracks = parse_filter("180:7F0");  // TRACK_A 0x180-0x18F
  for (std::uint32_t id = 0x170; id < 0x1A0; ++id)
    EXPECT_EQ(tracks.matches(std_frame(id)), id >= 0x180 && id <= 0x18F) << std::hex << id;
}

TEST(BusFilter, KernelFormRoundTrip) {
  for (auto [id, mask] : {std::pair{0x123u, 0x7FFu}, {0x98DAF110u, 0x9FFFFFFFu}, {0x60000001u, 0xC0000001u}}) {
    IdFilter f = IdFilter::from_can_filter(id, mask);
    EXPECT_EQ(f.can_id(), id);
    EXPECT_EQ(f.can_mask(), mask);
  }
  // The error bit of a mask is cleared, as candump and the kernel do.
  EXPECT_EQ(IdFilter::from_can_filter(0x123, 0x200007FF).can_mask(), 0x7FFu);
  // Flag bits given in id/mask directly act like the booleans.
  IdFilter raw;
  raw.id = 0x80000123;
  raw.mask = 0x800007FF;
  EXPECT_TRUE(raw.matches(ext_frame(0x123)));
  EXPECT_FALSE(raw.matches(std_frame(0x123)));
}

TEST(BusFilter, ErrorFramesBypassIdFilters) {
  Frame err;
  err.error = true;
  err.id = 0x004;
  err.len = 8;
  EXPECT_FALSE(parse_filter("0:0").matches(err));
  EXPECT_FALSE(passes_filters({}, err, false));
  EXPECT_TRUE(passes_filters({}, err, true));
  EXPECT_TRUE(passes_filters({parse_filter("7FF:7FF")}, err, true));
  EXPECT_TRUE(passes_filters({}, std_frame(1), false));
  EXPECT_FALSE(passes_filters({parse_filter("2:7FF")}, std_frame(1), false));
  EXPECT_TRUE(passes_filters({parse_filter("2:7FF"), parse_filter("1:7FF")}, std_frame(1), false));
}

TEST(BusFilter, BadFiltersSayWhatWasExpected) {
  for (const char* bad : {"", "123", "123:", ":7FF", "12G:7FF", "123456789:7FF", "1:2:3", "123:7FFZ", "0x123:7FF"}) {
    std::string msg = error_of(bad);
    EXPECT_NE(msg.find("expected ID:MASK or ID~MASK"), std::string::npos) << bad << " -> " << msg;
    // append() rather than "'" + s: GCC 12 emits a bogus -Wrestrict for the latter.
    std::string quoted = std::string("'").append(bad).append("'");
    EXPECT_NE(msg.find(quoted), std::string::npos) << msg;
  }
  EXPECT_NE(error_of("12G:7FF").find("ID '12G'"), std::string::npos);
  EXPECT_NE(error_of("123:XYZ").find("MASK 'XYZ'"), std::string::npos);
  EXPECT_NE(error_of("#FFFFFFFF").find("error_frames"), std::string::npos);
}

TEST(BusUri, UnknownSchemeListsTheAcceptedForms) {
  for (const char* uri : {"tcp://127.0.0.1:1", "vcan0", "", "can:vcan0", "SIM:car", "udp:127.0.0.1:1"}) {
    std::string msg = open_error(uri);
    EXPECT_NE(msg.find("socketcan:IFACE"), std::string::npos) << uri << " -> " << msg;
    EXPECT_NE(msg.find("udp://HOST:PORT?peer=HOST:PORT"), std::string::npos) << msg;
    EXPECT_NE(msg.find("sim:NAME"), std::string::npos) << msg;
  }
}

TEST(BusUri, BadTransportPartsListTheAcceptedForms) {
  for (const char* uri : {"socketcan:", "socketcan:this_name_is_too_long", "udp://127.0.0.1", "udp://127.0.0.1:70000",
                          "udp://127.0.0.1:x", "udp://:0?peer=127.0.0.1", "udp://:0?peer=127.0.0.1:0", "sim:",
                          "sim:has space", "sim:a_name_longer_than_15"}) {
    std::string msg = open_error(uri);
    EXPECT_NE(msg.find("accepted forms"), std::string::npos) << uri << " -> " << msg;
  }
}

TEST(BusUri, BadQueryKeysAreNamed) {
  EXPECT_NE(open_error("socketcan:vcan0?bitrate=500000").find("unknown key 'bitrate'"), std::string::npos);
  EXPECT_NE(open_error("socketcan:vcan0?fd=maybe").find("key 'fd'"), std::string::npos);
  EXPECT_NE(open_error("udp://:0?peer=127.0.0.1:1&speed=1").find("unknown key 'speed'"), std::string::npos);
  EXPECT_NE(open_error("sim:car?latncy_us=5").find("unknown key 'latncy_us'"), std::string::npos);
  EXPECT_NE(open_error("sim:car?latncy_us=5").find("latency_us, jitter_us, drop, corrupt, seed"), std::string::npos);
  EXPECT_NE(open_error("sim:car?drop=2").find("key 'drop' must be a probability 0..1, got '2'"), std::string::npos);
  EXPECT_NE(open_error("sim:car?drop=nan").find("key 'drop'"), std::string::npos);
  EXPECT_NE(open_error("sim:car?latency_us=-1").find("key 'latency_us' must be an integer"), std::string::npos);
  EXPECT_NE(open_error("sim:car?seed=").find("key 'seed'"), std::string::npos);
  EXPECT_NE(open_error("sim:car?drop").find("'drop' is not KEY=VALUE"), std::string::npos);
  EXPECT_NE(open_error("sim:car?seed=1&seed=2").find("key 'seed' given twice"), std::string::npos);
}
