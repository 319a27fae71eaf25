// sail-plant: the RAV4 and its world against whatever controller is on the bus.
#include <CLI/CLI.hpp>

#include <curl/curl.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/can/log.hpp"
#include "sail/cli/exit.hpp"
#include "sail/cli/numbers.hpp"
#include "sail/cli/signals.hpp"
#include "sail/vehicle_model/gps_output.hpp"
#include "sail/vehicle_model/nmea.hpp"
#include "sail/vehicle_model/plant.hpp"
#include "sail/vehicle_model/plant_log.hpp"
#include "sail/text/file.hpp"

using namespace sail;

namespace {

struct Args {
  std::string bus, gps, scenario, params, log, record, postings, vsl_url, vsl_token_file, gps_log;
  bool realtime = false;
  double duration = 0;
  double wait_for_controller = 0;  // s; 0: start at once
};

// Exit status when --wait-for-controller ran out with no ACC_CONTROL on the bus.
constexpr int kNoController = 4;

// Holds the scenario clock at zero until the controller's first ACC_CONTROL (0x343) is on
// the bus, or `timeout_s` passes: on a bench the controller is another machine (a Pi
// with sail-firmware) that may start before or after the plant, and a scenario that ran
// while nobody drove would measure nothing. The car sends nothing while it waits (the
// firmware sends ACC_CONTROL at its rate from its first step, whatever it hears).
// Returns the seconds waited, or nullopt on timeout or a stop signal.
std::optional<double> wait_for_acc_control(can::Bus& bus, can::Clock& clock, double timeout_s) {
  const std::int64_t start = clock.now_ns();
  const std::int64_t until = start + static_cast<std::int64_t>(timeout_s * 1e9);
  while (!sail::cli::stop_requested()) {
    const std::int64_t now = clock.now_ns();
    if (now >= until) return std::nullopt;
    // Short slices, so a Ctrl-C is seen within 100 ms.
    if (auto f = bus.receive(std::min(until, now + 100'000'000)); f && f->id == 0x343 && !f->extended)
      return static_cast<double>(clock.now_ns() - start) * 1e-9;
  }
  return std::nullopt;
}

std::string read_token(const std::string& path) {
  sail::text::FileText f = sail::text::read_file_capped(path, 64 * 1024);
  if (f.open_failed) throw std::runtime_error(path + ": cannot read the VSL token file");
  if (!f) throw std::runtime_error(path + ": " + f.problem);
  std::string t = std::move(f.text);
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.erase(t.begin());
  if (t.empty()) throw std::runtime_error(path + ": the VSL token file is empty");
  return t;
}

// Posts the traffic operations' postings to sail-vsl (POST /vsl/postings, bearer token) on
// its own thread: the real-time loop only queues a body, so a slow server (SQLite fsyncs
// each POST) never delays the car's frames. One POST per plant step that has postings (a
// JSON list), in order. Failures are logged and counted, not fatal: a real traffic
// operations centre does not stop the traffic when its feed is down.
class VslPoster {
 public:
  VslPoster(std::string base_url, std::string token)
      : url_(std::move(base_url)), auth_("Authorization: Bearer " + token) {
    while (!url_.empty() && url_.back() == '/') url_.pop_back();
    url_ += "/vsl/postings";
    curl_global_init(CURL_GLOBAL_DEFAULT);
    worker_ = std::thread([this] { loop(); });
  }
  ~VslPoster() { finish(std::chrono::seconds(5)); }
  VslPoster(const VslPoster&) = delete;
  VslPoster& operator=(const VslPoster&) = delete;

  void post(std::string body) {
    {
      std::lock_guard lk(mu_);
      queue_.push_back(std::move(body));
    }
    cv_.notify_one();
  }
  // Sends what is queued (waiting at most `grace`), then stops the thread.
  void finish(std::chrono::milliseconds grace) {
    if (!worker_.joinable()) return;
    {
      std::unique_lock lk(mu_);
      cv_done_.wait_for(lk, grace, [&] { return queue_.empty() && !busy_; });
      stop_ = true;
    }
    cv_.notify_one();
    worker_.join();
    std::fprintf(stderr, "sail-plant: VSL postings: %llu POSTs accepted, %llu failed, %zu not sent\n",
                 static_cast<unsigned long long>(ok_), static_cast<unsigned long long>(failed_), queue_.size());
    curl_global_cleanup();
  }

