#include "sail/bench/lockstep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <variant>

#include <nlohmann/json.hpp>

#include "heap.hpp"
#include "sail/bench/from_log.hpp"
#include "sail/can/log.hpp"
#include "sail/corridor/corridor.hpp"
#include "sail/firmware/firmware.hpp"
#include "sail/firmware/vsl_record.hpp"
#include "sail/vehicle_model/nmea.hpp"
#include "sail/vehicle_model/plant.hpp"
#include "sail/vsl/snapshot.hpp"
#include "sail/text/file.hpp"

namespace sail::bench {

namespace {

std::string read_file(const std::string& path, const char* what) {
  sail::text::FileText f = sail::text::read_file_capped(path);
  if (f.open_failed) throw std::runtime_error(std::string("cannot open ") + what + " " + path);
  if (!f) throw std::runtime_error(std::string(what) + " " + path + ": " + f.problem);
  return std::move(f.text);
}

firmware::FirmwareConfig firmware_config(const LockstepOptions& o) {
  if (!o.firmware_config_path.empty()) {
    try {
      return firmware::FirmwareConfig::from_text(read_file(o.firmware_config_path, "firmware config"));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(o.firmware_config_path + ": " + e.what());
    }
  }
  if (!o.firmware_config_text.empty()) return firmware::FirmwareConfig::from_text(o.firmware_config_text);
  return firmware::FirmwareConfig{};
}

// The VSL feed's gantries from the corridor table the firmware also carries (built once:
// sweeps run many short scenarios, and parsing cost as much as a minute of driving).
const std::vector<vsl::Gantry>& feed_gantries() {
  static const std::vector<vsl::Gantry> gantries = vsl::feed_gantries(corridor::embedded());
  return gantries;
}

// "(1637062200.100000) $GPRMC,...*hh": candump's time stamp, then the sentence.
void write_sentence(std::ostream& out, std::int64_t t_ns, std::string_view sentence) {
  char stamp[40];
  const std::int64_t us = t_ns / 1000;
  std::snprintf(stamp, sizeof stamp, "(%lld.%06lld) ", static_cast<long long>(us / 1'000'000),
                static_cast<long long>(us % 1'000'000));
  out << stamp << sentence << '\n';
}

ControlMode control_mode(const firmware::Telemetry& t) {
  if (!t.controls_allowed) return ControlMode::off;
  if (t.aeb_active) return ControlMode::aeb;
  return t.cbf_active ? ControlMode::cbf : ControlMode::nominal;
}

// A fetch in flight: answered at due_ns.
struct PendingFetch {
  std::int64_t id;
  std::int64_t due_ns;
  const vehicle_model::Fault* fault = nullptr;  // a VSL fault active when it was asked
};

}  // namespace

LockstepResult run_lockstep(const LockstepOptions& o, const LockstepRecorders& rec) {
  keep_heap_mapped();  // see heap.hpp
  vehicle_model::Scenario scenario = vehicle_model::load_scenario(o.scenario_path, o.set_scenario);
  if (o.seed) scenario.seed = *o.seed;
  if (o.duration_s) {
    if (!(*o.duration_s > 0)) throw std::invalid_argument("duration must be > 0 s");
    scenario.duration_s = *o.duration_s;
  }
  for (std::size_t i = 0; i < scenario.faults.size(); ++i)
    if (scenario.faults[i].kind == vehicle_model::Fault::Kind::process_restart)
      throw std::invalid_argument(scenario.source + ": faults[" + std::to_string(i) +
                                  "]: process_restart kills a program: it needs --mode processes (lockstep is one process)");
  vehicle_model::VehicleParams params = vehicle_model::params_for(scenario, o.params_path);
  for (const auto& [key, value] : o.set_params) vehicle_model::set_param(params, key, value, "set_params");
  std::string result_config_json;
  firmware::Firmware firmware(firmware_config(o));
  result_config_json = firmware.config().to_json().dump();
  vehicle_model::Plant plant(scenario, params, vehicle_model::default_route(), o.epoch_ns);

  vsl::PostingLog feed(feed_gantries(), vsl::PostingRules{});
  const std::int64_t snapshot_period_ns = static_cast<std::int64_t>(std::llround(o.snapshot_period_s * 1e9));
  const std::int64_t latency_ns = static_cast<std::int64_t>(std::llround(o.vsl_latency_s * 1e9));
  if (snapshot_period_ns <= 0) throw std::invalid_argument("snapshot period must be > 0 s");
  if (latency_ns < 0) throw std::invalid_argument("VSL latency must be >= 0 s");
  std::string snapshot_json;        // the feed's current snapshot, serialised once per build
  std::int64_t next_build_ns = o.epoch_ns;
  std::uint64_t snapshot_version = 0, firmware_has_version = 0;
  std::vector<PendingFetch> fetches;

  LockstepResult result;
  if (rec.plant) *rec.plant << plant_log_header() << '\n';
  std::vector<FeedPosting> accepted;  // for the events' feed-change start
  // A schedule's postings at t = 0 are on the gantries when the run starts (the plant's
  // traffic operations hand them out at their first 10 Hz step, after the feed's first
  // build); the plant's copy of them later changes nothing.
  if (scenario.vsl.mode == vehicle_model::VslSpec::Mode::schedule)
    for (const auto& p : scenario.vsl.schedule)
      if (p.t_s <= 0) {
        try {
          feed.append(vsl::PostingRequest{p.gantry, p.mph, "bench", "schedule"}, o.epoch_ns);
          accepted.push_back({p.gantry, static_cast<double>(p.mph), 0.0});
        } catch (const std::invalid_argument&) {
          ++result.rejected_postings;
        }
      }
  result.firmware_config_json = result_config_json;
  result.epoch_ns = o.epoch_ns;
  result.run.scenario = scenario.name;
  result.run.seed = scenario.seed;
  result.run.mode = "lockstep";
  result.gantries = corridor::embedded().gantries;

  // The bus of one plant step: the car's frames and the firmware's, written in time order.
  std::vector<can::Frame> step_frames;
  const can::BusName bus_name(o.bus_name);
  firmware::FirmwareOutputs out;
  bool started = false;
  std::size_t next_frame = 0;  // plant frames of this step not yet given to the firmware
  struct SentenceSpan {
    std::int64_t t_ns;
    std::size_t offset, length;  // in sentence_text
  };
  std::string sentence_text;
  std::vector<SentenceSpan> sentences;

  auto now_s = [&](std::int64_t t_ns) { return static_cast<double>(t_ns - o.epoch_ns) * 1e-9; };
  // The plant's cruise as a log: each change of its mode, with the fault's reason.
  vehicle_model::CruiseMode last_cruise = vehicle_model::CruiseMode::off;

  // Answers the oldest fetch in flight (fetches are due in the order they were asked).
  auto answer_fetch = [&]() {
    const PendingFetch pf = fetches.front();
    fetches.erase(fetches.begin());
    firmware::VslResponse r;
    r.id = pf.id;
    using FK = vehicle_model::Fault::Kind;
    const FK fault = pf.fault ? pf.fault->kind : FK::vsl_slow;  // vsl_slow only delays the answer
    if (fault == FK::vsl_down) {
      r.http_status = 0;  // what the shell's libcurl client reports for a server that is not there
      r.error = "connection refused";
    } else if (fault == FK::vsl_error) {
      r.http_status = pf.fault->http_status;
      r.body = "{\"error\": \"fault injected by the scenario\"}";
    } else if (fault == FK::vsl_malformed) {
      r.http_status = 200;  // a body cut off halfway (a proxy that dropped the connection)
      r.body = snapshot_json.substr(0, snapshot_json.size() / 2);
    } else if (firmware_has_version == snapshot_version) {
      r.http_status = 304;  // If-None-Match with the current ETag
      r.not_modified = true;
    } else {
      r.http_status = 200;
      r.body = snapshot_json;
      firmware_has_version = snapshot_version;
      ++result.vsl_snapshots;
    }
    if (rec.vsl) *rec.vsl << firmware::vsl_record_line(r, pf.due_ns, firmware::VslBodyKind::json) << '\n';  // the feed's JSON
    firmware.on_vsl_response(r, pf.due_ns);
  };

  while (plant.end() == vehicle_model::PlantEnd::running) {
    const vehicle_model::PlantStep& ps = plant.step();
    const std::int64_t now = plant.bus_time_ns();
    step_frames.clear();

    // Traffic operations post; the feed rebuilds its snapshot on its own period.
    for (const auto& p : ps.postings) {
      const std::int64_t at = o.epoch_ns + static_cast<std::int64_t>(std::llround(p.t * 1e9));
      try {
        feed.append(vsl::PostingRequest{p.gantry_id, p.mph, "bench", "traffic-ops"}, at);
        accepted.push_back({p.gantry_id, static_cast<double>(p.mph), static_cast<double>(at - o.epoch_ns) * 1e-9});
        ++result.postings;
      } catch (const std::invalid_argument&) {
        ++result.rejected_postings;  // the feed refuses what a real one would (unknown gantry, bad mph)
      }
    }
    while (next_build_ns <= now) {
      snapshot_json = vsl::to_json(feed.snapshot(next_build_ns));
      ++snapshot_version;
      next_build_ns += snapshot_period_ns;
    }

    // GPS sentences of this step (stamped with their epoch time, inside this step): the
    // text of every sentence in one buffer, kept from step to step like the spans.
    sentence_text.clear();
    sentences.clear();
    for (const auto& fix : ps.fixes) {
      std::size_t start = sentence_text.size();
      vehicle_model::append_rmc(sentence_text, fix);
      sentences.push_back({fix.utc_ns, start, sentence_text.size() - start - 2});  // without CR LF
      start = sentence_text.size();
      vehicle_model::append_gga(sentence_text, fix);
      sentences.push_back({fix.utc_ns, start, sentence_text.size() - start - 2});
    }
    std::size_t next_sentence = 0;
    next_frame = 0;
    auto sentence = [&](std::size_t i) {
      return std::string_view(sentence_text).substr(sentences[i].offset, sentences[i].length);
    };

    // Inputs stamped <= t reach the firmware before its step at t, in time order (ties:
    // CAN, then GPS, then HTTP), the order replay_firmware() rebuilds from the recordings.
    auto deliver_upto = [&](std::int64_t t) {
      const std::size_t n_frames = ps.frames.size();
      for (;;) {
        const std::int64_t tg = next_sentence < sentences.size() ? sentences[next_sentence].t_ns : INT64_MAX;
        const std::int64_t tv = fetches.empty() ? INT64_MAX : fetches.front().due_ns;
        // CAN first: every frame up to the next sentence or answer (and t) in one run.
        const std::int64_t frames_upto = std::min({t, tg, tv});
        while (next_frame < n_frames && ps.frames[next_frame].t_ns <= frames_upto) {
          firmware.on_frame(ps.frames[next_frame], ps.frames[next_frame].t_ns);
          ++next_frame;
        }
        const std::int64_t first = std::min(tg, tv);
        if (first > t || first == INT64_MAX) return;
        if (tg == first) {
          const std::string_view s = sentence(next_sentence);
          if (rec.gps) write_sentence(*rec.gps, tg, s);
          firmware.on_nmea(s, tg);
          ++next_sentence;
        } else {
          answer_fetch();
        }
      }
    };

    for (std::int64_t d = started ? firmware.next_deadline_ns() : o.epoch_ns; d <= now;
         d = firmware.next_deadline_ns()) {
      started = true;  // the first step starts the firmware's schedules at scenario time 0
      deliver_upto(d);
      firmware.step(d, out);
      for (auto f : out.frames) {
        f.bus = bus_name;
        plant.on_frame(f);
        if (rec.bus) step_frames.push_back(f);
        if (f.id == 0x343 && !f.extended) ++result.acc_frames;
        ++result.frames;
      }
      if (out.fetch) {
        // The scenario's VSL faults act on the feed as the firmware sees it.
        const vehicle_model::Fault* vf = nullptr;
        for (const auto& f : scenario.faults)
          if (vehicle_model::is_vsl_fault(f.kind) && now_s(d) >= f.start_s && now_s(d) < f.end_s) vf = &f;
        std::int64_t due = d + latency_ns;
        if (vf && vf->kind == vehicle_model::Fault::Kind::vsl_slow) due += static_cast<std::int64_t>(std::llround(vf->delay_s * 1e9));
        // Answers are due in time order (a slow one may be overtaken by a later fetch).
        auto at = std::upper_bound(fetches.begin(), fetches.end(), due,
                                   [](std::int64_t t, const PendingFetch& p) { return t < p.due_ns; });
        fetches.insert(at, PendingFetch{out.fetch->id, due, vf});
        ++result.vsl_fetches;
      }
      for (const auto& line : out.log) result.firmware_log.push_back(line);
    }
    deliver_upto(now);

    if (rec.bus) {
      for (auto f : ps.frames) {
        f.bus = bus_name;
        step_frames.push_back(f);
      }
      std::stable_sort(step_frames.begin(), step_frames.end(),
                       [](const can::Frame& a, const can::Frame& b) { return a.t_ns < b.t_ns; });
      for (const auto& f : step_frames) rec.bus(f);
    }
    result.frames += ps.frames.size();

    // The 10 Hz series: the plant's truth and the firmware's state at the same instant.
    const vehicle_model::PlantState& st = plant.state();
    if (st.cruise != last_cruise) {
      char b[48];
      std::snprintf(b, sizeof b, "t=%.3f cruise: ", st.t_s);
      result.cruise_log.push_back(b + std::string(vehicle_model::to_string(st.cruise)) +
                                 (st.cruise_fault.empty() ? "" : " (" + st.cruise_fault + ")"));
      last_cruise = st.cruise;
    }
    // A collision ends the plant between the 10 Hz samples: its own sample is recorded
    // too, or the series ends on the last sample before it (a gap still > 0) and the
    // analysis counts no collision (the safety sweep counted 2 of the 27 that happened).
    const bool collided = plant.end() == vehicle_model::PlantEnd::collision;
    if (std::llround(st.t_s * 100.0) % 10 == 0 || collided) {
      if (rec.plant) *rec.plant << plant_log_line(st);
      const firmware::Telemetry t = firmware.telemetry(now);
      Sample s;
      s.t_s = st.t_s;
      s.mile_marker = st.mile_marker;
      s.v = st.v_mps;
      // The posted limit only: the driver's set speed before the first posting (or while
      // the feed is stale) is not a limit, and a change from it is not a rise or fall.
      s.v_gr = firmware::follows_vsl(t.why_setpoint) ? t.v_gr : kNaN;
      s.ramp = t.ramp;
      s.u_nom = t.u_nom;
      s.u_safe = t.u_safe;
      s.u_cmd = t.u_cmd;
      s.mode = control_mode(t);
      s.gantry = t.gantry;
      s.lead_gap_m = st.lead_gap_m.value_or(kNaN);
      s.lead_speed_mps = st.lead_speed_mps.value_or(kNaN);
      s.pilot_v = st.pilot_speed_mps.value_or(kNaN);
      s.engaged = t.controls_allowed;
      s.in_corridor = t.in_corridor;
      s.cbf_active = t.cbf_active && t.controls_allowed;
      s.driver_intervened = st.driver_driving || st.cruise != vehicle_model::CruiseMode::engaged;
      s.collision = plant.end() == vehicle_model::PlantEnd::collision;
      s.time_gap_s = st.lead_gap_m && st.v_mps > 0.1 ? *st.lead_gap_m / st.v_mps : kNaN;
      result.samples.push_back(s);
    }
  }

  result.end_reason = plant.end_reason();
  for (const auto& [name, value] : firmware.counters().items()) result.firmware_counters.emplace_back(std::string(name), value);
  result.collision = plant.end() == vehicle_model::PlantEnd::collision;
  result.run.simulated_s = plant.time_s();
  AnalysisConfig cfg = o.analysis;
  if (cfg.gantry_mile_markers.empty()) cfg.gantry_mile_markers = gantry_mile_markers(result.gantries);
  cfg.gantry_threshold_mi = firmware.config().gps2vsl.threshold_mi;
  if (cfg.postings.empty()) cfg.postings = std::move(accepted);
  cfg.cbf_t_min_s = firmware.config().chain.cbf.t_min_s;
  cfg.cbf_s_min_m = firmware.config().chain.cbf.s_min_m;
  // The car's lag before braking bites: dead time, the brake path's extra delay and its
  // first-order lag (which, for a step, loses the same distance as a delay of tau).
  cfg.avoid_lag_s = params.actuator_dead_time_s + params.brake_activation_delay_s + params.brake_tau_s;
  if (cfg.hazards.empty()) {
    if (scenario.traffic.lead && scenario.traffic.lead->brake)
      cfg.hazards.push_back({Hazard::Kind::lead_brake, scenario.traffic.lead->brake_t_s, scenario.traffic.lead->decel_mps2,
                             scenario.traffic.lead->to_speed_mps});
    for (const auto& c : scenario.traffic.cut_ins) cfg.hazards.push_back({Hazard::Kind::cut_in, c.t_s, 0.0, 0.0});
  }
  result.analysis = analyse(result.samples, cfg);
  result.analysis_config = std::move(cfg);
  return result;
}

void write_reports(const LockstepResult& r, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream j(dir / "report.json", std::ios::binary);
    if (!j) throw std::runtime_error("cannot write " + (dir / "report.json").string());
    j << report_json_text(make_report_json(r.run, r.analysis));
  }
  HtmlOptions h;
  h.gantries = r.gantries;
  h.postings = r.analysis_config.postings;
  if (!r.firmware_config_json.empty())
    h.gantry_threshold_mi = nlohmann::json::parse(r.firmware_config_json).at("gps2vsl").at("threshold_mi").get<double>();
  std::ofstream html(dir / "report.html", std::ios::binary);
  if (!html) throw std::runtime_error("cannot write " + (dir / "report.html").string());
  html << make_report_html(r.run, r.analysis, r.samples, h);
}

