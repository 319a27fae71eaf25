#include <gtest/gtest.h>

#include "sail/can/frame.hpp"

using namespace sail::can;

TEST(Frame, ParseCansendClassic) {
  Frame f = parse_cansend("343#0011AABB");
  EXPECT_EQ(f.id, 0x343u);
  EXPECT_FALSE(f.extended);
  EXPECT_EQ(f.len, 4);
  EXPECT_EQ(f.data[3], 0xBB);
  EXPECT_EQ(to_cansend(f), "343#0011AABB");
}

TEST(Frame, ParseCansendExtendedFdRtrError) {
  Frame e = parse_cansend("1ABCDEF0#01");
  EXPECT_TRUE(e.extended);
  EXPECT_EQ(e.id, 0x1ABCDEF0u);
  Frame fd = parse_cansend("123##3" + std::string(24, 'A'));
  EXPECT_TRUE(fd.fd);
  EXPECT_TRUE(fd.brs);
  EXPECT_TRUE(fd.esi);
  EXPECT_EQ(fd.len, 12);
  EXPECT_EQ(to_cansend(fd), "123##7" + std::string(24, 'A'));  // candump writes 4|flags
  Frame r = parse_cansend("123#R5");
  EXPECT_TRUE(r.rtr);
  EXPECT_EQ(r.len, 5);
  EXPECT_EQ(to_cansend(r), "123#R5");
  Frame err = parse_cansend("20000004#0004000000000000");
  EXPECT_TRUE(err.error);
  EXPECT_EQ(err.id, 4u);
}

TEST(Frame, ParseCansendErrors) {
  EXPECT_THROW(parse_cansend("343"), std::invalid_argument);
  EXPECT_THROW(parse_cansend("34#00"), std::invalid_argument);
  EXPECT_THROW(parse_cansend("343#0G"), std::invalid_argument);
  EXPECT_THROW(parse_cansend("343#000102030405060708"), std::invalid_argument);
  try {
    parse_cansend("343#0G");
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "bad data '0G': expected pairs of hex digits, at most 8 bytes");
  }
}

TEST(Frame, Lengths) {
  EXPECT_TRUE(valid_length(8, false));
  EXPECT_FALSE(valid_length(9, false));
  EXPECT_TRUE(valid_length(12, true));
  EXPECT_FALSE(valid_length(13, true));
  EXPECT_EQ(fd_round_up(13), 16u);
  EXPECT_EQ(len_to_dlc(64), 15);
  EXPECT_EQ(dlc_to_len(9, true), 12u);
  EXPECT_EQ(dlc_to_len(9, false), 8u);
  Frame f;
  f.id = 0x800;
  EXPECT_EQ(validate(f), "11-bit id out of range: 0x800");
}
