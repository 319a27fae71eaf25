// The whole plant: a stand-in controller on its ACC_CONTROL input, faults, determinism,
// and hostile frames.
#include <gtest/gtest.h>

#include <random>

#include "sail/can/integrity.hpp"
#include "sail/vehicle_model/plant.hpp"

using namespace sail;
using namespace sail::vehicle_model;

namespace {
Scenario shipped(const std::string& name) { return load_scenario(scenarios_dir() + "/" + name + ".json"); }

// ACC_CONTROL every 33 ms with the given command, as a minimal controller would send it.
class StandInController {
 public:
  explicit StandInController(double cmd) : cmd_(cmd), codec_(project_codec()), acc_(codec_->find("ACC_CONTROL")) {}
  void maybe_send(Plant& plant) {
    std::int64_t now = plant.bus_time_ns();
    if (now < next_ns_) return;
    next_ns_ = now + 33'000'000;
    can::Frame f = codec_->encode(*acc_, {{"ACCEL_CMD", cmd_}, {"PERMIT_BRAKING", 1.0}}).frame;
    can::apply_checksum(f, *acc_, "toyota");
    f.t_ns = now;
    plant.on_frame(f);
  }
  double cmd_;

 private:
  std::shared_ptr<const can::Codec> codec_;
  const can::CompiledMessage* acc_;
  std::int64_t next_ns_ = 0;
};
}  // namespace

TEST(VmPlant, EngagesThenFaultsWhenAccControlStopsForOneSecond) {
  Scenario sc = shipped("fault_acc_timeout");
  Plant plant(sc, params_for(sc), default_route());
  StandInController ctl(0.0);  // hold the speed: the PCM compensates the road load
  double engaged_at = -1, faulted_at = -1;
  while (plant.end() == PlantEnd::running) {
    ctl.maybe_send(plant);
    plant.step();
    const auto& s = plant.state();
    if (engaged_at < 0 && s.cruise == CruiseMode::engaged) engaged_at = s.t_s;
    if (faulted_at < 0 && s.cruise == CruiseMode::faulted) faulted_at = s.t_s;
  }
  EXPECT_EQ(plant.end(), PlantEnd::scenario_done);
  EXPECT_NEAR(engaged_at, 2.0, 0.011);  // the scenario's SET at 2 s
  // ACC_CONTROL frames are dropped from 60 s: the last arrived at most 33 ms before, so
  // the car faults 1 s after that.
  EXPECT_GT(faulted_at, 60.9);
  EXPECT_LT(faulted_at, 61.02);
  EXPECT_EQ(plant.state().cruise_fault, "ACC_CONTROL missing for 1.0 s");
  EXPECT_TRUE(plant.state().driver_driving);
}

TEST(VmPlant, AppliesTheCommandWhenEngaged) {
  Scenario sc = shipped("step_up");
  sc.duration_s = 30;
  Plant plant(sc, params_for(sc), default_route());
  StandInController ctl(1.0);
  double v_at_5 = 0;
  while (plant.end() == PlantEnd::running) {
    ctl.maybe_send(plant);
    plant.step();
    if (std::abs(plant.state().t_s - 5.0) < 1e-9) v_at_5 = plant.state().v_mps;
  }
  EXPECT_EQ(plant.state().cruise, CruiseMode::engaged);
  EXPECT_FALSE(plant.state().driver_driving);
  // 25 s at about +1 m/s^2 minus road load: clearly faster than at 5 s.
  EXPECT_GT(plant.state().v_mps, v_at_5 + 15.0);
  EXPECT_NEAR(plant.state().applied_cmd_mps2, 1.0, 1e-12);
}

