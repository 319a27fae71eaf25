// sail-bench-firmware: the firmware's latency, measured end to end.
//   latency  a SPEED frame's arrival at the firmware's bus -> the ACC_CONTROL that uses it
//            (the first one sent after it), p50/p99 over --cycles cycles; the firmware is
//            the real shell loop (run_firmware) on sim: (in process, real clock) or on
//            udp:// loopback; each cycle sends SPEED at a random phase of the 30 Hz grid,
//            so the figure includes the wait for the next ACC_CONTROL slot (up to 33 ms)
//   jitter   |ACC_CONTROL period - 1/30 s| at the receiver, p50/p99/max
//   core     wall time of one 10 ms lockstep step of the pure core with the car's frames
// Usage: sail-bench-firmware [--transport sim|udp|both] [--cycles N] [--realtime PRIO] [--json FILE]
//   --realtime PRIO runs the firmware loop (shell.realtime_priority) and the car side with
//   SCHED_FIFO, as on the Pi; without it a loaded machine's scheduler dominates the jitter.
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"
#include "sail/firmware/shell.hpp"

namespace {

using sail::can::Frame;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())) - 1));
  return v[i];
}

Frame speed_frame(double kph) {
  const auto& c = sail::firmware::project_codec();
  auto r = c.encode("SPEED", {{"SPEED", kph}});
  sail::can::apply_checksum(r.frame, *c.find("SPEED"));
  return r.frame;
}

struct Result {
  std::string transport;
  std::vector<double> latency_ms, jitter_ms;
};

Result measure(const std::string& transport, int cycles, int priority) {
  Result res;
  res.transport = transport;
  std::unique_ptr<sail::can::Bus> car;
  std::string fw_uri;
  if (transport == "sim") {
    car = sail::can::open_bus("sim:bench_firmware");
    fw_uri = "sim:bench_firmware";
  } else {
    car = sail::can::open_bus("udp://127.0.0.1:0");
    fw_uri = "udp://127.0.0.1:0?peer=" + car->uri().substr(6);
  }
  sail::firmware::FirmwareConfig cfg;
  cfg.telemetry_can = false;
  cfg.shutdown_cancel_s = 0;
  cfg.realtime_priority = priority;
  if (priority > 0) {
    // The car side too, so the receiver's timestamps are not the scheduler's.
    sched_param sp{};
    sp.sched_priority = priority;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  }
  std::atomic<bool> stop{false};
  std::ostringstream quiet;
  std::thread fw([&] {
    sail::firmware::ShellOptions o;
    o.bus_uri = fw_uri;
    o.vsl_url = "none";
    sail::firmware::run_firmware(o, cfg, stop, quiet);
  });
  sail::can::Clock& clock = car->clock();
  // A receiver thread stamps every ACC_CONTROL as it arrives (udp stamps at read time, so
  // the reader must never sleep); the main thread sends SPEED at random phases.
  std::mutex mu;
  std::condition_variable cv;
  std::vector<std::int64_t> arrivals;
  std::atomic<bool> rx_stop{false};
  std::thread rx([&] {
    if (priority > 0) {
      sched_param sp{};
      sp.sched_priority = priority;
      pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    }
    while (!rx_stop) {
      auto f = car->receive(clock.now_ns() + 50'000'000LL);
      if (!f || f->id != 0x343) continue;
      std::lock_guard<std::mutex> lock(mu);
      arrivals.push_back(f->t_ns);
      cv.notify_all();
    }
  });
  auto wait_acc_after = [&](std::int64_t t) -> std::int64_t {
    std::unique_lock<std::mutex> lock(mu);
    const bool ok = cv.wait_for(lock, std::chrono::seconds(2), [&] { return !arrivals.empty() && arrivals.back() >= t; });
    if (!ok) {
      std::fprintf(stderr, "sail-bench-firmware: no ACC_CONTROL on %s\n", transport.c_str());
      std::exit(1);
    }
    return *std::lower_bound(arrivals.begin(), arrivals.end(), t);
  };
  std::mt19937_64 rng(7);
  const double period_ns = 1e9 / 30.0;
  std::uniform_real_distribution<double> phase(0.0, period_ns);
  std::int64_t last_acc = wait_acc_after(0);  // udp: the first datagram also tells the car its peer
  for (int k = 0; k < cycles; ++k) {
    clock.sleep_until(last_acc + static_cast<std::int64_t>(phase(rng)));
    Frame s = speed_frame(50.0 + (k % 100) * 0.01);
    const std::int64_t t_send = clock.now_ns();
    car->send(s);
    last_acc = wait_acc_after(t_send);
    res.latency_ms.push_back(static_cast<double>(last_acc - t_send) * 1e-6);
  }
  rx_stop = true;
  rx.join();
  std::vector<double> periods;
  for (std::size_t i = 1; i < arrivals.size(); ++i) periods.push_back(static_cast<double>(arrivals[i] - arrivals[i - 1]));
  stop = true;
  fw.join();
  for (double p : periods) res.jitter_ms.push_back(std::abs(p - period_ns) * 1e-6);
  return res;
}

