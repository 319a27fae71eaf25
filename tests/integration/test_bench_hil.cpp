// sail-bench run --mode hil on this host: the bench PC's side (sail-vsl serve, sail-plant
// waiting for the controller) with the controller bridged over a udp:// pair, as a Pi
// would be through cannelloni. The host's sail-firmware plays the Pi, started by the test
// after the bench, as an operator would. The same topology on a real SocketCAN bus with
// the aarch64 firmware under qemu-aarch64 is tests/qemu/bench_hil.sh (cross tree).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace sail::test;
using nlohmann::json;

namespace {

bool have_programs() { return built({"sail-bench", "sail-plant", "sail-firmware", "sail-vsl"}); }

// Ports of this test process's own (two suites of this binary may run at once under ctest).
int base_port() { return 30000 + static_cast<int>(::getpid() % 5000) * 4; }

std::string bench_end(int port) { return "udp://127.0.0.1:" + std::to_string(port) + "?peer=127.0.0.1:" + std::to_string(port + 1); }
std::string pi_end(int port) { return "udp://127.0.0.1:" + std::to_string(port + 1) + "?peer=127.0.0.1:" + std::to_string(port); }

}  // namespace

TEST(BenchHil, AControllerThatNeverSendsIsAClearErrorAfterTheTimeout) {
  if (!have_programs()) GTEST_SKIP() << "sail-bench, sail-plant, sail-firmware or sail-vsl is not built";
  TempDir d;
  const int port = base_port();
  const auto r = run(bin("sail-bench") + " run step_up --mode hil --bus '" + bench_end(port) + "' --gps pty:" + (d / "gps") +
                     " --vsl-listen 127.0.0.1:0 --controller-timeout 2 --duration 10 --out " + (d / "out"));
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("sail-bench: waiting up to 2 s for the controller's ACC_CONTROL on " + bench_end(port) +
                       " (GPS out on pty:" + (d / "gps") + "; its VSL URL: http://<this machine>:"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("sail-bench: run failed: no ACC_CONTROL from the controller on " + bench_end(port) +
                       " within 2 s: is sail-firmware running on the Pi (systemctl status sail-firmware), sending to "
                       "this machine's end of the udp:// pair?\n"),
            std::string::npos)
      << r.err;
  const std::string plant = slurp(d.path / "out/logs/sail-plant.stderr");
  EXPECT_NE(plant.find("sail-plant: no ACC_CONTROL (0x343) on " + bench_end(port) + " within 2 s: "), std::string::npos)
      << plant;
  // The car never started: no state row, no frame of its own on the bus.
  EXPECT_EQ(plant.find("sail-plant: step_up,"), std::string::npos) << plant;
  EXPECT_NE(slurp(d.path / "out/logs/sail-vsl.stderr").find("sail-vsl: stopped\n"), std::string::npos);
}

TEST(BenchHil, TheScenarioClockStartsAtTheControllersFirstAccControl) {
  if (!have_programs()) GTEST_SKIP() << "sail-bench, sail-plant, sail-firmware or sail-vsl is not built";
  TempDir d;
  const int port = base_port() + 2;
  const int http = base_port() + 3;
  // The bench first; the "Pi" 2 s after the plant's GPS pty is there (the plant opens it
  // just before it starts waiting), so the plant has waited at least that long.
  const std::string bench = bin("sail-bench") + " run step_up --mode hil --seed 4 --bus '" + bench_end(port) +
                            "' --gps pty:" + (d / "gps") + " --vsl-listen 127.0.0.1:" + std::to_string(http) +
                            " --controller-timeout 30 --duration 12 --out " + (d / "out");
  const std::string pi = bin("sail-firmware") + " --bus '" + pi_end(port) + "' --gps pty:" + (d / "gps") +
                         " --vsl-url http://127.0.0.1:" + std::to_string(http) + "/vsl/current.json";
  const auto r = run("{ " + bench + " & b=$!; for i in $(seq 300); do [ -e " + (d / "gps") +
                     " ] && break; sleep 0.1; done; sleep 2; " + pi + " 2>" + (d / "pi.err") +
                     " & p=$!; wait $b; rc=$?; kill -INT $p; wait $p; exit $rc; }");
  ASSERT_EQ(r.status, 0) << r.out << r.err << slurp(d.path / "pi.err");
  // "...on URI: ACC_CONTROL after 2.1 s: the scenario clock starts" (no std::regex: GCC 12
  // warns inside it at -O1 with the sanitizers).
  const std::string head = "running step_up in real time against the controller on " + bench_end(port) + ": ACC_CONTROL after ";
  const auto at = r.err.find(head);
  ASSERT_NE(at, std::string::npos) << r.err;
  const auto tail = r.err.find(" s: the scenario clock starts\n", at);
  ASSERT_NE(tail, std::string::npos) << r.err;
  const double waited = std::stod(r.err.substr(at + head.size(), tail - at - head.size()));
  EXPECT_GE(waited, 1.8);
  EXPECT_LT(waited, 15.0);
  const json rep = json::parse(slurp(d.path / "out/report.json"));
  EXPECT_EQ(rep["mode"], "hil");
  EXPECT_EQ(rep["seed"], 4);
  // 12 s of scenario after the wait, not 12 s from the bench's start.
  EXPECT_GT(rep["simulated_s"].get<double>(), 11.0) << rep.dump();
  // The plant recorded the bus (a udp pair is the whole bus): the Pi's ACC_CONTROL and telemetry.
  const std::string bus = slurp(d.path / "out/bus.log");
  EXPECT_NE(bus.find(" udp 343#"), std::string::npos);
  EXPECT_NE(bus.find(" udp 6F0#"), std::string::npos);
  EXPECT_NE(slurp(d.path / "pi.err").find("state: active vsl fresh"), std::string::npos) << slurp(d.path / "pi.err");
}

TEST(BenchHil, HilOptionsAreRefusedInOtherModesAndBadHilBusesAreNamed) {
  if (!have_programs()) GTEST_SKIP() << "sail-bench, sail-plant, sail-firmware or sail-vsl is not built";
  TempDir d;
  auto r = run(bin("sail-bench") + " run step_up --bus socketcan:can0 --out " + (d / "a"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-bench: --bus: hil mode only (--mode hil)\n");
  r = run(bin("sail-bench") + " run step_up --mode processes --controller-timeout 5 --out " + (d / "a"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-bench: --controller-timeout: hil mode only (--mode hil)\n");
  r = run(bin("sail-bench") + " run step_up --mode hil --bus udp --quiet --out " + (d / "a"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "sail-bench: hil: a loopback udp pair has no room for the controller; give socketcan:IFACE or "
            "udp://LOCAL?peer=REMOTE\n");
  r = run(bin("sail-bench") + " run step_up --mode hil --bus vcan0 --quiet --out " + (d / "a"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-bench: bus must be socketcan:IFACE or udp://LOCAL?peer=REMOTE, not vcan0\n");
  r = run(bin("sail-plant") + " --scenario " + source("vehicle_model/scenarios/step_up.json") +
          " --wait-for-controller 5 --duration 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "sail-plant: --wait-for-controller needs --bus and --realtime\n");
}