void write_run_logs(const LockstepResult& r, const std::filesystem::path& dir) {
  std::ofstream fl(dir / "firmware.log", std::ios::binary);
  for (const auto& line : r.firmware_log) fl << line << '\n';
  for (const auto& [name, value] : r.firmware_counters) fl << "counter " << name << '=' << value << '\n';
  std::ofstream pl(dir / "cruise.log", std::ios::binary);
  for (const auto& line : r.cruise_log) pl << line << '\n';
  pl << "end: " << r.end_reason << '\n';
}

LockstepResult run_lockstep_to_dir(const LockstepOptions& o, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const auto t0 = std::chrono::steady_clock::now();
  auto bus = can::open_log_writer((dir / "bus.log").string(), can::LogFormat::candump);
  std::ofstream gps(dir / "gps.nmea", std::ios::binary);
  std::ofstream vsl(dir / "vsl.jsonl", std::ios::binary);
  std::ofstream plant_csv(dir / "plant.csv", std::ios::binary);
  if (!gps || !vsl || !plant_csv) throw std::runtime_error("cannot write into " + dir.string());
  LockstepRecorders rec;
  rec.bus = [&](const can::Frame& f) { bus->write(f); };
  rec.gps = &gps;
  rec.vsl = &vsl;
  rec.plant = &plant_csv;
  LockstepResult r = run_lockstep(o, rec);
  bus->close();
  gps.close();
  vsl.close();
  plant_csv.close();
  write_timeseries_file(dir / "timeseries.csv", r.samples);
  write_run_logs(r, dir);
  r.run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_reports(r, dir);
  nlohmann::json run;
  run["format"] = "sail.bench_run/1";
  run["scenario"] = r.run.scenario;
  run["scenario_path"] = o.scenario_path;
  run["seed"] = r.run.seed;
  run["mode"] = r.run.mode;
  run["epoch_ns"] = r.epoch_ns;
  run["simulated_s"] = r.run.simulated_s;
  run["snapshot_period_s"] = o.snapshot_period_s;
  run["vsl_latency_s"] = o.vsl_latency_s;
  run["firmware_config"] = nlohmann::json::parse(r.firmware_config_json);
  // What `sail-bench report DIR` needs beside the logs to rebuild the same figures.
  run["analysis"] = analysis_context_json(r.analysis_config);
  if (!o.set_params.empty()) {
    nlohmann::json set = nlohmann::json::object();
    for (const auto& [key, value] : o.set_params) set[key] = value;
    run["set_params"] = set;
  }
  if (!o.set_scenario.empty()) {
    nlohmann::json set = nlohmann::json::object();
    for (const auto& [key, value] : o.set_scenario) std::visit([&](const auto& v) { set[key] = v; }, value);
    run["set_scenario"] = set;
  }
  std::ofstream rj(dir / "run.json", std::ios::binary);
  rj << run.dump(2) << '\n';
  return r;
}

}  // namespace sail::bench
