#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "fw_test_util.hpp"
#include "sail/can/integrity.hpp"
#include "sail/can/dbc.hpp"
#include "sail/firmware/embedded.hpp"
#include "sail/firmware/firmware.hpp"

namespace sail::firmware {
namespace {

using test::kMs;
using test::kS;

// A lockstep harness: the scripted car, a GPS on the westbound centre line at the car's
// speed, a VSL server answering at once with `vsl_body` (or a status), and the firmware
// stepped every 10 ms (or at its deadlines).
struct Harness {
  FirmwareConfig cfg;
  std::unique_ptr<Firmware> fw;
  test::ScriptedCar car;
  double mm = 60.60;
  bool gps_on = true;
  std::function<VslResponse(std::int64_t id)> vsl = [this](std::int64_t id) {
    return VslResponse{id, 200, vsl_body, {}, false};
  };
  std::string vsl_body = R"({"gantries":[{"id":74,"posted_mph":45},{"id":53,"posted_mph":50}]})";
  std::vector<can::Frame> acc, tel;
  std::vector<Telemetry> lines;
  std::vector<std::string> log;
  std::vector<double> ramps;
  std::int64_t t = 0, next_gps = 0;

  explicit Harness(FirmwareConfig c = {}) : cfg(std::move(c)), fw(std::make_unique<Firmware>(cfg)) {}