 private:
  void loop() {
    CURL* curl = curl_easy_init();
    curl_slist* headers = curl_slist_append(nullptr, "Content-Type: application/json");
    headers = curl_slist_append(headers, auth_.c_str());
    while (true) {
      std::string body;
      {
        std::unique_lock lk(mu_);
        cv_.wait(lk, [&] { return stop_ || !queue_.empty(); });
        if (queue_.empty() || stop_) break;
        body = std::move(queue_.front());
        queue_.pop_front();
        busy_ = true;
      }
      std::string response;
      curl_easy_reset(curl);
      curl_easy_setopt(curl, CURLOPT_URL, url_.c_str());
      curl_easy_setopt(curl, CURLOPT_HTTPHEADER, headers);
      curl_easy_setopt(curl, CURLOPT_POSTFIELDS, body.c_str());
      curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE, static_cast<long>(body.size()));
      curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS, 2000L);
      curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, 5000L);
      curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
      curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, +[](char* p, size_t sz, size_t n, void* ud) -> size_t {
        static_cast<std::string*>(ud)->append(p, sz * n);
        return sz * n;
      });
      curl_easy_setopt(curl, CURLOPT_WRITEDATA, &response);
      const CURLcode rc = curl_easy_perform(curl);
      long status = 0;
      curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &status);
      if (rc == CURLE_OK && status >= 200 && status < 300) {
        ++ok_;
      } else {
        ++failed_;
        while (!response.empty() && (response.back() == '\n' || response.back() == '\r')) response.pop_back();
        std::fprintf(stderr, "sail-plant: POST %s failed: %s%s%s\n", url_.c_str(),
                     rc != CURLE_OK ? curl_easy_strerror(rc) : ("HTTP " + std::to_string(status)).c_str(),
                     response.empty() ? "" : ": ", response.c_str());
      }
      {
        std::lock_guard lk(mu_);
        busy_ = false;
      }
      cv_done_.notify_all();
    }
    curl_slist_free_all(headers);
    curl_easy_cleanup(curl);
  }

  std::string url_, auth_;
  std::mutex mu_;
  std::condition_variable cv_, cv_done_;
  std::deque<std::string> queue_;
  bool stop_ = false, busy_ = false;
  std::uint64_t ok_ = 0, failed_ = 0;  // touched by the worker only (read after join)
  std::thread worker_;
};

// "(1637062200.100000) $GPRMC,...*hh": candump's time stamp, then the sentence.
void write_sentences(std::FILE* out, std::int64_t t_ns, const std::string& both) {
  const std::int64_t us = t_ns / 1000;
  std::size_t start = 0;
  while (start < both.size()) {
    std::size_t end = both.find("\r\n", start);
    if (end == std::string::npos) end = both.size();
    if (end > start)
      std::fprintf(out, "(%lld.%06lld) %.*s\n", static_cast<long long>(us / 1'000'000),
                   static_cast<long long>(us % 1'000'000), static_cast<int>(end - start), both.data() + start);
    start = end + 2;
  }
}