TEST(VmPlant, DeterministicForASeed) {
  Scenario sc = shipped("i24_morning");
  sc.duration_s = 120;
  auto run = [&] {
    Plant plant(sc, params_for(sc), default_route());
    std::vector<double> trace;
    std::size_t frames = 0;
    while (plant.end() == PlantEnd::running) {
      frames += plant.step().frames.size();
      trace.push_back(plant.state().v_mps);
      trace.push_back(plant.state().lead_gap_m.value_or(-1));
    }
    trace.push_back(static_cast<double>(frames));
    return trace;
  };
  EXPECT_EQ(run(), run());
}

TEST(VmPlant, NeverCrashesOnAnyFrame) {
  Scenario sc = shipped("cut_in");
  sc.duration_s = 20;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Plant plant(sc, params_for(sc), default_route());
    std::mt19937_64 rng(seed);
    while (plant.end() == PlantEnd::running) {
      for (int k = 0; k < 3; ++k) {
        can::Frame f;
        f.id = rng() % 3 == 0 ? 0x343 : static_cast<std::uint32_t>(rng() % 0x800);
        f.extended = rng() % 17 == 0;
        f.fd = rng() % 23 == 0;
        f.rtr = !f.fd && rng() % 29 == 0;
        f.len = static_cast<std::uint8_t>(f.fd ? can::fd_round_up(rng() % 65) : rng() % 9);
        for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
        f.t_ns = plant.bus_time_ns() - static_cast<std::int64_t>(rng() % 2'000'000'000);  // late, even from the past
        plant.on_frame(f);
      }
      plant.step();
      ASSERT_GE(plant.state().v_mps, 0.0);
    }
    EXPECT_GT(plant.acc_status().frames, 0u);
  }
}

TEST(VmPlant, UnknownFaultMessageIsRefusedNamingIt) {
  Scenario sc = shipped("fault_acc_timeout");
  sc.faults[0].message = "ACC_CONTROLL";
  try {
    Plant plant(sc, params_for(sc), default_route());
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("faults: message ACC_CONTROLL is not in the project DBC"), std::string::npos) << e.what();
  }
}

namespace {
Scenario with_fault(const std::string& fault_json) {
  return parse_scenario(R"({"duration_s": 20, "start": {"mile_marker": 70.5, "speed_mph": 50},
      "traffic": {"head": {"kind": "constant", "free_speed_mph": 50}, "vehicles": 0, "pilot": true},
      "vsl": {"mode": "none"}, "sensors": {"gps_noise_m": 0, "radar_noise_m": 0},
      "faults": [)" + fault_json + "]}",
                        "fault.json");
}
Scenario without_faults() {
  Scenario s = with_fault(R"({"kind": "gps_outage", "start_s": 100, "end_s": 101})");
  s.faults.clear();
  return s;
}
}  // namespace

TEST(VmPlant, DuplicateFaultSendsTheSameFrameTwice) {
  Scenario sc = with_fault(R"({"kind": "frame_duplicate", "message": "SPEED", "start_s": 5, "end_s": 6})");
  Plant plant(sc, params_for(sc), default_route());
  int before = 0, during = 0;
  while (plant.time_s() < 7.0) {
    const PlantStep& ps = plant.step();
    const double t = plant.time_s();
    for (std::size_t i = 0; i < ps.frames.size(); ++i) {
      if (ps.frames[i].id != 180) continue;
      if (t >= 4 && t < 5) ++before;
      if (t >= 5 && t < 6) {
        ++during;
        if (during % 2 == 0) {  // the copy follows its original, byte for byte
          ASSERT_GT(i, 0u);
          EXPECT_EQ(ps.frames[i - 1].id, 180u);
          EXPECT_EQ(ps.frames[i].data, ps.frames[i - 1].data);
          EXPECT_EQ(ps.frames[i].t_ns, ps.frames[i - 1].t_ns);
        }
      }
    }
  }
  EXPECT_EQ(before, 50);  // SPEED at 50 Hz
  EXPECT_EQ(during, 100);
}

