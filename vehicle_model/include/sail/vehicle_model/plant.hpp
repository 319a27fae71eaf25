// The plant: the RAV4 and its world (traffic, traffic operations, radar, GPS) stepped
// together at a fixed 10 ms, emitting the car's CAN frames and GPS fixes and taking the
// controller's ACC_CONTROL frames. `sail-plant` runs it against a bus in real time; the
// bench steps the same object in lockstep on a simulated clock.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "sail/can/frame.hpp"
#include "sail/vehicle_model/acc_gains.hpp"
#include "sail/vehicle_model/car_can.hpp"
#include "sail/vehicle_model/cruise.hpp"
#include "sail/vehicle_model/driver.hpp"
#include "sail/vehicle_model/dynamics.hpp"
#include "sail/vehicle_model/gps.hpp"
#include "sail/vehicle_model/params.hpp"
#include "sail/vehicle_model/noise.hpp"
#include "sail/vehicle_model/radar.hpp"
#include "sail/vehicle_model/route.hpp"
#include "sail/vehicle_model/scenario.hpp"
#include "sail/vehicle_model/standstill_hold.hpp"
#include "sail/vehicle_model/traffic.hpp"
#include "sail/vehicle_model/traffic_ops.hpp"

namespace sail::vehicle_model {

// What the plant shows of itself each step (logged at 10 Hz by sail-plant).
struct PlantState {
  double t_s = 0;
  double s_m = 0, mile_marker = 0;
  double v_mps = 0, a_mps2 = 0;
  double applied_cmd_mps2 = 0;  // the command the dynamics got (ACC or driver)
  CruiseMode cruise = CruiseMode::off;
  std::string cruise_fault;     // why the cruise faulted, if it did
  double set_speed_mps = 0;
  bool driver_driving = true;   // the human driver model has the car
  std::optional<double> lead_gap_m, lead_speed_mps;
  std::optional<double> pilot_speed_mps;
  int lead_distance_can = kNoLeadDistance;  // what DSU_CRUISE says
};

enum class PlantEnd { running, scenario_done, route_end, collision };
std::string_view to_string(PlantEnd e);

struct PlantStep {
  std::vector<can::Frame> frames;      // the car's frames due this step, time ordered
  std::vector<GpsFix> fixes;           // GPS epochs this step (10 Hz)
  std::vector<VslPosting> postings;    // traffic operations' new postings this step
};

class Plant {
 public:
  static constexpr double kStepS = 0.01;

  // `t0_ns` is the bus time of scenario time 0 (frame timestamps are t0 + t).
  Plant(const Scenario& scenario, VehicleParams params, Route route, std::int64_t t0_ns = 0);
  // Parts hold references into each other (the GPS into the route, the detectors into
  // the wave field): a plant stays where it was built.
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  // A frame from the bus (the controller's). Scenario faults on ACC_CONTROL apply here.
  void on_frame(const can::Frame& f);
  // Advances 10 ms. Outputs stay valid until the next call.
  const PlantStep& step();

  const PlantState& state() const { return state_; }
  PlantEnd end() const { return end_; }
  const std::string& end_reason() const { return end_reason_; }
  double time_s() const { return static_cast<double>(tick_) * kStepS; }
  std::int64_t bus_time_ns() const { return t0_ns_ + tick_ * kStepNs; }
  const Route& route() const { return route_; }
  const Traffic* traffic() const { return traffic_ ? &*traffic_ : nullptr; }
  const AccControlStatus& acc_status() const { return acc_reader_.status(); }
  const Scenario& scenario() const { return scenario_; }
  // Every posting so far (schedule and rule), for a VSL feed that starts late.
  const std::vector<VslPosting>& postings() const { return sink_.postings; }

 private:
  static constexpr std::int64_t kStepNs = 10'000'000;
  static constexpr int kTrafficEvery = 5;  // steps: traffic and radar at 20 Hz
  static constexpr int kOpsEvery = 10;     // steps: detectors sampled at 10 Hz
  std::optional<LeaderInfo> leader_now() const;
  struct Delayed {
    std::int64_t due_ns;
    can::Frame frame;
  };
  const Fault* frame_fault(Fault::Kind kind, const std::string& message, double t) const;
  void apply_outgoing_faults(std::vector<can::Frame>& frames, double t, std::size_t from);  // frames[from..]
  void add_ghost(const Fault& ghost, double t);  // a radar_ghost fault's target into radar_out_
  CruiseInputs cruise_inputs(double t);

  Scenario scenario_;
  VehicleParams params_;
  Route route_;
  std::int64_t t0_ns_;
  std::int64_t tick_ = 0;
  std::mt19937_64 fault_rng_;

  DynamicsState<double> dyn_;
  StandstillHold standstill_hold_;
  CruiseControl cruise_;
  HumanDriver driver_;
  std::optional<Traffic> traffic_;
  std::optional<TrafficOps> ops_;  // after traffic_: its wave field is the detectors' background
  RecordingPostingSink sink_;
  std::size_t posted_ = 0;  // postings already handed out
  Radar radar_;
  RadarScene scene_;  // what the radar sees, rebuilt in place at each update
  RadarOutput radar_out_;
  CarBusState bus_;  // what the car says; its radar tracks change only at the radar's 20 Hz
  GpsSensor gps_;
  CarCanEmitter emitter_;
  AccControlReader acc_reader_;
  std::uint64_t bad_checksums_seen_ = 0;
  std::deque<Delayed> delayed_;
  NoiseRng noise_rng_;
  ZigguratNormal speed_noise_;  // N(0, 1), scaled by the scenario's speed noise
  bool main_switch_ = false;
  CruiseOutputs cruise_out_;
  PlantState state_;
  PlantStep out_;
  PlantEnd end_ = PlantEnd::running;
  std::string end_reason_;
};

// The plant's defaults for a scenario: its params file (relative to calibration/params
// or the scenario's folder, or absolute), or the built-in defaults when it names none.
VehicleParams params_for(const Scenario& scenario, const std::string& override_path = "");

// The ACC drivers' gains of a scenario's traffic.acc_gains_file (see TrafficSpec): throws
// ScenarioError naming the scenario and the key when the file is missing or bad.
AccGains acc_gains_for(const Scenario& scenario);

}  // namespace sail::vehicle_model