int run(const Args& a) {
  vehicle_model::Scenario scenario = vehicle_model::load_scenario(a.scenario);
  if (a.duration > 0) scenario.duration_s = a.duration;
  vehicle_model::VehicleParams params = vehicle_model::params_for(scenario, a.params);
  vehicle_model::Route route = vehicle_model::default_route(vehicle_model::Direction::westbound);

  std::unique_ptr<can::Bus> bus;
  can::SimClock sim_clock(1'668'598'200'000'000'000LL);  // 2022-11-16 11:30 UTC, a morning run
  if (!a.bus.empty()) {
    can::BusOptions bo;
    if (!a.realtime) bo.clock = &sim_clock;
    bus = can::open_bus(a.bus, bo);
  }
  can::Clock& clock = a.realtime ? (bus ? bus->clock() : can::RealClock::instance()) : static_cast<can::Clock&>(sim_clock);
  std::unique_ptr<vehicle_model::GpsOutput> gps;
  if (!a.gps.empty()) {
    gps = vehicle_model::open_gps_output(a.gps);
    if (!gps->reader_path().empty()) std::fprintf(stderr, "sail-plant: GPS NMEA on %s\n", gps->reader_path().c_str());
  }
  std::unique_ptr<can::LogWriter> recorder;
  if (!a.record.empty()) recorder = can::open_log_writer(a.record, can::format_from_extension(a.record).value_or(can::LogFormat::candump));
  std::FILE* log = nullptr;
  if (!a.log.empty()) {
    log = a.log == "-" ? stdout : std::fopen(a.log.c_str(), "w");
    if (!log) throw std::runtime_error(a.log + ": cannot open for writing");
    std::fprintf(log, "%s\n", std::string(vehicle_model::plant_log_header()).c_str());
  }
  std::FILE* postings = nullptr;
  if (!a.postings.empty()) {
    postings = std::fopen(a.postings.c_str(), "w");
    if (!postings) throw std::runtime_error(a.postings + ": cannot open for writing");
  }

  std::FILE* gps_log = nullptr;
  if (!a.gps_log.empty()) {
    gps_log = std::fopen(a.gps_log.c_str(), "w");
    if (!gps_log) throw std::runtime_error(a.gps_log + ": cannot open for writing");
  }
  std::unique_ptr<VslPoster> poster;
  if (!a.vsl_url.empty()) {
    if (a.vsl_token_file.empty()) throw std::invalid_argument("--vsl-url needs --vsl-token-file (sail-vsl serve's bearer token)");
    poster = std::make_unique<VslPoster>(a.vsl_url, read_token(a.vsl_token_file));
  }

  sail::cli::stop_on_signals({.restart_calls = true});
  if (a.wait_for_controller > 0) {
    if (!bus || !a.realtime) throw std::invalid_argument("--wait-for-controller needs --bus and --realtime");
    std::fprintf(stderr, "sail-plant: waiting up to %.0f s for the controller's ACC_CONTROL (0x343) on %s before starting the scenario clock\n",
                 a.wait_for_controller, bus->uri().c_str());
    const auto waited = wait_for_acc_control(*bus, clock, a.wait_for_controller);
    if (!waited) {
      if (sail::cli::stop_requested()) {
        std::fprintf(stderr, "sail-plant: stopped by a signal while waiting for the controller\n");
        return 0;
      }
      std::fprintf(stderr,
                   "sail-plant: no ACC_CONTROL (0x343) on %s within %.0f s: is the controller running, on this bus, at "
                   "its bit rate? (candump shows what is on the bus)\n",
                   bus->uri().c_str(), a.wait_for_controller);
      return kNoController;
    }
    std::fprintf(stderr, "sail-plant: ACC_CONTROL after %.1f s: the scenario clock starts\n", *waited);
  }
  const std::int64_t t0 = clock.now_ns();
  vehicle_model::Plant plant(scenario, params, route, t0);
  std::fprintf(stderr, "sail-plant: %s, %.0f s from mile marker %.2f%s\n", scenario.name.c_str(), scenario.duration_s,
               scenario.start_mile_marker, a.realtime ? " in real time" : " in simulated time");
  std::uint64_t frames_sent = 0;
  while (plant.end() == vehicle_model::PlantEnd::running && !sail::cli::stop_requested()) {
    const std::int64_t deadline = plant.bus_time_ns() + 10'000'000;
    if (bus) {
      // Everything the controller sent until this step's time reaches the car first.
      while (auto f = bus->receive(a.realtime ? deadline : plant.bus_time_ns())) {
        plant.on_frame(*f);
        if (recorder) recorder->write(*f);
      }
    }
    if (a.realtime) clock.sleep_until(deadline);
    else sim_clock.advance_to(deadline);
    const vehicle_model::PlantStep& out = plant.step();
    for (const auto& f : out.frames) {
      if (bus) bus->send(f);
      if (recorder) {
        can::Frame g = f;
        g.bus = can::BusName(bus ? bus->name() : "vcan0");
        recorder->write(g);
      }
      ++frames_sent;
    }
    if (gps || gps_log)
      for (const auto& fix : out.fixes) {
        const std::string both = vehicle_model::format_epoch(fix);
        if (gps) gps->write(both);
        if (gps_log) write_sentences(gps_log, fix.utc_ns, both);
      }
    if (postings)
      for (const auto& p : out.postings) std::fprintf(postings, "{\"t_s\": %.3f, \"gantry\": %d, \"mph\": %d}\n", p.t, p.gantry_id, p.mph);
    if (poster && !out.postings.empty()) {
      std::string body = "[";
      for (const auto& p : out.postings)
        body += (body.size() > 1 ? ", " : "") + std::string("{\"gantry\": ") + std::to_string(p.gantry_id) +
                ", \"mph\": " + std::to_string(p.mph) + ", \"source\": \"sail-plant\", \"operator\": \"traffic-ops\"}";
      poster->post(body + "]");
    }
    const vehicle_model::PlantState& s = plant.state();
    if (log && std::lround(s.t_s * 100) % 10 == 0) std::fputs(vehicle_model::plant_log_line(s).c_str(), log);
  }
  if (recorder) recorder->close();
  if (gps_log) std::fclose(gps_log);
  if (poster) poster->finish(std::chrono::seconds(5));
  if (log && log != stdout) std::fclose(log);
  if (postings) std::fclose(postings);
  const vehicle_model::PlantState& s = plant.state();
  std::string why = sail::cli::stop_requested() ? "stopped by a signal" : plant.end_reason();
  std::fprintf(stderr, "sail-plant: ended: %s; t %.1f s, mile marker %.2f, %llu frames sent, cruise %s%s%s\n", why.c_str(),
               s.t_s, s.mile_marker, static_cast<unsigned long long>(frames_sent), std::string(vehicle_model::to_string(s.cruise)).c_str(),
               s.cruise_fault.empty() ? "" : ": ", s.cruise_fault.c_str());
  return plant.end() == vehicle_model::PlantEnd::collision ? 3 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "sail-plant: the 2020 RAV4 plant emulator (dynamics, cruise, radar lead and traffic on westbound I-24, GPS)\n"
      "against whatever controller is on the bus. It sends the car's CAN messages at their cycle times and\n"
      "applies the ACCEL_CMD of ACC_CONTROL by the car's rules.\n"
      "Examples:\n"
      "  sail-plant --bus socketcan:can0 --gps pty:/tmp/gps --scenario vehicle_model/scenarios/i24_morning.json --realtime\n"
      "  sail-plant --scenario step_up --duration 60 --record plant.log --log state.csv   # a shipped scenario by name\n"
      "  sail-plant --bus udp://127.0.0.1:20000?peer=127.0.0.1:20001 --gps pty:/tmp/gps --realtime \\\n"
      "      --scenario step_up.json --vsl-url http://127.0.0.1:8080 --vsl-token-file token   # postings to sail-vsl\n"
      "Exit status: 0 when the scenario or route ends (or a signal stopped it), 3 after a collision, 4 when\n"
      "--wait-for-controller ran out with no ACC_CONTROL, 1 on errors, 2 on usage errors.",
      "sail-plant"};
  app.set_version_flag("--version", std::string("sail-plant ") + SAIL_VERSION);
  Args a;
  app.add_option("--bus", a.bus, "Bus URI: socketcan:IFACE, udp://HOST:PORT?peer=HOST:PORT, sim:NAME (none: no bus)");
  app.add_option("--gps", a.gps, "GPS NMEA output: pty:[LINK], serial:DEV?baud=N, tcp://IP:PORT, file:PATH, -");
  app.add_option("--scenario", a.scenario,
                 "Scenario: a JSON file, or a shipped scenario's name (step_up, i24_morning: vehicle_model/scenarios)")
      ->required()
      ->transform(CLI::Validator(
          [](std::string& arg) {
            try {
              arg = sail::vehicle_model::resolve_scenario_path(arg);
              return std::string();
            } catch (const std::exception& e) {
              return std::string(e.what());
            }
          },
          "FILE|NAME"));
  app.add_option("--params", a.params, "Vehicle params JSON (default: the scenario's, else the built-in RAV4 defaults)");
  app.add_flag("--realtime", a.realtime, "Run in real time on the bus's clock (default: simulated time, as fast as it goes)");
  app.add_option("--duration", a.duration, "Override the scenario's duration (s)")->check(sail::cli::finite_above(0, 86400));
  app.add_option("--log", a.log, "10 Hz state CSV (t, mile marker, speed, command, cruise, lead...); - for stdout");
  app.add_option("--record", a.record, "Record the bus (the car's frames and what it receives) to a log (.log candump, .asc, .blf, .csv)");
  app.add_option("--postings", a.postings, "Write the traffic operations' VSL postings as JSON lines");
  app.add_option("--vsl-url", a.vsl_url,
                 "Also POST each step's postings to sail-vsl at this base URL (http://HOST:PORT; POST /vsl/postings,\n"
                 "a JSON list, source sail-plant), from a thread of their own so the car's timing never waits");
  app.add_option("--vsl-token-file", a.vsl_token_file, "File holding sail-vsl serve's bearer token (with --vsl-url)");
  app.add_option("--wait-for-controller", a.wait_for_controller,
                 "SECONDS: hold the scenario clock (the car silent) until the controller's first ACC_CONTROL is on the\n"
                 "bus; exit 4 when none comes within SECONDS (bench HIL: the controller is another machine)")
      ->check(sail::cli::finite_above(0, 86400));
  app.add_option("--gps-log", a.gps_log, "Write every NMEA sentence as \"(seconds) sentence\" lines (bench gps.nmea)");
  if (auto rc = sail::cli::parse(app, argc, argv)) return *rc;
  return sail::cli::run("sail-plant", [&] { return run(a); });
}
