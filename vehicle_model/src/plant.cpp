#include "sail/vehicle_model/plant.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace sail::vehicle_model {

std::string_view to_string(PlantEnd e) {
  switch (e) {
    case PlantEnd::running: return "running";
    case PlantEnd::scenario_done: return "scenario done";
    case PlantEnd::route_end: return "end of the route";
    case PlantEnd::collision: return "collision";
  }
  return "?";
}

VehicleParams params_for(const Scenario& scenario, const std::string& override_path) {
  namespace fs = std::filesystem;
  std::string name = override_path.empty() ? scenario.params : override_path;
  if (name.empty()) return default_params();
  fs::path p(name);
  if (!override_path.empty() || p.is_absolute() || fs::exists(p)) return load_params(p.string());
  // A bare name: next to the scenario first, then the shipped calibration/params.
  fs::path beside = fs::path(scenario.source).parent_path() / p;
  if (fs::exists(beside)) return load_params(beside.string());
  fs::path shipped = fs::path(default_params_path()).parent_path() / p;
  if (fs::exists(shipped)) return load_params(shipped.string());
  // The default params file is compiled in: the main job runs on a machine without the tree.
  if (p.filename() == fs::path(default_params_path()).filename()) return default_params();
  throw ScenarioError(scenario.source + ": params: no file " + name + " (looked beside the scenario and in " +
                      fs::path(default_params_path()).parent_path().string() + ")");
}

AccGains acc_gains_for(const Scenario& scenario) {
  namespace fs = std::filesystem;
  const fs::path p(scenario.traffic.acc_gains_file);
  // calibration/params/<file> -> the repository root is two folders up.
  const fs::path params_dir = fs::path(default_params_path()).parent_path();
  std::vector<fs::path> tried;
  if (p.is_absolute()) tried = {p};
  else tried = {fs::path(scenario.source).parent_path() / p, params_dir.parent_path().parent_path() / p, params_dir / p};
  for (const fs::path& f : tried) {
    if (!fs::exists(f)) continue;
    try {
      return load_acc_gains(f.string());
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(scenario.source + ": traffic.acc_gains_file: " + e.what());
    }
  }
  std::string where;
  for (const fs::path& f : tried) where += (where.empty() ? "" : ", ") + f.string();
  throw ScenarioError(scenario.source + ": traffic.acc_gains_file: no file " + p.string() + " (looked at " + where + ")");
}

