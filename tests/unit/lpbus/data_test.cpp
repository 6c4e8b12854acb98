// IMU data frames: sizes, 32-bit and 16-bit decoding, units, to_sample, tick unwrapping.
#include <gtest/gtest.h>

#include "imurt/lpbus/lpbus.hpp"

namespace lp = imurt::lpbus;

TEST(LpbusData, PayloadSizes) {
  EXPECT_EQ(lp::data_payload_size({.mask = 0x11BAB, .precision32 = true}), 120u);
  EXPECT_EQ(lp::data_payload_size({.mask = lp::kValidMask, .precision32 = true}), 188u);
  EXPECT_EQ(lp::data_payload_size({.mask = lp::kValidMask, .precision32 = false}), 96u);
  EXPECT_EQ(lp::data_payload_size({.mask = 0, .precision32 = false}), 4u);
}
