// The PCM's side of a cruise command (fitted to the recorded RAV4): road-load
// compensation, the low-speed gain, and the hold at standstill.
#include <gtest/gtest.h>

#include <cmath>

#include "sail/vehicle_model/dynamics.hpp"
#include "sail/vehicle_model/params.hpp"
#include "sail/vehicle_model/standstill_hold.hpp"

namespace sail::vehicle_model {
namespace {

VehicleParams lagless() {
  VehicleParams p = documented_estimates();
  p.actuator_dead_time_s = 0.0;
  p.brake_activation_delay_s = 0.0;
  p.powertrain_tau_s = 0.001;
  p.brake_tau_s = 0.001;
  return p;
}

// Speed after `seconds` of a constant command from v0, as the cruise's (net) or a pedal.
double speed_after(const VehicleParams& p, double v0, double cmd, double seconds, bool net) {
  DynamicsState<double> st = make_state(p, v0, cmd, 0.0, 0.0, net);
  DynamicsInput<double> in;
  in.accel_cmd = cmd;
  in.net_command = net;
  for (int k = 0; k < static_cast<int>(std::lround(seconds / 0.01)); ++k) advance(st, in, p, 0.01);
  return st.v;
}

TEST(VmPcm, ACompensatedCommandIsTheNetAcceleration) {
  const VehicleParams p = lagless();
  // A zero command holds the speed against rolling resistance and drag; a pedal of zero
  // coasts down.
  EXPECT_NEAR(speed_after(p, 25.0, 0.0, 20.0, true), 25.0, 1e-6);
  EXPECT_LT(speed_after(p, 25.0, 0.0, 20.0, false), 25.0 - 20.0 * road_load_accel(p, 20.0, 0.0));
  // +0.5 and -1.0 m/s^2 for 10 s, whatever the speed's road load.
  // (To the compensation's linearisation over each 10 ms step: 2e-5 m/s^2 at most here.)
  EXPECT_NEAR(speed_after(p, 15.0, 0.5, 10.0, true), 20.0, 3e-4);
  EXPECT_NEAR(speed_after(p, 30.0, -1.0, 10.0, true), 20.0, 3e-4);
  // Half compensation leaves half the road load: at a steady 20 m/s, -RL/2.
  VehicleParams half = p;
  half.road_load_compensation = 0.5;
  DynamicsState<double> st = make_state(half, 20.0, 0.0, 0.0, 0.0, true);
  EXPECT_NEAR(st.a, -0.5 * road_load_accel(half, 20.0, 0.0), 1e-12);
  EXPECT_NEAR(pcm_compensation(half, 20.0), 0.5 * road_load_accel(half, 20.0, 0.0), 1e-15);
}

TEST(VmPcm, TheLowSpeedGainFadesOutAtItsSpeed) {
  VehicleParams p = lagless();
  p.low_speed_gain = 0.3;
  p.low_speed_gain_fade_mps = 3.0;
  EXPECT_DOUBLE_EQ(pcm_gain(p, 0.0), 1.3);
  EXPECT_DOUBLE_EQ(pcm_gain(p, 1.5), 1.15);
  EXPECT_DOUBLE_EQ(pcm_gain(p, 3.0), 1.0);
  EXPECT_DOUBLE_EQ(pcm_gain(p, 20.0), 1.0);
  // A car at 10 m/s does what it is asked; braking at 1 m/s it does 1.3 / 1.15 times more
  // than asked, moving off from standstill too.
  EXPECT_NEAR(speed_after(p, 10.0, 0.5, 2.0, true), 11.0, 1e-4);
  const double v = speed_after(p, 0.0, 0.5, 1.0, true);  // from 0 to about 0.64 m/s
  EXPECT_GT(v, 0.5 * 1.25);
  EXPECT_LT(v, 0.5 * 1.3);
  // A pedal command is not the PCM's: no gain.
  EXPECT_NEAR(speed_after(p, 0.0, 0.5 + road_load_accel(p, 0.0, 0.0), 1.0, false), 0.5, 2e-3);
}

TEST(VmPcm, StandstillHoldsAPositiveCommandForTheReleaseDelay) {
  StandstillHold h;
  const double delay = 0.4;
  // Moving: every command passes.
  EXPECT_EQ(h.step(0.0, 5.0, 1.0, true, delay), 1.0);
  // Stopped: a negative command passes, a positive one is held at 0 until it has been
  // positive with the release for the delay.
  EXPECT_EQ(h.step(1.0, 0.0, -0.4, true, delay), -0.4);
  EXPECT_EQ(h.step(2.0, 0.0, 0.6, false, delay), 0.0);  // no RELEASE_STANDSTILL: held
  EXPECT_FALSE(h.holding());
  EXPECT_EQ(h.step(2.1, 0.0, 0.6, true, delay), 0.0);
  EXPECT_TRUE(h.holding());
  EXPECT_EQ(h.step(2.3, 0.0, 0.7, true, delay), 0.0);
  EXPECT_EQ(h.step(2.45, 0.0, 0.8, true, delay), 0.0);
  EXPECT_EQ(h.step(2.55, 0.0, 0.8, true, delay), 0.8);  // 0.4 s after 2.1
  EXPECT_FALSE(h.holding());
  // Released, the car may still be at 0 while its lags build up: nothing more is held.
  EXPECT_EQ(h.step(2.6, 0.0, 0.9, true, delay), 0.9);
  // Once it has moved and stopped again, the next move-off waits again; a request that
  // lapses restarts the wait.
  EXPECT_EQ(h.step(3.0, 1.0, -1.0, true, delay), -1.0);
  EXPECT_EQ(h.step(4.0, 0.0, 0.5, true, delay), 0.0);
  EXPECT_EQ(h.step(4.2, 0.0, -0.1, true, delay), -0.1);
  EXPECT_EQ(h.step(4.3, 0.0, 0.5, true, delay), 0.0);
  EXPECT_EQ(h.step(4.65, 0.0, 0.5, true, delay), 0.0);
  EXPECT_EQ(h.step(4.75, 0.0, 0.5, true, delay), 0.5);
  // A delay of 0 holds nothing.
  StandstillHold none;
  EXPECT_EQ(none.step(0.0, 0.0, 0.3, true, 0.0), 0.3);
}

}  // namespace
}  // namespace sail::vehicle_model
