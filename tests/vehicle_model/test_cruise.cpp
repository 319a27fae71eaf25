#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "sail/vehicle_model/cruise.hpp"
#include "sail/vehicle_model/params.hpp"

namespace sail::vehicle_model {
namespace {

// A current, valid ACC_CONTROL with `cmd`.
AccCommandInput fresh(double cmd = 0.0) {
  AccCommandInput a;
  a.age_s = 0.01;
  a.accel_cmd_mps2 = cmd;
  return a;
}

CruiseInputs on(double v, AccCommandInput acc = fresh()) {
  CruiseInputs in;
  in.main_switch = true;
  in.speed_mps = v;
  in.acc = acc;
  return in;
}

CruiseInputs with_set(CruiseInputs in) {
  in.buttons.set = true;
  return in;
}

// A machine engaged at v = 25 m/s.
CruiseControl engaged_at_25(CruiseConfig cfg = {}) {
  CruiseControl c(cfg);
  c.step(on(25.0), 0.01);
  const auto o = c.step(with_set(on(25.0)), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
  return c;
}

TEST(VmCruise, OffMainOnAndOffAgain) {
  CruiseControl c;
  CruiseInputs in;
  auto o = c.step(in, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::off);
  EXPECT_EQ(o.event, CruiseEvent::none);
  EXPECT_EQ(o.cruise_state, 0);
  EXPECT_FALSE(o.main_on);
  EXPECT_FALSE(o.cruise_active);
  EXPECT_FALSE(o.accel_cmd_mps2);
  o = c.step(on(20.0), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
  EXPECT_EQ(o.event, CruiseEvent::main_on);
  EXPECT_TRUE(o.main_on);
  EXPECT_EQ(o.cruise_state, 0);
  EXPECT_FALSE(o.cruise_active);
  EXPECT_FALSE(o.accel_cmd_mps2);
  o = c.step(on(20.0), 0.01);
  EXPECT_EQ(o.event, CruiseEvent::none);
  o = c.step(in, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::off);
  EXPECT_EQ(o.event, CruiseEvent::main_off);
  EXPECT_FALSE(o.main_on);
}

TEST(VmCruise, SetEngagesAtTheCurrentSpeed) {
  CruiseControl c;
  c.step(on(25.0), 0.01);
  auto o = c.step(with_set(on(25.0, fresh(0.7))), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
  EXPECT_EQ(o.event, CruiseEvent::engaged);
  EXPECT_EQ(o.cruise_state, kCruiseStateEngaged);
  EXPECT_EQ(o.cruise_state, 8);
  EXPECT_TRUE(o.cruise_active);
  EXPECT_TRUE(o.main_on);
  EXPECT_FALSE(o.acc_faulted);
  EXPECT_TRUE(o.gas_released);
  EXPECT_EQ(o.set_speed_mps, 25.0);
  EXPECT_EQ(o.set_speed_kph, 90);
  ASSERT_TRUE(o.accel_cmd_mps2);
  EXPECT_EQ(*o.accel_cmd_mps2, 0.7);
  // The command follows ACC_CONTROL.
  o = c.step(on(25.0, fresh(-1.25)), 0.01);
  EXPECT_EQ(*o.accel_cmd_mps2, -1.25);
  EXPECT_EQ(o.event, CruiseEvent::none);
}

TEST(VmCruise, SetAndMainOnInTheSameStep) {
  CruiseControl c;
  const auto o = c.step(with_set(on(12.0)), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
  EXPECT_EQ(o.set_speed_mps, 12.0);
}

TEST(VmCruise, SetNeedsTheMinimumSpeedAndNoBrake) {
  CruiseConfig cfg;
  cfg.min_engage_speed_mps = 8.0;
  CruiseControl c(cfg);
  c.step(on(5.0), 0.01);
  auto o = c.step(with_set(on(7.99)), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
  EXPECT_EQ(o.event, CruiseEvent::none);
  auto braking = with_set(on(20.0));
  braking.brake_pressed = true;
  o = c.step(braking, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
  o = c.step(with_set(on(8.0)), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
  EXPECT_EQ(o.set_speed_mps, 8.0);
  // The default (openpilot: the RAV4 TSS2 is stop-and-go) engages at any speed.
  CruiseControl d;
  o = d.step(with_set(on(0.0)), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
}

TEST(VmCruise, CancelDisengagesAndResumeReturnsToTheSetSpeed) {
  auto c = engaged_at_25();
  auto in = on(24.0);
  in.buttons.cancel = true;
  auto o = c.step(in, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
  EXPECT_EQ(o.event, CruiseEvent::cancelled);
  EXPECT_EQ(o.cruise_state, 0);
  EXPECT_FALSE(o.accel_cmd_mps2);
  EXPECT_EQ(o.set_speed_mps, 25.0);  // kept for RESUME
  auto res = on(20.0, fresh(0.3));
  res.buttons.resume = true;
  o = c.step(res, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
  EXPECT_EQ(o.event, CruiseEvent::resumed);
  EXPECT_EQ(o.set_speed_mps, 25.0);  // the previous set speed, not the current speed
  EXPECT_EQ(*o.accel_cmd_mps2, 0.3);
}

TEST(VmCruise, ResumeWithoutASetSpeedDoesNothing) {
  CruiseControl c;
  c.step(on(20.0), 0.01);
  auto res = on(20.0);
  res.buttons.resume = true;
  const auto o = c.step(res, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
  EXPECT_EQ(o.set_speed_mps, 0.0);
}

TEST(VmCruise, BrakePressDisengages) {
  auto c = engaged_at_25();
  auto in = on(25.0);
  in.brake_pressed = true;
  auto o = c.step(in, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
  EXPECT_EQ(o.event, CruiseEvent::braked);
  EXPECT_FALSE(o.cruise_active);
  EXPECT_FALSE(o.accel_cmd_mps2);
  // Resume is refused while the brake is held, accepted after.
  in.buttons.resume = true;
  o = c.step(in, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
  in.brake_pressed = false;
  o = c.step(in, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
}

TEST(VmCruise, CancelRequestOnAccControlDisengages) {
  auto c = engaged_at_25();
  auto acc = fresh();
  acc.cancel_request = true;
  acc.age_s = 1.5;  // stale: ignored (and the timeout faults first, so use a live machine)
  auto stale = engaged_at_25();
  auto o = stale.step(on(25.0, acc), 0.01);
  EXPECT_NE(o.event, CruiseEvent::cancel_request);
  acc.age_s = 0.02;
  o = c.step(on(25.0, acc), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
  EXPECT_EQ(o.event, CruiseEvent::cancel_request);
}

TEST(VmCruise, GasPressOverridesWithoutDisengaging) {
  auto c = engaged_at_25();
  auto in = on(25.0, fresh(-2.0));
  in.gas_pressed = true;
  auto o = c.step(in, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
  EXPECT_EQ(o.cruise_state, 8);
  EXPECT_TRUE(o.cruise_active);
  EXPECT_FALSE(o.gas_released);  // GAS_RELEASED 0
  EXPECT_FALSE(o.accel_cmd_mps2);  // the command is not applied
  in.gas_pressed = false;
  o = c.step(in, 0.01);
  EXPECT_TRUE(o.gas_released);
  ASSERT_TRUE(o.accel_cmd_mps2);
  EXPECT_EQ(*o.accel_cmd_mps2, -2.0);
  // GAS_RELEASED reflects the pedal outside engagement too.
  CruiseControl off;
  CruiseInputs g;
  g.gas_pressed = true;
  EXPECT_FALSE(off.step(g, 0.01).gas_released);
}

TEST(VmCruise, SetWhileEngagedResetsTheSetSpeed) {
  auto c = engaged_at_25();
  const auto o = c.step(with_set(on(27.5)), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
  EXPECT_EQ(o.event, CruiseEvent::set_speed);
  EXPECT_EQ(o.set_speed_mps, 27.5);
  EXPECT_EQ(o.set_speed_kph, 99);
}

TEST(VmCruise, MainOffWhileEngagedTurnsOffAndForgetsTheSetSpeed) {
  auto c = engaged_at_25();
  CruiseInputs in;
  in.speed_mps = 25.0;
  auto o = c.step(in, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::off);
  EXPECT_EQ(o.event, CruiseEvent::main_off);
  EXPECT_EQ(o.set_speed_mps, 0.0);
  auto res = on(25.0);
  res.buttons.resume = true;
  o = c.step(res, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
}

TEST(VmCruise, AccControlTimeoutByFrameAge) {
  auto c = engaged_at_25();
  // Engaged for a while with frames.
  for (int i = 0; i < 300; ++i) {
    ASSERT_EQ(c.step(on(25.0, fresh(0.1)), 0.01).mode, CruiseMode::engaged);
  }
  auto acc = fresh(0.1);
  acc.age_s = 0.999;
  auto o = c.step(on(25.0, acc), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
  ASSERT_TRUE(o.accel_cmd_mps2);
  EXPECT_EQ(*o.accel_cmd_mps2, 0.1);  // the last command holds until the timeout
  EXPECT_EQ(o.fault, CruiseFault::none);
  EXPECT_EQ(o.fault_reason, "");
  acc.age_s = 1.0;
  o = c.step(on(25.0, acc), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::faulted);
  EXPECT_EQ(o.event, CruiseEvent::faulted);
  EXPECT_EQ(o.fault, CruiseFault::acc_control_missing);
  EXPECT_EQ(o.fault_reason, "ACC_CONTROL missing for 1.0 s");
  EXPECT_TRUE(o.acc_faulted);
  EXPECT_FALSE(o.main_on);
  EXPECT_FALSE(o.cruise_active);
  EXPECT_EQ(o.cruise_state, 0);
  EXPECT_FALSE(o.accel_cmd_mps2);
}

TEST(VmCruise, AccControlTimeoutCountsFromEngagement) {
  // No controller on the bus at all: engaged for 0.999 s is fine, 1.0 s faults; 1 ms
  // steps add up to exactly the timeout despite rounding.
  CruiseControl c;
  c.step(on(25.0, AccCommandInput{}), 0.001);
  auto o = c.step(with_set(on(25.0, AccCommandInput{})), 0.001);
  ASSERT_EQ(o.mode, CruiseMode::engaged);
  ASSERT_TRUE(o.accel_cmd_mps2);
  EXPECT_EQ(*o.accel_cmd_mps2, 0.0);  // no current frame: zero
  for (int i = 1; i <= 999; ++i) {
    o = c.step(on(25.0, AccCommandInput{}), 0.001);
    ASSERT_EQ(o.mode, CruiseMode::engaged) << i << " ms";
  }
  o = c.step(on(25.0, AccCommandInput{}), 0.001);
  EXPECT_EQ(o.mode, CruiseMode::faulted);
  EXPECT_EQ(o.fault_reason, "ACC_CONTROL missing for 1.0 s");
  // A frame that went quiet before engagement: counted from the engagement.
  CruiseControl d;
  auto quiet = fresh();
  quiet.age_s = 0.5;
  d.step(on(25.0, quiet), 0.01);
  o = d.step(with_set(on(25.0, quiet)), 0.01);
  ASSERT_EQ(o.mode, CruiseMode::engaged);
  quiet.age_s = 1.4;
  o = d.step(on(25.0, quiet), 0.9);
  EXPECT_EQ(o.mode, CruiseMode::engaged);  // engaged 0.9 s
  quiet.age_s = 1.5;
  o = d.step(on(25.0, quiet), 0.1);
  EXPECT_EQ(o.mode, CruiseMode::faulted);  // engaged 1.0 s without a frame
}

TEST(VmCruise, NoTimeoutWhenNotEngaged) {
  CruiseControl c;
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(c.step(on(25.0, AccCommandInput{}), 0.01).mode, CruiseMode::main_on);
  }
}

TEST(VmCruise, AccelCmdOutOfRangeFaults) {
  for (double bad : {2.6, 2.001, -3.6, -10.0}) {
    auto c = engaged_at_25();
    const auto o = c.step(on(25.0, fresh(bad)), 0.01);
    EXPECT_EQ(o.mode, CruiseMode::faulted) << bad;
    EXPECT_EQ(o.fault, CruiseFault::accel_cmd_out_of_range);
    EXPECT_FALSE(o.accel_cmd_mps2);
  }
  auto c = engaged_at_25();
  EXPECT_EQ(c.step(on(25.0, fresh(2.6)), 0.01).fault_reason, "ACCEL_CMD 2.6 out of range -3.5..2.0");
  auto d = engaged_at_25();
  EXPECT_EQ(d.step(on(25.0, fresh(-3.6)), 0.01).fault_reason, "ACCEL_CMD -3.6 out of range -3.5..2.0");
  // The limits themselves are in range.
  auto e = engaged_at_25();
  EXPECT_EQ(e.step(on(25.0, fresh(2.0)), 0.01).mode, CruiseMode::engaged);
  EXPECT_EQ(e.step(on(25.0, fresh(-3.5)), 0.01).mode, CruiseMode::engaged);
  // Also with main on but not engaged.
  CruiseControl f;
  f.step(on(25.0), 0.01);
  EXPECT_EQ(f.step(on(25.0, fresh(2.6)), 0.01).mode, CruiseMode::faulted);
  // A stale frame's value does not fault.
  CruiseControl g;
  auto stale = fresh(2.6);
  stale.age_s = 3.0;
  EXPECT_EQ(g.step(on(25.0, stale), 0.01).mode, CruiseMode::main_on);
}

TEST(VmCruise, BadChecksumFaults) {
  auto c = engaged_at_25();
  auto acc = fresh(0.5);
  acc.checksum_ok = false;
  auto o = c.step(on(25.0, acc), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::faulted);
  EXPECT_EQ(o.fault, CruiseFault::bad_checksum);
  EXPECT_EQ(o.fault_reason, "bad checksum on ACC_CONTROL");
  CruiseControl m;
  m.step(on(25.0), 0.01);
  EXPECT_EQ(m.step(on(25.0, acc), 0.01).fault_reason, "bad checksum on ACC_CONTROL");
  // Off: nothing to fault.
  CruiseControl off;
  CruiseInputs in;
  in.acc = acc;
  EXPECT_EQ(off.step(in, 0.01).mode, CruiseMode::off);
}

TEST(VmCruise, FaultLatchesUntilMainOffAndOn) {
  auto c = engaged_at_25();
  auto bad = fresh();
  bad.checksum_ok = false;
  c.step(on(25.0, bad), 0.01);
  for (int i = 0; i < 100; ++i) {
    auto in = with_set(on(25.0));
    in.buttons.resume = i % 2 == 0;
    const auto o = c.step(in, 0.01);
    ASSERT_EQ(o.mode, CruiseMode::faulted);
    ASSERT_EQ(o.fault_reason, "bad checksum on ACC_CONTROL");
    ASSERT_FALSE(o.accel_cmd_mps2);
  }
  CruiseInputs off;
  auto o = c.step(off, 0.01);
  EXPECT_EQ(o.mode, CruiseMode::off);
  EXPECT_EQ(o.fault, CruiseFault::none);
  EXPECT_EQ(o.fault_reason, "");
  EXPECT_FALSE(o.acc_faulted);
  o = c.step(on(25.0), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::main_on);
  o = c.step(with_set(on(25.0)), 0.01);
  EXPECT_EQ(o.mode, CruiseMode::engaged);
}

TEST(VmCruise, InputFromTheAccControlReader) {
  AccControlStatus st;
  auto in = acc_command_input(st, 5'000'000'000, 0);
  EXPECT_TRUE(std::isinf(in.age_s));
  EXPECT_TRUE(in.checksum_ok);
  st.last_valid_ns = 4'250'000'000;
  st.accel_cmd_mps2 = -1.5;
  st.cancel_request = true;
  st.bad_checksum = 3;
  in = acc_command_input(st, 5'000'000'000, 2);
  EXPECT_DOUBLE_EQ(in.age_s, 0.75);
  EXPECT_EQ(in.accel_cmd_mps2, -1.5);
  EXPECT_TRUE(in.cancel_request);
  EXPECT_FALSE(in.checksum_ok);  // one more bad frame since the last step
  EXPECT_TRUE(acc_command_input(st, 5'000'000'000, 3).checksum_ok);
}

TEST(VmCruise, ConfigFromParams) {
  const auto cfg = CruiseConfig::from(default_params());
  EXPECT_EQ(cfg.accel_cmd_min_mps2, -3.5);
  EXPECT_EQ(cfg.accel_cmd_max_mps2, 2.0);
  EXPECT_EQ(cfg.acc_control_timeout_s, 1.0);
  EXPECT_EQ(cfg.min_engage_speed_mps, 0.0);
  CruiseConfig two;
  two.acc_control_timeout_s = 2.5;
  auto c = engaged_at_25(two);
  for (int i = 0; i < 300; ++i) c.step(on(25.0), 0.01);
  auto acc = fresh();
  acc.age_s = 2.499;
  EXPECT_EQ(c.step(on(25.0, acc), 0.01).mode, CruiseMode::engaged);
  acc.age_s = 2.5;
  EXPECT_EQ(c.step(on(25.0, acc), 0.01).fault_reason, "ACC_CONTROL missing for 2.5 s");
  EXPECT_EQ(to_string(CruiseMode::engaged), "engaged");
  EXPECT_EQ(to_string(CruiseFault::bad_checksum), "bad_checksum");
  EXPECT_EQ(to_string(CruiseEvent::braked), "braked");
}

TEST(VmCruise, OutputsStayConsistentUnderRandomInputs) {
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    std::mt19937_64 rng(seed);
    auto coin = [&](int one_in) { return rng() % static_cast<std::uint64_t>(one_in) == 0; };
    CruiseControl c;
    bool main = false;
    for (int k = 0; k < 2000; ++k) {
      if (coin(200)) main = !main;
      CruiseInputs in;
      in.main_switch = main;
      in.buttons.set = coin(50);
      in.buttons.resume = coin(50);
      in.buttons.cancel = coin(150);
      in.brake_pressed = coin(100);
      in.gas_pressed = coin(20);
      in.speed_mps = static_cast<double>(rng() % 4000) / 100.0;
      in.acc.age_s = coin(300) ? 1.2 : 0.01 * static_cast<double>(rng() % 50);
      in.acc.accel_cmd_mps2 = coin(500) ? 2.5 : -3.5 + 5.5 * static_cast<double>(rng() % 1000) / 999.0;
      in.acc.checksum_ok = !coin(1000);
      in.acc.cancel_request = coin(300);
      const auto o = c.step(in, 0.01);
      const bool engaged = o.mode == CruiseMode::engaged;
      ASSERT_EQ(o.cruise_state == 8, engaged);
      ASSERT_EQ(o.cruise_active, engaged);
      ASSERT_EQ(o.main_on, o.mode == CruiseMode::main_on || engaged);
      ASSERT_EQ(o.acc_faulted, o.mode == CruiseMode::faulted);
      ASSERT_EQ(o.fault_reason.empty(), o.mode != CruiseMode::faulted);
      ASSERT_EQ(o.gas_released, !in.gas_pressed);
      ASSERT_EQ(o.accel_cmd_mps2.has_value(), engaged && !in.gas_pressed);
      if (o.accel_cmd_mps2) {
        ASSERT_GE(*o.accel_cmd_mps2, -3.5);
        ASSERT_LE(*o.accel_cmd_mps2, 2.0);
      }
      if (!main) {
        ASSERT_EQ(o.mode, CruiseMode::off);
      }
    }
  }
}

}  // namespace
}  // namespace sail::vehicle_model
