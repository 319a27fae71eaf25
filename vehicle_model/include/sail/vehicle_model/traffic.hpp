// One lane of traffic along the westbound route position s (m, increasing westbound):
// a head vehicle driven by a speed profile (synthetic stop-and-go waves travelling
// upstream, a profile file or a real trace), human followers (IDM or the Gunter et al.
// linear model) with per-driver variation, a human-driven pilot car directly ahead of
// the ego, and cut-ins from an adjacent lane when the ego leaves a large gap.
//
// The ego is not simulated here: the plant passes its state to every step. The vehicle
// directly behind the ego follows it; the ego's leader is whichever vehicle is ahead.
// Positions are front bumpers; a gap is bumper to bumper (leader.s - leader.length -
// follower.s). Deterministic for a seed (std::mt19937_64 and our own distributions, so
// the same on every standard library). Vehicles never overlap (gap >= min_gap_m), never
// reverse and keep their order; cut-ins are inserted between the ego and its leader.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace sail::vehicle_model {

inline constexpr int kEgoVehicleId = 0;  // traffic vehicle ids start at 1

// A speed at every route position and time: the macroscopic traffic state (the other
// lanes' prevailing speed). The head vehicle tracks it in wave mode; the traffic
// operations centre's detectors fall back to it when no simulated vehicle passes them.
class SpeedField {
 public:
  virtual ~SpeedField() = default;
  virtual double speed_mps(double s, double t) const = 0;
};

// Stop-and-go waves travelling upstream at wave_speed_mps:
//   zone(s, t) = clamp(congested - amplitude * cos(2 pi (s + c t) / (c period)), 0, free)
//   v(s, t)    = (1 - e) free + e zone(s, t),  e = envelope(s) * envelope(t)
// A point of constant phase moves at ds/dt = -c (upstream, against the traffic). The
// envelopes are 1 inside [begin, end] and fall to 0 over `ramp` outside (raised cosine;
// ramp 0 is a step). Defaults: waves everywhere, always.
struct WaveFieldConfig {
  double free_speed_mps = 31.0;       // about 69 mph
  double congested_speed_mps = 15.0;  // mean speed inside the waves
  double amplitude_mps = 8.0;         // oscillation about the congested mean
  double wave_speed_mps = 5.0;        // upstream propagation, > 0
  double period_s = 120.0;            // at a fixed point; wavelength = c * period
  double phase_m = 0.0;               // shifts the pattern along s
  double zone_begin_m = -1e12, zone_end_m = 1e12, zone_ramp_m = 500.0;
  double t_on_s = -1e12, t_off_s = 1e12, time_ramp_s = 300.0;
  // Throws std::invalid_argument naming the key (prefixed with `where`).
  void validate(const std::string& where = "waves") const;
};

class WaveField final : public SpeedField {
 public:
  explicit WaveField(WaveFieldConfig config);  // validates
  double speed_mps(double s, double t) const override;
  const WaveFieldConfig& config() const { return config_; }

 private:
  WaveFieldConfig config_;
  double wave_number_ = 0;  // 2 pi / wavelength
};

// A speed over time, linear between samples. Either held (speed before the first and
// after the last sample stays constant; times are scenario times) or looped (times are
// shifted to start at 0 and the profile repeats with period last - first + one mean
// sample interval, the closing interval ramping from the last speed back to the first).
// Distance is the exact integral of the piecewise-linear speed.
class SpeedProfile {
 public:
  SpeedProfile() = default;  // empty: not usable until assigned
  // Throws std::invalid_argument when sizes differ, it is empty, times are not strictly
  // increasing or finite, or a speed is negative or not finite.
  SpeedProfile(std::vector<double> t, std::vector<double> v, bool loop, std::string source = "profile");

  bool empty() const { return t_.empty(); }
  bool loop() const { return loop_; }
  const std::string& source() const { return source_; }
  std::size_t size() const { return t_.size(); }  // samples (+ the closing one when looped)
  double period() const { return period_; }  // looped profiles only (0 otherwise)

  double speed_at(double t) const;
  double accel_at(double t) const;     // slope of the segment containing t (right-continuous)
  double distance_at(double t) const;  // integral of speed from time 0 to t