  void advance_to(std::int64_t t_new, bool at_deadlines = false) {
    FirmwareOutputs out;
    while (t < t_new) {
      std::int64_t next = t + 10 * kMs;
      if (at_deadlines) next = std::min(next, std::max(fw->next_deadline_ns(), t + 1));
      const double dt = static_cast<double>(next - t) * 1e-9;
      t = next;
      mm -= car.v_mps * dt / kMetresPerMile;
      for (const auto& f : car.frames_until(t)) fw->on_frame(f, f.t_ns);
      if (gps_on && t >= next_gps) {
        const LatLon p = fw->corridor().point_at(mm);
        fw->on_nmea(test::rmc(p.lat_deg, p.lon_deg), t);
        fw->on_nmea(test::gga(p.lat_deg, p.lon_deg), t);
        next_gps += 100 * kMs;
      }
      fw->step(t, out);
      for (const auto& f : out.frames) (f.id == 0x343 ? acc : tel).push_back(f);
      if (out.telemetry) lines.push_back(*out.telemetry);
      for (auto& l : out.log) log.push_back(l);
      ramps.push_back(fw->chain().ramp_mps);
      if (out.fetch) fw->on_vsl_response(vsl(out.fetch->id), t);
    }
  }
};

TEST(FwFirmware, AccControlAt30HzWithChecksumAndFixedFields) {
  Harness h;
  h.advance_to(10 * kS);
  // 10 s at 30 Hz from t = 10 ms: 300 frames (the first step sends the first).
  ASSERT_EQ(h.acc.size(), 300u);
  for (std::size_t i = 0; i < h.acc.size(); ++i) {
    const can::Frame& f = h.acc[i];
    EXPECT_EQ(f.len, 8);
    EXPECT_EQ(f.data[7], can::toyota_checksum(f)) << i;
    const auto v = test::decode(f);
    EXPECT_EQ(v.at("PERMIT_BRAKING"), 1.0);
    EXPECT_EQ(v.at("RELEASE_STANDSTILL"), 1.0);
    EXPECT_EQ(v.at("ACC_TYPE"), 1.0);
    EXPECT_EQ(v.at("MINI_CAR"), 1.0);
    EXPECT_EQ(v.at("ACC_MALFUNCTION"), 0.0);
    EXPECT_EQ(v.at("CANCEL_REQ"), 0.0);
    if (i > 0) {
      const std::int64_t period = f.t_ns - h.acc[i - 1].t_ns;
      EXPECT_TRUE(period == 30 * kMs || period == 40 * kMs) << period;  // the 10 ms grid
    }
  }
  const double mean = static_cast<double>(h.acc.back().t_ns - h.acc.front().t_ns) / (h.acc.size() - 1);
  EXPECT_NEAR(mean, 1e9 / 30.0, 1e9 / 30.0 * 0.001);
  EXPECT_EQ(h.fw->counters().acc_frames, 300u);
}

TEST(FwFirmware, AccelCmdAltIsZeroAsLibpandaOrACopyOfTheCommand) {
  for (const auto mode : {FirmwareConfig::AccelCmdAlt::zero, FirmwareConfig::AccelCmdAlt::accel_cmd}) {
    FirmwareConfig cfg;
    cfg.accel_cmd_alt = mode;
    Harness h(cfg);
    h.car.set_speed_kph = 120;
    h.mm = 75.0;  // outside the corridor: the driver's set speed, above v, so it accelerates
    h.advance_to(4 * kS);
    const auto v = test::decode(h.acc.back());
    ASSERT_GT(v.at("ACCEL_CMD"), 0.1);
    if (mode == FirmwareConfig::AccelCmdAlt::zero) EXPECT_EQ(v.at("ACCEL_CMD_ALT"), 0.0);
    else EXPECT_NEAR(v.at("ACCEL_CMD_ALT"), v.at("ACCEL_CMD"), 0.025);  // its 0.05 m/s^2 steps
  }
}

TEST(FwFirmware, SteppingAtTheDeadlinesGivesTheExactGrid) {
  Harness h;
  h.advance_to(3 * kS, /*at_deadlines=*/true);
  ASSERT_GT(h.acc.size(), 80u);
  for (std::size_t i = 1; i < h.acc.size(); ++i) {
    const std::int64_t period = h.acc[i].t_ns - h.acc[i - 1].t_ns;
    EXPECT_NEAR(static_cast<double>(period), 1e9 / 30.0, 1.0) << i;
  }
}

TEST(FwFirmware, ZeroForOneSecondAfterEngagingThenCommands) {
  Harness h;
  h.car.cruise_state = 0;
  h.advance_to(2 * kS);
  for (const auto& f : h.acc) EXPECT_EQ(test::decode(f).at("ACCEL_CMD"), 0.0);
  EXPECT_EQ(h.fw->chain().why, EngagementReason::cruise_not_engaged);
  h.car.cruise_state = 8;
  h.car.set_speed_kph = 120;  // the driver's set speed, above v: the P controller accelerates
  h.acc.clear();
  h.mm = 75.0;                // outside the corridor: the driver's set speed
  h.advance_to(2 * kS + 990 * kMs);
  for (const auto& f : h.acc) EXPECT_EQ(test::decode(f).at("ACCEL_CMD"), 0.0);
  h.advance_to(4 * kS);
  EXPECT_EQ(h.fw->chain().why, EngagementReason::active);
  EXPECT_EQ(h.fw->chain().mux_why, MuxReason::outside_corridor);
  EXPECT_GT(test::decode(h.acc.back()).at("ACCEL_CMD"), 0.1);
}

TEST(FwFirmware, FollowsThePostedSpeedInTheCorridor) {
  Harness h;
  h.advance_to(12 * kS);
  // From mm 60.60 at 25 m/s, gantry 74 (60.13) is relevant from mm 60.28 (after ~21 s).
  EXPECT_EQ(h.fw->gps().gantry_id, 0);
  EXPECT_EQ(h.fw->gps().why, Gps2VslReason::approaching);
  EXPECT_EQ(h.fw->chain().mux_why, MuxReason::vsl_missing);
  h.advance_to(25 * kS);
  EXPECT_EQ(h.fw->gps().gantry_id, 74);
  EXPECT_TRUE(h.fw->posted().fresh);
  EXPECT_EQ(h.fw->chain().source, SetpointSource::vsl);
  EXPECT_NEAR(h.fw->chain().v_gr_mps, 45 * 0.44704, 1e-9);
  EXPECT_LT(h.fw->chain().u_cmd_mps2, 0.0);  // 25 m/s towards 20.1 m/s: slowing
  const Telemetry& last = h.lines.back();
  EXPECT_EQ(last.mode, static_cast<int>(FirmwareMode::vsl));
  EXPECT_EQ(last.gantry, 74);
  EXPECT_EQ(last.why, "active vsl fresh");
  // The ramp falls at 2 m/s per s at most, never jumps.
  for (std::size_t i = 1; i < h.ramps.size(); ++i) EXPECT_LE(std::abs(h.ramps[i] - h.ramps[i - 1]), 2.0 * 0.01 + 1e-9) << i;
}

TEST(FwFirmware, BadFramesAreIgnoredAndCounted) {
  Harness h;
  h.advance_to(1 * kS);
  const double v = h.fw->telemetry(h.t).v;
  EXPECT_NEAR(v, 25.0, 0.01);
  can::Frame bad = test::car_frame("SPEED", {{"SPEED", 10.0}});
  bad.data[7] ^= 0x55;
  h.fw->on_frame(bad, h.t);
  can::Frame shorter = test::car_frame("SPEED", {{"SPEED", 10.0}});
  shorter.len = 7;
  h.fw->on_frame(shorter, h.t);
  can::Frame other = test::car_frame("GAS_PEDAL", {{"GAS_PEDAL", 10.0}});
  h.fw->on_frame(other, h.t);
  EXPECT_EQ(h.fw->counters().bad_checksum, 1u);
  EXPECT_EQ(h.fw->counters().bad_length, 1u);
  EXPECT_EQ(h.fw->counters().frames_other, 1u);
  EXPECT_NEAR(h.fw->telemetry(h.t).v, 25.0, 0.01);  // the bad frames changed nothing
  h.fw->on_nmea("$GPRMC,garbage*00", h.t);
  h.fw->on_nmea("\x01\x02garbage", h.t);
  EXPECT_EQ(h.fw->counters().nmea_bad_checksum, 1u);
  EXPECT_EQ(h.fw->counters().nmea_malformed, 1u);
}

TEST(FwFirmware, StaleInputsZeroTheCommand) {
  Harness h;
  h.mm = 75.0;
  h.car.set_speed_kph = 120;
  h.advance_to(3 * kS);
  EXPECT_EQ(h.fw->chain().why, EngagementReason::active);
  // SPEED stops: stale after 10 cycles (200 ms).
  h.car.next_speed = 1000 * kS;
  h.advance_to(3 * kS + 190 * kMs);
  EXPECT_EQ(h.fw->chain().why, EngagementReason::active);
  h.advance_to(3 * kS + 220 * kMs);
  EXPECT_EQ(h.fw->chain().why, EngagementReason::stale_speed);
  EXPECT_EQ(test::decode(h.acc.back()).at("ACCEL_CMD"), 0.0);
}

TEST(FwFirmware, VslFailuresFallBackWithoutJumps) {
  FirmwareConfig cfg;
  Harness h(cfg);
  h.car.set_speed_kph = 100;
  h.advance_to(25 * kS);
  ASSERT_EQ(h.fw->chain().mux_why, MuxReason::vsl);
  int status = 500;
  h.vsl = [&](std::int64_t id) { return VslResponse{id, status, "oops", {}, false}; };
  // Gantry 74 became relevant at ~20.6 s; fetches follow every 5 s.
  h.advance_to(34 * kS);  // two failed fetches (~25.6 s and ~30.6 s): still following
  EXPECT_EQ(h.fw->chain().mux_why, MuxReason::vsl);
  h.advance_to(37 * kS);  // the third (~35.6 s): stale, the driver's set speed
  EXPECT_EQ(h.fw->posted().status, VslStatus::fetch_failures);
  EXPECT_EQ(h.fw->chain().mux_why, MuxReason::vsl_stale);
  EXPECT_EQ(h.fw->counters().vsl_http_errors, 3u);
  bool logged = false;
  for (const auto& l : h.log) logged |= l.find("VSL stale: 3 failed fetches in a row (last: HTTP 500)") != std::string::npos;
  EXPECT_TRUE(logged);
  // Malformed and truncated bodies count as failures too; then the server is back.
  h.vsl = [&](std::int64_t id) { return VslResponse{id, 200, R"({"gantries":[{"id":74,"posted)", {}, false}; };
  h.advance_to(42 * kS);
  EXPECT_EQ(h.fw->counters().vsl_parse_errors, 1u);
  h.vsl = [&](std::int64_t id) { return VslResponse{id, 200, h.vsl_body, {}, false}; };
  h.advance_to(46 * kS);
  EXPECT_EQ(h.fw->chain().mux_why, MuxReason::vsl);
  for (std::size_t i = 1; i < h.ramps.size(); ++i)
    EXPECT_LE(std::abs(h.ramps[i] - h.ramps[i - 1]), 2.0 * 0.01 + 1e-9) << "setpoint jump at step " << i;
}

TEST(FwFirmware, GpsLostLeavesVslMode) {
  Harness h;
  h.advance_to(25 * kS);
  ASSERT_EQ(h.fw->chain().mux_why, MuxReason::vsl);
  h.gps_on = false;
  h.advance_to(26 * kS + 900 * kMs);
  EXPECT_EQ(h.fw->chain().mux_why, MuxReason::vsl);
  h.advance_to(27 * kS + 200 * kMs);
  EXPECT_EQ(h.fw->chain().mux_why, MuxReason::outside_corridor);
  EXPECT_EQ(h.fw->counters().gps_lost, 1u);
  EXPECT_EQ(h.lines.back().why_vsl, VslStatus::gps_lost);
  int lost_lines = 0;
  for (const auto& l : h.log) lost_lines += l.find("GPS lost: no fix for 2 s, leaving VSL mode") != std::string::npos;
  EXPECT_EQ(lost_lines, 1);  // once per episode
}

TEST(FwFirmware, TelemetryFramesCarryTheState) {
  Harness h;
  h.car.lead_distance_m = 40;
  h.car.track_long_m = 40.2;
  h.car.track_rel_mps = -1.5;
  h.car.track_valid = true;
  h.advance_to(25 * kS);
  ASSERT_GE(h.tel.size(), 3u * 249);
  const can::Codec& tc = telemetry_codec();
  const can::Frame* state = nullptr;
  const can::Frame* speed = nullptr;
  const can::Frame* accel = nullptr;
  for (const auto& f : h.tel) {
    EXPECT_EQ(f.data[7], can::toyota_checksum(f));
    if (f.id == kTelemetryStateId) state = &f;
    if (f.id == kTelemetrySpeedId) speed = &f;
    if (f.id == kTelemetryAccelId) accel = &f;
  }
  ASSERT_TRUE(state && speed && accel);
  const Telemetry& m = h.lines.back();
  const auto s = test::decode(*state, tc);
  EXPECT_EQ(s.at("MODE"), m.mode);
  EXPECT_EQ(s.at("GANTRY_ID"), 74);
  EXPECT_EQ(s.at("CONTROLS_ALLOWED"), 1);
  EXPECT_EQ(s.at("IN_CORRIDOR"), 1);
  EXPECT_EQ(s.at("LEAD_PRESENT"), 1);
  EXPECT_EQ(s.at("POSTED_MPH"), 45);
  EXPECT_EQ(s.at("DIRECTION"), 1);
  EXPECT_NEAR(s.at("MILE_MARKER"), m.mile_marker, 0.006);
  const auto v = test::decode(*speed, tc);
  EXPECT_NEAR(v.at("V"), 25.0, 0.006);
  EXPECT_NEAR(v.at("V_GR"), m.v_gr, 0.006);
  EXPECT_NEAR(v.at("RAMP"), m.ramp, 0.006);
  EXPECT_NEAR(v.at("LEAD_SPEED"), 23.5, 0.006);
  const auto a = test::decode(*accel, tc);
  EXPECT_NEAR(a.at("U_CMD"), m.u_cmd, 0.0006);
  EXPECT_NEAR(a.at("U_NOM"), m.u_nom, 0.0006);
  EXPECT_NEAR(a.at("U_SAFE"), m.u_safe, 0.0006);
  EXPECT_NEAR(a.at("LEAD_GAP"), 40.0, 0.07);
  // Without telemetry.can the bus carries ACC_CONTROL only.
  FirmwareConfig quiet;
  quiet.telemetry_can = false;
  Harness q(quiet);
  q.advance_to(2 * kS);
  EXPECT_TRUE(q.tel.empty());
  EXPECT_FALSE(q.lines.empty());
}

TEST(FwFirmware, CancelAndShutdownFrames) {
  Harness h;
  h.mm = 75.0;
  h.advance_to(3 * kS);
  h.fw->request_cancel();
  h.advance_to(3 * kS + 100 * kMs);
  auto v = test::decode(h.acc.back());
  EXPECT_EQ(v.at("CANCEL_REQ"), 1.0);
  EXPECT_EQ(v.at("ACCEL_CMD"), 0.0);
  h.advance_to(6 * kS + 200 * kMs);  // held 3 s, then released
  EXPECT_EQ(test::decode(h.acc.back()).at("CANCEL_REQ"), 0.0);
  const can::Frame s = h.fw->shutdown_frame(h.t);
  v = test::decode(s);
  EXPECT_EQ(v.at("CANCEL_REQ"), 1.0);
  EXPECT_EQ(v.at("ACCEL_CMD"), 0.0);
  EXPECT_EQ(s.data[7], can::toyota_checksum(s));
}

TEST(FwFirmware, UnexpectedResponsesAreCounted) {
  Harness h;
  h.fw->on_vsl_response(VslResponse{99, 200, "{}", {}, false}, 0);
  EXPECT_EQ(h.fw->counters().vsl_unexpected, 1u);
  // A request left unanswered times out; its late answer is then unexpected.
  std::int64_t asked = 0;
  h.vsl = [&](std::int64_t id) {
    asked = id;
    return VslResponse{-1, 0, {}, "dropped", false};
  };
  h.advance_to(26 * kS);
  ASSERT_GT(asked, 0);
  EXPECT_EQ(h.fw->counters().vsl_timeouts, 1u);
  h.fw->on_vsl_response(VslResponse{asked, 200, h.vsl_body, {}, false}, h.t);
  EXPECT_EQ(h.fw->counters().vsl_unexpected, 3u);  // 99, the dropped one's -1, the late one
}

}  // namespace
}  // namespace sail::firmware

namespace sail::firmware {
namespace {

TEST(FwTelemetryDbc, ParsesStrictlyWithCycleTimesChecksumsAndChoices) {
  can::DbcParseOptions strict;
  strict.strict = true;
  const can::Database db = can::parse_dbc_text(dbc::sail_firmware_text(), "sail_firmware.dbc", strict);
  EXPECT_TRUE(db.warnings.empty());
  ASSERT_EQ(db.messages.size(), 3u);
  for (const auto& m : db.messages) {
    EXPECT_GE(m.id, 0x6F0u);
    EXPECT_LE(m.id, 0x6F2u);
    EXPECT_EQ(project_codec().find(m.id, false), nullptr) << "id used by the RAV4 DBC: " << m.id;
    ASSERT_TRUE(m.cycle_time_s.has_value());
    EXPECT_DOUBLE_EQ(*m.cycle_time_s, 0.1);
    EXPECT_EQ(can::checksum_scheme_for(m, ""), "toyota");
  }
  const can::Message* state = db.find("SAIL_FW_STATE");
  ASSERT_NE(state, nullptr);
  const can::Signal* why = state->find_signal("WHY_SETPOINT");
  ASSERT_NE(why, nullptr);
  for (MuxReason r : {MuxReason::controls_not_allowed, MuxReason::vsl, MuxReason::vsl_capped, MuxReason::outside_corridor,
                      MuxReason::vsl_missing, MuxReason::vsl_stale})
    EXPECT_EQ(*why->choice(static_cast<int>(r)), to_string(r));
  const can::Signal* vsl = state->find_signal("WHY_VSL");
  for (int k = 0; k <= 7; ++k) EXPECT_EQ(*vsl->choice(k), to_string(static_cast<VslStatus>(k)));
  const can::Signal* eng = state->find_signal("WHY_ENGAGE");
  for (int k = 0; k <= 8; ++k) EXPECT_EQ(*eng->choice(k), to_string(static_cast<EngagementReason>(k)));
}

}  // namespace
}  // namespace sail::firmware
