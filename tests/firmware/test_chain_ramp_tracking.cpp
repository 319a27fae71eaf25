// The ramp while controls are not allowed: it sits on the measured speed, so engaging
// never starts from the ramp's initial value (a bug the closed loop found: the first
// control step saw no SPEED frame yet, the ramp started at 0 m/s and the car braked at
// -3.5 m/s^2 on engagement at 23 m/s).
#include <gtest/gtest.h>

#include "sail/firmware/control_chain.hpp"

namespace sail::firmware {
namespace {

TEST(FwChainRamp, DisengagedRampFollowsTheSpeedWithoutRateLimit) {
  ControlChain c;
  ChainInputs in;
  in.driver_set_speed_mps = 30.0;
  in.cruise_state = 0;  // not engaged
  in.gas_released = true;
  in.v_mps = 0.0;  // no SPEED frame yet
  c.step(in, 0.01);
  in.v_mps = 24.0;  // then the car's real speed
  const ChainOutputs o = c.step(in, 0.01);
  EXPECT_DOUBLE_EQ(o.ramp_mps, 24.0);  // not 0.015 (0 + 1.5 m/s^2 * 10 ms)
}

TEST(FwChainRamp, EngagingStartsTheRampAtTheMeasuredSpeed) {
  ControlChain c;
  ChainInputs in;
  in.driver_set_speed_mps = 30.0;
  in.gas_released = true;
  in.cruise_state = 0;
  in.v_mps = 0.0;
  c.step(in, 0.01);
  for (int k = 0; k < 100; ++k) {
    in.v_mps = 23.0 + 0.01 * k;
    c.step(in, 0.01);
  }
  in.cruise_state = 8;  // engaged: the ramp leaves the measured speed towards 30 m/s
  const ChainOutputs o = c.step(in, 0.01);
  EXPECT_NEAR(o.ramp_mps, 23.99 + 1.5 * 0.01, 1e-12);
  EXPECT_GT(o.u_nom_mps2, 0.0);
}

}  // namespace
}  // namespace sail::firmware