namespace {

// The brake path counts as applied (PCM_CRUISE ACC_BRAKING) past this much deceleration.
constexpr double kAccBrakingMps2 = 0.01;

TrafficConfig traffic_config(const Scenario& sc) {
  TrafficConfig c;
  c.seed = sc.seed * 7919 + 1;
  c.vehicles_ahead = sc.traffic.vehicles + (sc.traffic.pilot ? 1 : 0);
  c.vehicles_behind = c.vehicles_ahead > 0 ? 3 : 0;
  c.driver_variation = sc.traffic.driver_variation;
  c.driver.model = sc.traffic.model == "gunter" ? FollowerModel::gunter_linear : FollowerModel::idm;
  if (!sc.traffic.acc_gains_file.empty()) apply(acc_gains_for(sc), c.driver.linear);
  c.cut_in.rate_per_min = sc.traffic.cut_in_rate_per_min;
  if (c.cut_in.rate_per_min > 0) c.cut_in.min_interval_s = std::max(5.0, 60.0 / c.cut_in.rate_per_min);
  const HeadProfile& h = sc.traffic.head;
  switch (h.kind) {
    case HeadProfile::Kind::waves: {
      c.head.kind = HeadKind::waves;
      // The scenario's amplitude is the depth of the dips: speeds swing free-A .. free.
      c.head.waves.free_speed_mps = h.free_speed_mps;
      c.head.waves.amplitude_mps = h.amplitude_mps / 2;
      c.head.waves.congested_speed_mps = h.free_speed_mps - h.amplitude_mps / 2;
      c.head.waves.wave_speed_mps = std::max(0.1, h.wave_speed_mps);
      c.head.waves.period_s = h.wavelength_m / c.head.waves.wave_speed_mps;
      break;
    }
    case HeadProfile::Kind::constant:
      c.head.kind = HeadKind::profile;
      c.head.profile = SpeedProfile({0.0}, {h.free_speed_mps}, false, "constant");
      break;
    case HeadProfile::Kind::trace:
    case HeadProfile::Kind::file: {
      namespace fs = std::filesystem;
      fs::path f(h.file);
      if (f.is_relative()) f = fs::path(sc.source).parent_path() / f;
      c.head.kind = HeadKind::profile;
      c.head.profile = h.kind == HeadProfile::Kind::trace ? load_trace_csv(f) : load_profile_csv(f);
      break;
    }
  }
  if (sc.traffic.lead) {
    const LeadSpec& l = *sc.traffic.lead;
    c.lead_gap_m = l.gap_m;
    c.lead_gap_s = l.gap_s;
    std::vector<double> t{0.0}, v{l.speed_mps};
    if (l.brake) {
      if (l.brake_t_s > 0) t.push_back(l.brake_t_s), v.push_back(l.speed_mps);
      t.push_back(l.brake_t_s + (l.speed_mps - l.to_speed_mps) / -l.decel_mps2);
      v.push_back(l.to_speed_mps);
    }
    c.lead_script = SpeedProfile(std::move(t), std::move(v), false, "traffic.lead");
  }
  for (const auto& x : sc.traffic.cut_ins) c.scripted_cut_ins.push_back({x.t_s, x.gap_m, x.relative_speed_mps});
  c.validate();
  return c;
}

TrafficOpsConfig ops_config(const Scenario& sc, const Route& route) {
  TrafficOpsConfig c;
  for (const auto& g : route.gantries()) c.gantries.push_back({g.gantry.id, g.s});
  for (const auto& d : route.detectors()) c.detectors.push_back({d.detector.id, d.s});
  if (sc.vsl.mode == VslSpec::Mode::schedule) {
    c.mode = TrafficOpsConfig::Mode::schedule;
    for (const auto& p : sc.vsl.schedule) c.schedule.push_back({p.t_s, p.gantry, p.mph});
  } else if (sc.vsl.mode == VslSpec::Mode::none) {
    c.mode = TrafficOpsConfig::Mode::schedule;  // nothing scheduled: every gantry stays at 70
  }
  c.validate();
  return c;
}

RadarConfig radar_config(const Scenario& sc) {
  RadarConfig c;
  c.seed = sc.seed * 104729 + 3;
  c.long_noise_sd_m = sc.sensors.radar_noise_m;
  c.dropout_probability = sc.sensors.radar_dropout;
  for (const auto& f : sc.faults)
    if (f.kind == Fault::Kind::radar_outage) c.outages.push_back({f.start_s, f.end_s});
  c.validate();
  return c;
}

GpsConfig gps_config(const Scenario& sc, std::int64_t t0_ns) {
  GpsConfig c;
  // The receiver's UTC is the bus's time, so NMEA and CAN stamps agree (t0 = 0, the
  // tests' bus epoch, keeps the default morning for a plausible RMC date).
  if (t0_ns != 0) c.utc_start_ns = t0_ns;
  c.seed = sc.seed * 15485863 + 5;
  c.position_noise_m = sc.sensors.gps_noise_m;
  c.noise_correlation_s = sc.sensors.gps_noise_m > 0 ? 5.0 : 0.0;  // GPS error wanders, it is not white
  for (const auto& f : sc.faults)
    if (f.kind == Fault::Kind::gps_outage) c.outages.push_back({f.start_s, f.end_s, GpsOutageKind::no_fix});
  validate(c);
  return c;
}

}  // namespace

