// The car's CAN output: rates, counters, checksums, and the same values through opendbc.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "sail/can/integrity.hpp"
#include "sail/vehicle_model/car_can.hpp"

namespace fs = std::filesystem;
using namespace sail;
using namespace sail::vehicle_model;

namespace {
CarBusState sample_state(double t) {
  CarBusState s;
  s.speed_mps = 20 + 5 * std::sin(t / 10);
  for (auto& w : s.wheel_speed_mps) w = s.speed_mps;
  s.cruise_active = true;
  s.cruise_state = 8;
  s.accel_net_mps2 = 0.5 * std::cos(t / 10);
  s.main_on = true;
  s.set_speed_mps = 29.0576;  // 104.6 km/h -> 105
  s.gas_pedal_pct = 0;
  s.lead_distance_m = 42.4;
  s.tracks[3] = {true, 42.37, -0.2, -1.275, false};
  return s;
}

std::vector<can::Frame> one_minute() {
  CarCanEmitter emitter;
  std::vector<can::Frame> frames;
  for (std::int64_t t = 0; t <= 60'000'000'000; t += 10'000'000) emitter.step(t, sample_state(static_cast<double>(t) * 1e-9), frames);
  return frames;
}
}  // namespace

TEST(VmCarCan, EveryMessageAtItsCycleWithGoodChecksumsAndCounters) {
  auto frames = one_minute();
  auto codec = project_codec();
  can::MessageMonitor monitor(*codec, can::MessageMonitor::Options{.default_checksum = "", .counter_signal = "COUNTER",
                                                                     .timeout_cycles = 10, .learn_frames = 20});
  std::map<std::uint32_t, std::vector<std::int64_t>> times;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (i) {
      ASSERT_LE(frames[i - 1].t_ns, frames[i].t_ns) << "time order";
    }
    ASSERT_EQ(monitor.on_frame(frames[i]), can::FrameVerdict::ok) << can::to_cansend(frames[i]);
    times[frames[i].id].push_back(frames[i].t_ns);
  }
  EXPECT_EQ(times.size(), 23u);  // every message but ACC_CONTROL
  for (const auto& [id, ts] : times) {
    const auto* m = codec->find(id, false);
    double mean = static_cast<double>(ts.back() - ts.front()) * 1e-9 / static_cast<double>(ts.size() - 1);
    EXPECT_NEAR(mean, *m->message->cycle_time_s, 0.02 * *m->message->cycle_time_s) << m->message->name;
  }
}

TEST(VmCarCan, EncodesTheStateInDbcUnits) {
  CarCanEmitter emitter;
  std::vector<can::Frame> frames;
  emitter.step(1'000'000'000, sample_state(0), frames);
  auto codec = project_codec();
  std::map<std::string, std::map<std::string, double>> last;
  for (const auto& f : frames)
    for (const auto& v : codec->decode(f)) last[codec->find(f)->message->name][v.signal->name] = v.value;
  EXPECT_DOUBLE_EQ(last["SPEED"]["SPEED"], 72.0);
  EXPECT_DOUBLE_EQ(last["PCM_CRUISE"]["CRUISE_STATE"], 8);
  EXPECT_DOUBLE_EQ(last["PCM_CRUISE_2"]["SET_SPEED"], 105);
  EXPECT_DOUBLE_EQ(last["DSU_CRUISE"]["LEAD_DISTANCE"], 42);
  EXPECT_DOUBLE_EQ(last["TRACK_A_3"]["LONG_DIST"], 42.37);
  EXPECT_DOUBLE_EQ(last["TRACK_A_3"]["REL_SPEED"], -1.275);
  EXPECT_DOUBLE_EQ(last["TRACK_A_0"]["VALID"], 0);
  CarBusState none = sample_state(0);
  none.lead_distance_m.reset();
  CarCanEmitter e2;
  frames.clear();
  e2.step(1'000'000'000, none, frames);
  for (const auto& f : frames)
    if (f.id == 0x365) {
      EXPECT_EQ(codec->decode(f)[5].raw, kNoLeadDistance);
    }
}

TEST(VmCarCan, DecodesTheSameThroughOpendbc) {
  fs::path pt = fs::path(SAIL_SHARED_DIR) / "data/dbc/opendbc/toyota_nodsu_pt.dbc";
  fs::path adas = fs::path(SAIL_SHARED_DIR) / "data/dbc/opendbc/toyota_tss2_adas.dbc";
  if (!fs::exists(pt) || !fs::exists(adas)) GTEST_SKIP() << "../shared/data/dbc/opendbc is absent";
  can::Codec ref_pt(can::parse_dbc_file(pt.string())), ref_adas(can::parse_dbc_file(adas.string()));
  auto ours = project_codec();
  std::size_t compared = 0;
  for (const auto& f : one_minute()) {
    const can::Codec& ref = f.id >= 0x180 && f.id <= 0x18F ? ref_adas : ref_pt;
    auto theirs = ref.decode(f);
    std::map<std::string, double> by_name;
    for (const auto& v : theirs) by_name[v.signal->name] = v.value;
    for (const auto& v : ours->decode(f)) {
      ASSERT_EQ(by_name.at(v.signal->name), v.value) << v.signal->name;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 195600u);  // every signal of every frame of the minute
}

TEST(VmCarCan, AccControlReaderChecksEveryFrame) {
  auto codec = project_codec();
  AccControlReader reader;
  const auto* acc = codec->find("ACC_CONTROL");
  can::Frame f = codec->encode(*acc, {{"ACCEL_CMD", -1.25}, {"PERMIT_BRAKING", 1.0}}).frame;
  can::apply_checksum(f, *acc, "toyota");
  f.t_ns = 5;
  reader.on_frame(f);
  ASSERT_TRUE(reader.status().last_valid_ns);
  EXPECT_EQ(*reader.status().last_valid_ns, 5);
  EXPECT_DOUBLE_EQ(reader.status().accel_cmd_mps2, -1.25);
  EXPECT_TRUE(reader.status().permit_braking);
  can::Frame bad = f;
  bad.data[0] ^= 1;
  bad.t_ns = 6;
  reader.on_frame(bad);
  EXPECT_EQ(reader.status().last_problem, "bad checksum");
  EXPECT_EQ(*reader.status().last_valid_ns, 5);
  can::Frame shortf = f;
  shortf.len = 7;
  reader.on_frame(shortf);
  EXPECT_EQ(reader.status().last_problem, "length 7, expected 8");
  reader.on_frame(can::make_frame(0x344, "00"));  // not ACC_CONTROL: ignored
  EXPECT_EQ(reader.status().frames, 3u);
}