 private:
  // Local time and whole periods for t (loop), segment index for a local time.
  std::size_t segment(double local_t) const;
  std::vector<double> t_, v_, cum_;  // cum_[i]: distance from t_[0] to t_[i]
  bool loop_ = false;
  double period_ = 0, distance_per_period_ = 0;
  std::string source_;
};

// A profile file: CSV `t,speed_mps` (s, m/s), an optional header line `t,speed_mps`,
// '#' comments and blank lines ignored; held after the last row. Errors name the file
// and line: "<name>:<line>: expected ...".
SpeedProfile parse_profile_csv(std::istream& in, const std::string& name);
SpeedProfile load_profile_csv(const std::filesystem::path& path);
// A real trace in ../shared/data/traffic format: no header, comma separated, column 1
// time (s), column 4 speed (m/s), other columns ignored; looped.
SpeedProfile parse_trace_csv(std::istream& in, const std::string& name);
SpeedProfile load_trace_csv(const std::filesystem::path& path);

// Intelligent Driver Model (Treiber et al. 2000):
//   a = a_max [1 - (v/v0)^delta - (s*/s)^2],  s* = s0 + max(0, v T + v (v - v_l) / (2 sqrt(a_max b)))
struct IdmParams {
  double v0_mps = 31.0;          // desired speed
  double time_headway_s = 1.5;   // T
  double max_accel_mps2 = 1.0;   // a
  double comfort_decel_mps2 = 1.5;  // b
  double min_gap_m = 2.0;        // s0, jam distance
  double delta = 4.0;            // acceleration exponent (not varied per driver)
};

// The linear constant-time-headway relative-velocity (CTH-RV) model identified from
// commercial ACC data by Gunter et al. 2020 ("Are commercially implemented adaptive
// cruise control systems string stable?", IEEE T-ITS) and Wang, Gunter et al.:
//   a = k1 (s - min_gap - tau v) + k2 (v_l - v)
// (min_gap = 0 is the published form; a jam distance keeps stopped cars apart). Outside
// car following it is capped by a free-road term k_free (v0 - v), and clamped to
// [-max_decel, max_accel]. Without delay it is string stable only when
// k1 tau^2 + 2 k2 tau >= 2. The defaults are illustrative, not the paper's per-vehicle
// fits: string unstable like every ACC it measured, but mildly (k1 tau^2 + 2 k2 tau =
// 1.43, peak amplification 1.03 per vehicle at a 41 s period, x1.8 over 20 vehicles;
// k1 = 0.08, k2 = 0.25 would give 1.12 per vehicle, x10 over 20).
struct LinearParams {
  double k1 = 0.10;        // 1/s^2, gain on the spacing error
  double k2 = 0.40;        // 1/s, gain on the relative speed
  double tau_s = 1.5;      // time headway
  double min_gap_m = 2.0;  // jam distance (extension; 0 = the paper's form)
  double v0_mps = 31.0;    // free-road speed
  double k_free = 0.3;     // 1/s, free-road speed gain
  double max_accel_mps2 = 1.5;
  double max_decel_mps2 = 4.0;
};

enum class FollowerModel : std::uint8_t { idm, gunter_linear };

// One driver's parameters (the config's, scaled per driver by the variation draws).
struct FollowerParams {
  FollowerModel model = FollowerModel::idm;
  IdmParams idm;
  LinearParams linear;
};

enum class HeadKind : std::uint8_t { waves, profile };

struct HeadConfig {
  HeadKind kind = HeadKind::waves;
  WaveFieldConfig waves;
  // profile kind: the head's speed is exactly this profile (a profile file: held; a
  // real trace: looped) and its position its integral.
  SpeedProfile profile;
  // waves kind: the head tracks the field at its position, a = k (v_field - v),
  // clamped to [-max_decel, max_accel].
  double track_gain_per_s = 0.5;
  double max_accel_mps2 = 1.5;
  double max_decel_mps2 = 3.0;
};