TEST(VmPlant, GpsJumpMovesTheReportedPositionOnly) {
  Scenario sc = with_fault(R"({"kind": "gps_jump", "start_s": 5, "end_s": 6, "jump_north_m": 1000, "jump_east_m": -500})");
  Scenario clean = without_faults();
  Plant a(sc, params_for(sc), default_route()), b(clean, params_for(clean), default_route());
  int jumped = 0;
  while (a.time_s() < 7.0) {
    const PlantStep& pa = a.step();
    const PlantStep& pb = b.step();
    ASSERT_EQ(pa.fixes.size(), pb.fixes.size());
    for (std::size_t i = 0; i < pa.fixes.size(); ++i) {
      const double t = a.time_s();
      const double north = (pa.fixes[i].lat_deg - pb.fixes[i].lat_deg) * 6371008.8 * 3.14159265358979323846 / 180.0;
      const double east = (pa.fixes[i].lon_deg - pb.fixes[i].lon_deg) * 6371008.8 * 3.14159265358979323846 / 180.0 *
                          std::cos(pb.fixes[i].lat_deg * 3.14159265358979323846 / 180.0);
      if (t >= 5 && t < 6) {
        EXPECT_NEAR(north, 1000, 1e-3);
        EXPECT_NEAR(east, -500, 1e-3);
        ++jumped;
      } else {
        EXPECT_EQ(north, 0);
        EXPECT_EQ(east, 0);
      }
    }
    EXPECT_EQ(a.state().s_m, b.state().s_m);  // the car is where it was
  }
  EXPECT_EQ(jumped, 10);  // 10 Hz
}

TEST(VmPlant, RadarGhostIsReportedAsTheLeadWhenNearer) {
  Scenario sc = with_fault(R"({"kind": "radar_ghost", "start_s": 5, "end_s": 6, "ghost_distance_m": 12})");
  Plant plant(sc, params_for(sc), default_route());
  while (plant.time_s() < 7.0) {
    plant.step();
    const double t = plant.time_s();
    if (t >= 5.06 && t < 6) {
      EXPECT_EQ(plant.state().lead_distance_can, 12) << t;
    }
    if (t >= 6.06) {
      EXPECT_GT(plant.state().lead_distance_can, 12) << t;  // the pilot, about 2 s ahead
    }
  }
  // A ghost farther than the real lead does not hide it.
  Scenario far = with_fault(R"({"kind": "radar_ghost", "start_s": 5, "end_s": 6, "ghost_distance_m": 150})");
  Plant p2(far, params_for(far), default_route());
  while (p2.time_s() < 5.5) p2.step();
  EXPECT_LT(p2.state().lead_distance_can, 100);
}

// A delayed frame is released once: before, the frames released by a frame_delay were
// passed through the faults again and delayed again while the fault lasted, so a 100 ms
// delay held every SPEED frame until the fault ended (the fault matrix's delay_speed: the
// firmware saw SPEED stale for the whole 30 s).
TEST(VmPlant, DelayFaultDelaysEachFrameOnce) {
  Scenario sc = with_fault(R"({"kind": "frame_delay", "message": "SPEED", "start_s": 5, "end_s": 8, "delay_s": 0.1})");
  Plant plant(sc, params_for(sc), default_route());
  int during = 0;
  double max_late_s = 0;
  std::int64_t last_seen_ns = 0;
  while (plant.time_s() < 9.0) {
    const PlantStep& ps = plant.step();
    const double t = plant.time_s();
    for (const auto& f : ps.frames) {
      if (f.id != 180) continue;
      if (t >= 5.2 && t < 8) ++during;
      if (t >= 5.2 && last_seen_ns > 0) max_late_s = std::max(max_late_s, static_cast<double>(f.t_ns - last_seen_ns) * 1e-9);
      last_seen_ns = f.t_ns;
    }
  }
  EXPECT_GE(during, 139);  // still 50 Hz, 100 ms later (2.8 s)
  EXPECT_LE(during, 141);
  EXPECT_LT(max_late_s, 0.025);  // never a gap longer than the cycle
}
