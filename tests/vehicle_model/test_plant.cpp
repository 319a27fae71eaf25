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