// Cut-ins: once the ego's gap to its leader has stayed above BOTH min_time_gap_s
// (gap / ego speed) and min_gap_m for dwell_s, qualifying time accumulates; a cut-in
// happens when it reaches an exposure drawn from an exponential distribution of mean
// 60 / rate_per_min seconds (redrawn after each cut-in), no sooner than min_interval_s
// after the previous one, at most max_count times. The new vehicle appears between the
// ego and its leader, its rear gap a uniform fraction [0.35, 0.65] of the free space
// (never less than max(min_rear_gap_m, min_rear_time_gap_s * ego speed), its front gap
// never less than min_front_gap_m), at its leader's speed + U(-0.5, 1.5) m/s.
struct CutInConfig {
  double rate_per_min = 0.0;  // 0 disables cut-ins
  double min_time_gap_s = 3.0;
  double min_gap_m = 30.0;
  double dwell_s = 5.0;
  double min_interval_s = 20.0;
  int max_count = 1000;  // the adjacent-lane pool
  double min_rear_gap_m = 8.0;
  double min_rear_time_gap_s = 0.8;
  double min_front_gap_m = 8.0;
};

// A scripted cut-in (the safety sweep's hazard): at the first traffic step ending at or
// after t_s a vehicle appears between the ego and its leader, gap_m ahead of the ego
// (bumper to bumper), at the ego's speed + relative_speed_mps (never below 0), and then
// holds that speed (it is scripted, not a driver; the gap floor still keeps it behind its
// own leader). Traffic::step throws std::runtime_error when it does not fit in front of
// the ego (its front gap to the leader would be under cut_in.min_front_gap_m).
struct ScriptedCutIn {
  double t_s = 0;
  double gap_m = 10;
  double relative_speed_mps = 0;
};

struct TrafficConfig {
  std::uint64_t seed = 1;
  int vehicles_ahead = 10;   // the head (furthest) ... the pilot (directly ahead of the ego)
  int vehicles_behind = 5;   // the first follows the ego
  HeadConfig head;
  FollowerParams driver;       // followers' (and the pilot's and cut-ins') nominal model
  // Relative standard deviation of each driver's parameters (IDM: v0, T, a, b, s0;
  // linear: k1, k2, tau, min_gap, v0, k_free): factor 1 + sd * z, z ~ N(0,1) truncated
  // to [-2, 2]. 0: every driver is nominal.
  double driver_variation = 0.1;
  double vehicle_length_m = 4.5;
  double ego_length_m = 4.6;      // 2020 RAV4: 4.60 m
  // 0: every vehicle starts at its model's equilibrium gap for the ego's speed; > 0: at
  // this time gap instead (never less than its jam distance).
  double initial_time_gap_s = 0;
  CutInConfig cut_in;
  double min_gap_m = 0.5;          // hard floor: no gap is ever smaller
  // A driver overrides the model when it would not stop in time: the deceleration that
  // matches the leader's speed half the jam distance behind it (leader holding its
  // speed), or that stops there if the leader keeps braking at its current rate to a
  // standstill, whichever is harder; used when the model brakes less and it takes more
  // than 3 m/s^2 or the gap is inside the jam distance. Never beyond this.
  double emergency_decel_mps2 = 8.0;
  double max_substep_s = 0.1;      // longer steps are split
  // Scripted traffic (off by default). lead_script: the vehicle directly ahead of the ego at
  // the start drives this speed profile (over scenario time) instead of its driver model
  // (or the head's profile when it is the head), its position the profile's integral; the
  // gap floor still keeps it behind its own leader.
  SpeedProfile lead_script;
  // > 0: the vehicle directly ahead of the ego starts lead_gap_m + lead_gap_s * ego speed
  // ahead of it (bumper to bumper) instead of at its equilibrium gap.
  double lead_gap_m = 0, lead_gap_s = 0;
  std::vector<ScriptedCutIn> scripted_cut_ins;  // in any order
  void validate() const;           // throws std::invalid_argument naming the key
};

enum class VehicleRole : std::uint8_t { head, follower, cut_in };