Plant::Plant(const Scenario& scenario, VehicleParams params, Route route, std::int64_t t0_ns)
    : scenario_(scenario),
      params_(params),
      route_(std::move(route)),
      t0_ns_(t0_ns),
      fault_rng_(scenario.seed * 31 + 7),
      cruise_(CruiseConfig::from(params_)),
      radar_(radar_config(scenario_)),
      gps_(route_, gps_config(scenario_, t0_ns)),
      emitter_(project_codec(), t0_ns),
      acc_reader_(project_codec()),
      noise_rng_(scenario.seed * 2654435761u + 11) {
  for (const auto& f : scenario_.faults)
    if (is_frame_fault(f.kind) && !project_codec()->find(f.message))
      throw ScenarioError(scenario_.source + ": faults: message " + f.message + " is not in the project DBC");
  double s0 = route_.s_of_mile_marker(scenario_.start_mile_marker);
  double v0 = scenario_.start_speed_mps;
  // Start in equilibrium: the command that holds v0 against the road load.
  double hold = v0 > 0 ? road_load_accel(params_, v0, 0.0) : 0.0;
  dyn_ = make_state(params_, v0, hold, s0, 0.0);
  DriverParams dp;
  dp.desired_speed_mps = std::max(v0, 20.0);
  driver_ = HumanDriver(dp, hold);
  if (scenario_.traffic.vehicles + (scenario_.traffic.pilot ? 1 : 0) > 0)
    traffic_.emplace(traffic_config(scenario_), EgoState{s0, v0, 0.0});
  // Detectors far from the simulated platoon see the wave field's traffic, so postings
  // follow the waves along the whole corridor, not only around the ego.
  ops_.emplace(ops_config(scenario_, route_), traffic_ ? traffic_->field() : nullptr);
  state_.s_m = s0;
  state_.v_mps = v0;
  state_.mile_marker = route_.mile_marker(s0);
}

void Plant::on_frame(const can::Frame& f) {
  double t = static_cast<double>(f.t_ns - t0_ns_) * 1e-9;
  if (f.id == 0x343 && !f.extended) {
    if (const Fault* d = frame_fault(Fault::Kind::frame_drop, "ACC_CONTROL", t))
      if (std::uniform_real_distribution<double>(0, 1)(fault_rng_) < d->probability) return;
    if (const Fault* c = frame_fault(Fault::Kind::frame_corrupt, "ACC_CONTROL", t)) {
      if (std::uniform_real_distribution<double>(0, 1)(fault_rng_) < c->probability && f.len > 0) {
        can::Frame g = f;
        g.data[fault_rng_() % g.len] ^= static_cast<std::uint8_t>(1u << (fault_rng_() % 8));
        acc_reader_.on_frame(g);
        return;
      }
    }
    if (const Fault* d = frame_fault(Fault::Kind::frame_delay, "ACC_CONTROL", t)) {
      can::Frame g = f;
      g.t_ns += static_cast<std::int64_t>(d->delay_s * 1e9);
      delayed_.push_back({g.t_ns, g});
      return;
    }
    if (const Fault* d = frame_fault(Fault::Kind::frame_duplicate, "ACC_CONTROL", t))
      if (std::uniform_real_distribution<double>(0, 1)(fault_rng_) < d->probability) acc_reader_.on_frame(f);  // twice
  }
  acc_reader_.on_frame(f);
}

void Plant::add_ghost(const Fault& g, double t) {
  // A target that is not there, in the lane ahead, reported as the lead: DSU_CRUISE's lead
  // distance and a track (the lead's own, else the first free one, else track 0).
  const double d = std::clamp(g.ghost_distance_m + g.ghost_rel_speed_mps * (t - g.start_s), 1.0, 200.0);
  // A real lead nearer than the ghost stays the lead; the ghost then takes a free track.
  const bool nearer_lead = radar_out_.lead_track >= 0 && radar_out_.lead_distance_m <= d;
  int k = nearer_lead ? -1 : radar_out_.lead_track;
  for (int i = 0; k < 0 && i < kRadarTracks; ++i)
    if (!radar_out_.tracks[static_cast<std::size_t>(i)].valid) k = i;
  if (k < 0) k = nearer_lead ? (radar_out_.lead_track + 1) % kRadarTracks : 0;
  RadarTrack& tr = radar_out_.tracks[static_cast<std::size_t>(k)];
  tr.new_track = !(tr.valid && tr.object_id == -1);
  tr.valid = true;
  tr.long_dist_m = d;
  tr.lat_dist_m = 0.0;
  tr.rel_speed_mps = g.ghost_rel_speed_mps;
  tr.object_id = -1;  // no object: a ghost
  if (nearer_lead) return;
  radar_out_.lead_track = k;
  radar_out_.lead_distance_m = static_cast<int>(std::lround(d));
}

const Fault* Plant::frame_fault(Fault::Kind kind, const std::string& message, double t) const {
  for (const auto& f : scenario_.faults)
    if (f.kind == kind && f.message == message && t >= f.start_s && t < f.end_s) return &f;
  return nullptr;
}