double core_step_ns() {
  using namespace std::chrono;
  sail::firmware::Firmware fw;
  const auto& c = sail::firmware::project_codec();
  auto pcm = c.encode("PCM_CRUISE", {{"CRUISE_STATE", 8.0}, {"GAS_RELEASED", 1.0}});
  sail::can::apply_checksum(pcm.frame, *c.find("PCM_CRUISE"));
  const Frame speed = speed_frame(90.0);
  sail::firmware::FirmwareOutputs out;
  const int steps = 200000;
  const auto t0 = steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k) * 10'000'000;
    fw.on_frame(speed, t);
    fw.on_frame(pcm.frame, t);
    fw.step(t, out);
  }
  return static_cast<double>(duration_cast<nanoseconds>(steady_clock::now() - t0).count()) / steps;
}

}  // namespace

int main(int argc, char** argv) {
  std::string transport = "both", json;
  int cycles = 10000;
  int priority = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--transport" && i + 1 < argc) transport = argv[++i];
    else if (a == "--cycles" && i + 1 < argc) cycles = std::atoi(argv[++i]);
    else if (a == "--json" && i + 1 < argc) json = argv[++i];
    else if (a == "--realtime" && i + 1 < argc) priority = std::atoi(argv[++i]);
    else if (a == "--help" || a == "-h") {
      std::puts("sail-bench-firmware [--transport sim|udp|both] [--cycles N (10000)] [--realtime PRIO] [--json FILE]\n"
                "SPEED -> ACC_CONTROL latency p50/p99 and ACC_CONTROL period jitter of the real shell loop,\n"
                "and the pure core's step time. Exit codes: 0 ok, 1 failure, 2 usage.");
      return 0;
    } else {
      std::fprintf(stderr, "sail-bench-firmware: unknown argument %s (see --help)\n", a.c_str());
      return 2;
    }
  }
  if (cycles < 1 || (transport != "sim" && transport != "udp" && transport != "both")) {
    std::fprintf(stderr, "sail-bench-firmware: --transport sim|udp|both, --cycles >= 1\n");
    return 2;
  }
  std::string out = "{";
  const double step_ns = core_step_ns();
  std::printf("core: %.0f ns per 10 ms step (SPEED + PCM_CRUISE in, ACC_CONTROL at 30 Hz out): %.0fx real time\n",
              step_ns, 1e7 / step_ns);
  char buf[512];
  std::snprintf(buf, sizeof buf, "\"core_step_ns\": %.1f, \"realtime_priority\": %d", step_ns, priority);
  out += buf;
  for (const std::string t : {"sim", "udp"}) {
    if (transport != "both" && transport != t) continue;
    const Result r = measure(t, cycles, priority);
    std::printf("%s: SPEED -> ACC_CONTROL latency over %zu cycles: p50 %.3f ms, p99 %.3f ms, max %.3f ms; "
                "ACC_CONTROL period jitter over %zu periods: p50 %.3f ms, p99 %.3f ms, max %.3f ms\n",
                t.c_str(), r.latency_ms.size(), quantile(r.latency_ms, 0.5), quantile(r.latency_ms, 0.99),
                quantile(r.latency_ms, 1.0), r.jitter_ms.size(), quantile(r.jitter_ms, 0.5), quantile(r.jitter_ms, 0.99),
                quantile(r.jitter_ms, 1.0));
    std::snprintf(buf, sizeof buf,
                  ", \"%s\": {\"cycles\": %zu, \"latency_p50_ms\": %.4f, \"latency_p99_ms\": %.4f, \"latency_max_ms\": %.4f, "
                  "\"jitter_p50_ms\": %.4f, \"jitter_p99_ms\": %.4f, \"jitter_max_ms\": %.4f}",
                  t.c_str(), r.latency_ms.size(), quantile(r.latency_ms, 0.5), quantile(r.latency_ms, 0.99),
                  quantile(r.latency_ms, 1.0), quantile(r.jitter_ms, 0.5), quantile(r.jitter_ms, 0.99),
                  quantile(r.jitter_ms, 1.0));
    out += buf;
  }
  out += "}\n";
  if (!json.empty()) std::ofstream(json) << out;
  return 0;
}