struct Vehicle {
  int id = 0;
  VehicleRole role = VehicleRole::follower;
  bool pilot = false;   // the human-driven pilot car (directly ahead of the ego at start)
  double s = 0;         // front bumper, m
  double v = 0;         // m/s, >= 0
  double a = 0;         // mean acceleration over the last step, m/s^2
  double length = 4.5;  // m
  FollowerParams driver;  // unused for the head in profile mode
  int script = -1;        // >= 0: drives the traffic's scripted profile of that index
};

struct EgoState {
  double s = 0;  // front bumper, m (must never decrease)
  double v = 0;  // m/s
  double a = 0;  // m/s^2 (the follower behind the ego anticipates its braking)
};

struct LeaderInfo {
  int id = 0;
  double gap_m = 0;  // bumper to bumper; <= 0 means the ego has hit it
  double speed_mps = 0;
  double accel_mps2 = 0;
};

struct CutInEvent {
  double t = 0;
  int vehicle_id = 0;
  double gap_before_m = 0;  // ego's gap to its old leader
  double rear_gap_m = 0;    // ego's gap to the new vehicle
  double front_gap_m = 0;   // the new vehicle's gap to the old leader
};

class Traffic {
 public:
  // Places the vehicles at their equilibrium gaps (or initial_time_gap_s) around the
  // ego, every vehicle at the ego's speed (the head at its profile's speed in profile
  // mode). Validates.
  Traffic(TrafficConfig config, const EgoState& ego);

  // Advances by dt (> 0) with the ego's current state, splitting dt into equal
  // sub-steps of at most max_substep_s (the ego held at `ego` over them). Each sub-step
  // computes every acceleration from the same state, integrates exactly for constant
  // acceleration (stopping at 0, never reversing), then enforces the gap floor front to
  // back. Then the cut-in rule runs once for the whole dt. Returns the vehicles, front
  // (largest s) to back. Meant for dt around 0.1 s (10 Hz); about 0.4 us per step for
  // 30 vehicles.
  const std::vector<Vehicle>& step(double dt, const EgoState& ego);

  const std::vector<Vehicle>& vehicles() const { return vehicles_; }
  // Vehicles ahead of the ego: vehicles()[0, ego_index()) ahead, [ego_index(), end) behind.
  std::size_t ego_index() const { return ego_index_; }
  std::optional<LeaderInfo> leader_of_ego(const EgoState& ego) const;
  const Vehicle* pilot() const;  // nullptr when vehicles_ahead was 0
  const std::vector<CutInEvent>& cut_ins() const { return cut_ins_; }
  double time() const { return t_; }
  const TrafficConfig& config() const { return config_; }
  // The wave field (waves mode) or nullptr: the traffic operations' background.
  const SpeedField* field() const { return field_ ? &*field_ : nullptr; }

 private:
  void substep(double dt, const EgoState& ego);
  void consider_cut_in(double dt, const EgoState& ego);
  FollowerParams draw_driver();
  double equilibrium_gap(const FollowerParams& d, double v) const;
  double model_accel(const Vehicle& self, double gap, double leader_v, double leader_a) const;

  TrafficConfig config_;
  std::vector<Vehicle> vehicles_;
  mutable std::size_t pilot_index_ = 0;  // cache of pilot()'s answer
  std::vector<double> accel_, s_start_, v_start_;  // scratch, per vehicle
  std::size_t ego_index_ = 0;
  std::optional<WaveField> field_;
  double head_s0_ = 0;  // profile mode: head position at t = 0
  double t_ = 0;
  int next_id_ = 1;
  std::mt19937_64 rng_;
  // cut-in state
  double qualifying_s_ = 0;   // how long the gap has been large
  double exposure_s_ = 0;     // qualifying time beyond the dwell since the last cut-in
  double exposure_target_s_ = 0;
  double last_cut_in_t_ = -1e300;
  std::vector<CutInEvent> cut_ins_;
  // scripted traffic: the profiles vehicles drive (Vehicle::script), the scripted cut-ins
  // by time and how many of them have happened
  std::vector<SpeedProfile> scripts_;
  std::vector<ScriptedCutIn> scripted_;
  std::size_t scripted_next_ = 0;
  void scripted_cut_in(const EgoState& ego);
};

}  // namespace sail::vehicle_model