void Plant::apply_outgoing_faults(std::vector<can::Frame>& frames, double t, std::size_t from) {
  if (scenario_.faults.empty()) return;
  auto codec = project_codec();
  std::vector<can::Frame> kept(frames.begin(), frames.begin() + static_cast<std::ptrdiff_t>(from));
  kept.reserve(frames.size());
  for (std::size_t i = from; i < frames.size(); ++i) {
    can::Frame& f = frames[i];
    const auto* m = codec->find(f);
    const std::string& name = m ? m->message->name : std::string();
    if (const Fault* d = frame_fault(Fault::Kind::frame_drop, name, t))
      if (std::uniform_real_distribution<double>(0, 1)(fault_rng_) < d->probability) continue;
    if (const Fault* c = frame_fault(Fault::Kind::frame_corrupt, name, t))
      if (std::uniform_real_distribution<double>(0, 1)(fault_rng_) < c->probability && f.len > 0)
        f.data[fault_rng_() % f.len] ^= static_cast<std::uint8_t>(1u << (fault_rng_() % 8));
    // A duplicate: the same frame (same counter and checksum) sent twice, as a gateway that retransmits.
    int copies = 1;
    if (const Fault* d = frame_fault(Fault::Kind::frame_duplicate, name, t))
      if (std::uniform_real_distribution<double>(0, 1)(fault_rng_) < d->probability) copies = 2;
    if (const Fault* d = frame_fault(Fault::Kind::frame_delay, name, t)) {
      can::Frame g = f;
      g.t_ns += static_cast<std::int64_t>(d->delay_s * 1e9);
      for (int k = 0; k < copies; ++k) delayed_.push_back({g.t_ns, g});
      continue;
    }
    for (int k = 0; k < copies; ++k) kept.push_back(f);
  }
  frames.swap(kept);
}

CruiseInputs Plant::cruise_inputs(double t) {
  CruiseInputs in;
  double t_prev = t - kStepS;
  for (const auto& e : scenario_.events) {
    bool now = e.t_s > t_prev && e.t_s <= t;
    switch (e.kind) {
      case Event::Kind::main_on:
        if (now) main_switch_ = true;
        break;
      case Event::Kind::main_off:
        if (now) main_switch_ = false;
        break;
      case Event::Kind::set: in.buttons.set |= now; break;
      case Event::Kind::resume: in.buttons.resume |= now; break;
      case Event::Kind::cancel: in.buttons.cancel |= now; break;
      case Event::Kind::brake_tap: in.brake_pressed |= t >= e.t_s && t < e.t_s + e.duration_s; break;
      case Event::Kind::gas_override: in.gas_pressed |= t >= e.t_s && t < e.t_s + e.duration_s; break;
    }
  }
  in.main_switch = main_switch_;
  in.speed_mps = dyn_.v;
  in.acc = acc_command_input(acc_reader_.status(), bus_time_ns(), bad_checksums_seen_);
  bad_checksums_seen_ = acc_reader_.status().bad_checksum;
  return in;
}

std::optional<LeaderInfo> Plant::leader_now() const {
  if (!traffic_) return std::nullopt;
  auto l = traffic_->leader_of_ego(EgoState{dyn_.s, dyn_.v, dyn_.a});
  // The traffic moved last at traffic_->time(): carry the leader forward to now.
  if (l) l->gap_m += l->speed_mps * (time_s() - traffic_->time());
  return l;
}

