#include <gtest/gtest.h>

#include <limits>
#include <optional>

#include "sail/firmware/setpoint_mux.hpp"

namespace sail::firmware {
namespace {

SetpointMuxInputs inputs(bool allowed, bool corridor, std::optional<double> vsl, bool fresh) {
  SetpointMuxInputs in;
  in.controls_allowed = allowed;
  in.measured_speed_mps = 21.0;
  in.driver_set_speed_mps = 29.0;
  in.in_corridor = corridor;
  in.vsl_speed_mps = vsl;
  in.vsl_fresh = fresh;
  return in;
}

TEST(FwMux, DefaultDoesNotCap) { EXPECT_FALSE(SetpointMuxConfig{}.cap_vsl_at_set_speed); }

TEST(FwMux, TruthTable) {
  const SetpointMux mux;
  for (const bool corridor : {false, true}) {
    for (const bool have : {false, true}) {
      for (const bool fresh : {false, true}) {
        const std::optional<double> vsl = have ? std::optional<double>(24.6) : std::nullopt;
        // Switch 1: not allowed -> the measured speed, whatever the rest says.
        const SetpointMuxOutputs off = mux.step(inputs(false, corridor, vsl, fresh));
        EXPECT_DOUBLE_EQ(off.v_gr_mps, 21.0);
        EXPECT_EQ(off.source, SetpointSource::measured);
        EXPECT_EQ(off.why, MuxReason::controls_not_allowed);
        // Switch 2.
        const SetpointMuxOutputs on = mux.step(inputs(true, corridor, vsl, fresh));
        if (corridor && have && fresh) {
          EXPECT_DOUBLE_EQ(on.v_gr_mps, 24.6);
          EXPECT_EQ(on.source, SetpointSource::vsl);
          EXPECT_EQ(on.why, MuxReason::vsl);
        } else {
          EXPECT_DOUBLE_EQ(on.v_gr_mps, 29.0);
          EXPECT_EQ(on.source, SetpointSource::driver_set);
          const MuxReason expected = !corridor ? MuxReason::outside_corridor
                                     : !have   ? MuxReason::vsl_missing
                                               : MuxReason::vsl_stale;
          EXPECT_EQ(on.why, expected) << corridor << have << fresh;
        }
      }
    }
  }
}

TEST(FwMux, FollowsVslAboveTheSetSpeedByDefault) {
  const SetpointMux mux;
  const SetpointMuxOutputs o = mux.step(inputs(true, true, 31.3, true));
  EXPECT_DOUBLE_EQ(o.v_gr_mps, 31.3);
  EXPECT_EQ(o.why, MuxReason::vsl);
}

TEST(FwMux, CapOptionLimitsVslAtTheSetSpeed) {
  const SetpointMux mux(SetpointMuxConfig{true});
  const SetpointMuxOutputs above = mux.step(inputs(true, true, 31.3, true));
  EXPECT_DOUBLE_EQ(above.v_gr_mps, 29.0);
  EXPECT_EQ(above.source, SetpointSource::vsl);
  EXPECT_EQ(above.why, MuxReason::vsl_capped);
  const SetpointMuxOutputs below = mux.step(inputs(true, true, 24.6, true));
  EXPECT_DOUBLE_EQ(below.v_gr_mps, 24.6);
  EXPECT_EQ(below.why, MuxReason::vsl);
}

TEST(FwMux, NonFiniteVslCountsAsMissing) {
  const SetpointMux mux;
  const SetpointMuxOutputs o = mux.step(inputs(true, true, std::numeric_limits<double>::quiet_NaN(), true));
  EXPECT_DOUBLE_EQ(o.v_gr_mps, 29.0);
  EXPECT_EQ(o.why, MuxReason::vsl_missing);
}

TEST(FwMux, ReasonsHaveNames) {
  EXPECT_EQ(to_string(MuxReason::vsl_stale), "vsl_stale");
  EXPECT_EQ(to_string(SetpointSource::driver_set), "driver_set");
}

}  // namespace
}  // namespace sail::firmware