const PlantStep& Plant::step() {
  out_.frames.clear();
  out_.fixes.clear();
  out_.postings.clear();
  ++tick_;
  const double t = time_s();
  const std::int64_t now_ns = bus_time_ns();

  // Delayed controller frames whose time has come reach the car now.
  while (!delayed_.empty() && delayed_.front().due_ns <= now_ns) {
    const can::Frame f = delayed_.front().frame;
    delayed_.pop_front();
    if (f.id == 0x343 && !f.extended) acc_reader_.on_frame(f);
    else out_.frames.push_back(f);
  }

  // Who drives: the cruise when engaged (unless the gas overrides), else the human.
  CruiseInputs cin = cruise_inputs(t);
  cruise_out_ = cruise_.step(cin, kStepS);
  double cmd;
  bool driver_driving = !cruise_out_.accel_cmd_mps2.has_value();
  // The human driver model runs only while it has the car: an engaged cruise overwrites
  // its pedal state below (reset), so a step it would take then has no effect.
  DriverOutputs dout;
  if (driver_driving) {
    std::optional<LeaderInfo> leader = leader_now();
    DriverInputs din;
    din.speed_mps = dyn_.v;
    if (leader) din.lead = DriverLead{leader->gap_m, leader->speed_mps};
    din.road_load_mps2 = road_load_accel(params_, dyn_.v, 0.0);
    dout = driver_.step(din, kStepS);
    cmd = dout.accel_cmd_mps2;
  } else {
    cmd = *cruise_out_.accel_cmd_mps2;
    driver_.reset(cmd);  // the driver's pedals follow, so a takeover has no jump
    cmd = standstill_hold_.step(t, dyn_.v, cmd, acc_reader_.status().release_standstill,
                                params_.standstill_release_delay_s);
  }
  if (driver_driving) standstill_hold_.reset();
  if (cin.gas_pressed) {
    // A gas override: the driver's own pedal wins when it asks for more.
    for (const auto& e : scenario_.events)
      if (e.kind == Event::Kind::gas_override && t >= e.t_s && t < e.t_s + e.duration_s)
        cmd = std::max(cmd, e.pedal_pct / 100.0 * params_.accel_cmd_max_mps2);
  }
  if (cin.brake_pressed) cmd = std::min(cmd, -2.0);

  DynamicsInput<double> din_dyn;
  din_dyn.accel_cmd = cmd;
  din_dyn.grade_rad = route_.grade(dyn_.s);
  // The cruise's command is a net acceleration the PCM compensates road load for; a pedal
  // (the driver's, or one pressed over the cruise) is a propulsion force.
  din_dyn.net_command = !driver_driving && !cin.gas_pressed && !cin.brake_pressed;
  advance(dyn_, din_dyn, params_, kStepS);

  // The other vehicles move at 20 Hz (the radar's rate; human drivers react slower than
  // that) and the detectors sample at 10 Hz: the ego alone needs the 10 ms step.
  if (traffic_ && tick_ % kTrafficEvery == 0) traffic_->step(kStepS * kTrafficEvery, EgoState{dyn_.s, dyn_.v, dyn_.a});
  if (tick_ % kOpsEvery == 0) {
    if (traffic_) ops_->step(t, traffic_->vehicles(), sink_);
    else ops_->step(t, {}, sink_);
  }

  // Radar at its TRACK_A cycle (50 ms); the DSU's lead distance comes from the same update.
  const bool radar_updated = tick_ % 5 == 0 || tick_ == 1;
  if (tick_ % 5 == 0) {
    if (traffic_) {
      radar_scene(*traffic_, EgoState{dyn_.s, dyn_.v, dyn_.a}, scene_);
    } else {
      scene_.lead.reset();
      scene_.others.clear();
    }
    scene_.ego_speed_mps = dyn_.v;
    radar_.step(t, 0.05, scene_, radar_out_);
    if (const Fault* g = active_fault(scenario_.faults, Fault::Kind::radar_ghost, t)) add_ghost(*g, t);
  }
  gps_.step(GpsInput{dyn_.s, dyn_.v}, kStepS, out_.fixes);
  if (const Fault* j = active_fault(scenario_.faults, Fault::Kind::gps_jump, t)) {
    // The receiver reports a position off the truth by the jump (a multipath or a bad fix).
    constexpr double kMetersPerDegree = 6371008.8 * 3.14159265358979323846 / 180.0;
    for (GpsFix& fix : out_.fixes) {
      if (fix.fix_quality == 0) continue;
      const double lat0 = fix.lat_deg;
      fix.lat_deg += j->jump_north_m / kMetersPerDegree;
      fix.lon_deg += j->jump_east_m / (kMetersPerDegree * std::cos(lat0 * 3.14159265358979323846 / 180.0));
    }
  }

  // What the car says on the bus.
  CarBusState& bus = bus_;
  double v_meas = std::max(0.0, dyn_.v + (scenario_.sensors.speed_noise_mps > 0 ? scenario_.sensors.speed_noise_mps * speed_noise_(noise_rng_) : 0.0));
  bus.speed_mps = v_meas;
  bus.wheel_speed_mps.fill(v_meas);
  bus.gas_released = !cin.gas_pressed && !(driver_driving && dout.gas_pressed);
  bus.cruise_active = cruise_out_.cruise_active;
  bus.cruise_state = cruise_out_.cruise_state;
  // ACCEL_NET: what the PCM applies, propulsion plus brake per mass (on the recorded car it
  // reads the command plus the road load it compensates, e.g. 0.1 m/s^2 at a steady 12 m/s).
  bus.accel_net_mps2 = std::min(dyn_.a_pt, max_accel(params_, dyn_.v)) + dyn_.a_br;
  bus.acc_braking = cruise_out_.cruise_active && dyn_.a_br < -kAccBrakingMps2;
  bus.brake_pressed = cin.brake_pressed || (driver_driving && dout.brake_pressed);
  bus.main_on = cruise_out_.main_on;
  bus.set_speed_mps = cruise_out_.set_speed_mps;
  bus.acc_faulted = cruise_out_.acc_faulted;
  bus.gas_pedal_pct = bus.gas_released ? 0.0 : std::clamp(cmd / params_.accel_cmd_max_mps2 * 100.0, 0.0, 100.0);
  bus.lead_distance_m = radar_out_.lead_distance();
  bus.set_button = cin.buttons.set;
  bus.resume_button = cin.buttons.resume;
  bus.cancel_button = cin.buttons.cancel;
  if (radar_updated) {
    for (std::size_t i = 0; i < bus.tracks.size(); ++i) {
      const RadarTrack& r = radar_out_.tracks[i];
      bus.tracks[i] = {r.valid, r.long_dist_m, r.lat_dist_m, r.rel_speed_mps, r.new_track};
    }
  }
  // The emitter's frames come in time order; only delayed ones released above may not.
  const std::size_t released = out_.frames.size();
  emitter_.step(now_ns, bus, out_.frames);
  // The faults act on the new frames only: a released frame already had its delay (and
  // delaying it again while the fault lasts would hold every frame until the fault ends).
  apply_outgoing_faults(out_.frames, t, released);
  if (released > 0)
    std::stable_sort(out_.frames.begin(), out_.frames.end(), [](const can::Frame& a, const can::Frame& b) { return a.t_ns < b.t_ns; });

  // New postings since the last step.
  for (std::size_t i = posted_; i < sink_.postings.size(); ++i) out_.postings.push_back(sink_.postings[i]);
  posted_ = sink_.postings.size();

  state_.t_s = t;
  state_.s_m = dyn_.s;
  state_.mile_marker = route_.mile_marker(std::min(dyn_.s, route_.length_m()));
  state_.v_mps = dyn_.v;
  state_.a_mps2 = dyn_.a;
  state_.applied_cmd_mps2 = cmd;
  state_.cruise = cruise_out_.mode;
  state_.cruise_fault = cruise_out_.fault_reason;
  state_.set_speed_mps = cruise_out_.set_speed_mps;
  state_.driver_driving = driver_driving;
  const std::optional<LeaderInfo> leader = leader_now();
  state_.lead_gap_m = leader ? std::optional<double>(leader->gap_m) : std::nullopt;
  state_.lead_speed_mps = leader ? std::optional<double>(leader->speed_mps) : std::nullopt;
  const Vehicle* pilot = traffic_ ? traffic_->pilot() : nullptr;
  state_.pilot_speed_mps = pilot ? std::optional<double>(pilot->v) : std::nullopt;
  state_.lead_distance_can = radar_out_.lead_distance_m;

  if (end_ == PlantEnd::running) {
    if (leader && leader->gap_m <= 0) {
      end_ = PlantEnd::collision;
      char buf[96];
      std::snprintf(buf, sizeof buf, " at mile marker %.2f (%.1f m/s)", state_.mile_marker, dyn_.v);
      end_reason_ = "collision with vehicle " + std::to_string(leader->id) + buf;
    } else if (dyn_.s >= route_.length_m()) {
      end_ = PlantEnd::route_end;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.2f", route_.mile_marker(route_.length_m()));
      end_reason_ = std::string("reached the end of the route at mile marker ") + buf;
    } else if (t >= scenario_.duration_s - 1e-9) {
      end_ = PlantEnd::scenario_done;
      end_reason_ = "scenario done after " + std::to_string(static_cast<int>(std::lround(t))) + " s";
    }
  }
  return out_;
}

}  // namespace sail::vehicle_model
