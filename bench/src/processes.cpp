#include "sail/bench/processes.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <arpa/inet.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>

#include "sail/vehicle_model/scenario.hpp"
#include "sail/text/json_document.hpp"

namespace sail::bench {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

namespace {

constexpr std::size_t kTailLines = 20;

std::string errno_text(int e) { return std::strerror(e); }

std::string signal_name(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  return abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

milliseconds ms(double seconds) { return milliseconds(static_cast<long long>(seconds * 1000.0)); }

std::string fmt_seconds(double s) {
  std::ostringstream o;
  o << s;
  return o.str();
}

// sail-plant's exit status when --wait-for-controller ran out.
constexpr int kPlantNoController = 4;

}  // namespace

// ---- ChildProcess -------------------------------------------------------------------

ChildProcess::ChildProcess(std::string name, std::vector<std::string> argv, const fs::path& stderr_log,
                           const std::string& stdout_path)
    : name_(std::move(name)) {
  if (argv.empty()) throw std::invalid_argument(name_ + ": empty command line");
  int pipefd[2];
  if (::pipe2(pipefd, O_CLOEXEC) != 0) throw std::runtime_error(name_ + ": pipe: " + errno_text(errno));

  // fork + exec rather than posix_spawn: the child asks for SIGTERM when the bench dies
  // (PR_SET_PDEATHSIG), so a bench killed by a test timeout leaves no server or firmware
  // behind, and it gets its own process group, so a Ctrl-C reaches the bench alone, which
  // then stops the children in order. Everything the child needs is prepared here: between
  // fork and exec only async-signal-safe calls.
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  const std::string out_path = stdout_path.empty() ? "/dev/null" : stdout_path;
  const bool search = argv[0].find('/') == std::string::npos;
  const pid_t parent = ::getpid();
  int errpipe[2];  // exec failure: the child writes errno here; success closes it (CLOEXEC)
  if (::pipe2(errpipe, O_CLOEXEC) != 0) {
    const int e = errno;
    ::close(pipefd[0]);
    ::close(pipefd[1]);
    throw std::runtime_error(name_ + ": pipe: " + errno_text(e));
  }
  sigset_t none;
  sigemptyset(&none);
  pid_ = ::fork();
  if (pid_ == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);  // the bench died before prctl
    ::setpgid(0, 0);
    for (int sig = 1; sig < NSIG; ++sig) ::signal(sig, SIG_DFL);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || out < 0 || ::dup2(in, 0) < 0 || ::dup2(out, 1) < 0 || ::dup2(pipefd[1], 2) < 0) {
      const int e = errno;
      [[maybe_unused]] const ssize_t w = ::write(errpipe[1], &e, sizeof e);
      ::_exit(127);
    }
    if (search) ::execvp(args[0], args.data());
    else ::execv(args[0], args.data());
    const int e = errno;
    [[maybe_unused]] const ssize_t w = ::write(errpipe[1], &e, sizeof e);
    ::_exit(127);
  }
  const int fork_errno = errno;
  ::close(pipefd[1]);
  ::close(errpipe[1]);
  if (pid_ < 0) {
    ::close(pipefd[0]);
    ::close(errpipe[0]);
    throw std::runtime_error(name_ + ": fork: " + errno_text(fork_errno));
  }
  int child_errno = 0;
  ssize_t n;
  do n = ::read(errpipe[0], &child_errno, sizeof child_errno);
  while (n < 0 && errno == EINTR);
  ::close(errpipe[0]);
  if (n == static_cast<ssize_t>(sizeof child_errno)) {
    int status = 0;
    ::waitpid(pid_, &status, 0);
    ::close(pipefd[0]);
    pid_ = -1;
    throw std::runtime_error(name_ + ": cannot start " + argv[0] + ": " + errno_text(child_errno));
  }
  drainer_ = std::thread([this, fd = pipefd[0], stderr_log] { drain(fd, stderr_log); });
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !poll()) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    if (::waitpid(pid_, &status, 0) == pid_) record_status(status);
  }
  if (drainer_.joinable()) drainer_.join();
}

void ChildProcess::drain(int fd, const fs::path& log_path) {
  std::ofstream log(log_path, std::ios::binary);
  std::string partial;
  char buf[4096];
  while (true) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    if (log) log.write(buf, n).flush();
    partial.append(buf, static_cast<std::size_t>(n));
    std::size_t nl;
    std::lock_guard lk(mu_);
    while ((nl = partial.find('\n')) != std::string::npos) {
      lines_.push_back(partial.substr(0, nl));
      partial.erase(0, nl + 1);
      if (lines_.size() > 200) lines_.pop_front();  // wait_for_line looks at recent lines
    }
    cv_.notify_all();
  }
  ::close(fd);
  std::lock_guard lk(mu_);
  if (!partial.empty()) lines_.push_back(partial);
  stderr_closed_ = true;
  cv_.notify_all();
}

void ChildProcess::record_status(int status) {
  ended_ = true;
  if (WIFEXITED(status)) {
    exit_code_ = WEXITSTATUS(status);
    term_signal_ = 0;
  } else if (WIFSIGNALED(status)) {
    exit_code_ = -1;
    term_signal_ = WTERMSIG(status);
  }
}

bool ChildProcess::poll() {
  if (ended_ || pid_ <= 0) return true;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == pid_) record_status(status);
  return ended_;
}

bool ChildProcess::wait_for(milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (!poll()) {
    if (Clock::now() >= until) return false;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return true;
}

void ChildProcess::send_signal(int sig) {
  if (!poll()) ::kill(pid_, sig);
}

bool ChildProcess::stop(milliseconds grace) {
  if (poll()) return true;
  send_signal(SIGINT);
  if (wait_for(grace)) return true;
  send_signal(SIGKILL);
  wait_for(milliseconds(5000));
  return false;
}

std::optional<std::string> ChildProcess::wait_for_line(const std::string& needle, milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  std::unique_lock lk(mu_);
  while (true) {
    for (const auto& l : lines_)
      if (l.find(needle) != std::string::npos) return l;
    if (stderr_closed_ || Clock::now() >= until) return std::nullopt;
    cv_.wait_until(lk, std::min(until, Clock::now() + milliseconds(100)));
  }
}

std::vector<std::string> ChildProcess::last_lines() const {
  std::lock_guard lk(mu_);
  const std::size_t from = lines_.size() > kTailLines ? lines_.size() - kTailLines : 0;
  return {lines_.begin() + static_cast<long>(from), lines_.end()};
}

std::string ChildProcess::status_text() const {
  if (!ended_) return "running";
  if (term_signal_) return "killed by " + signal_name(term_signal_);
  return "exit " + std::to_string(exit_code_);
}

// ---- the run ------------------------------------------------------------------------

fs::path own_bin_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot read /proc/self/exe: " + ec.message());
  return exe.parent_path();
}

namespace {

// A free UDP port on 127.0.0.1 (bound and released: another process could take it in
// between, which on loopback in a test run does not happen in practice).
int free_udp_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error("socket: " + errno_text(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error("cannot find a free UDP port: " + errno_text(e));
  }
  ::close(fd);
  return ntohs(a.sin_port);
}

std::string random_token() {
  std::random_device rd;
  char b[65];
  for (int i = 0; i < 64; ++i) b[i] = "0123456789abcdef"[rd() % 16];
  b[64] = 0;
  return b;
}

void write_text(const fs::path& p, const std::string& text, mode_t mode) {
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, mode);
  if (fd < 0) throw std::runtime_error("cannot write " + p.string() + ": " + errno_text(errno));
  const ssize_t n = ::write(fd, text.data(), text.size());
  ::close(fd);
  if (n != static_cast<ssize_t>(text.size())) throw std::runtime_error("cannot write " + p.string());
}

// The temporary folder of a run's state (database, token, GPS link): on the local /tmp,
// because SQLite's locks and a pty symlink need a real file system (vm mode's DIR is a 9p
// share).
struct TempState {
  fs::path path;
  TempState() {
    char tmpl[] = "/tmp/sail-bench-XXXXXX";
    if (!::mkdtemp(tmpl)) throw std::runtime_error(std::string("mkdtemp: ") + errno_text(errno));
    path = tmpl;
  }
  ~TempState() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// "sail-vsl: serving http://127.0.0.1:40123/vsl/current.json from ..." -> 40123.
int port_of_serving_line(const std::string& line) {
  const auto at = line.find("http://");
  if (at == std::string::npos) return -1;
  const auto slash = line.find('/', at + 7);
  const auto colon = line.rfind(':', slash);
  if (slash == std::string::npos || colon == std::string::npos || colon < at + 7) return -1;
  return std::atoi(line.substr(colon + 1, slash - colon - 1).c_str());
}

// Waits until `path` exists (the plant's pty link) or the plant ended.
bool wait_for_path(const fs::path& path, ChildProcess& owner, milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (!fs::exists(path)) {
    if (owner.poll() || Clock::now() >= until) return false;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return true;
}

// candump is listening once its raw socket shows in the kernel's receive lists.
bool wait_for_can_listener(const std::string& iface, ChildProcess& owner, milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until && !owner.poll()) {
    std::ifstream in("/proc/net/can/rcvlist_all");
    std::string line;
    while (std::getline(in, line))
      if (line.find(iface) != std::string::npos && line.find("raw") != std::string::npos) return true;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return false;
}

}  // namespace

ProcessesResult run_processes_to_dir(const ProcessesOptions& o, const fs::path& dir) {
  const auto t_start = Clock::now();
  const fs::path bin = o.bin_dir.empty() ? own_bin_dir() : fs::path(o.bin_dir);
  const bool external = o.external_controller;
  for (const char* p : {"sail-vsl", "sail-plant", "sail-firmware"})
    if ((!external || std::string_view(p) != "sail-firmware") && !fs::exists(bin / p))
      throw std::runtime_error("no " + (bin / p).string() + " (build it first)");
  const bool socketcan = o.bus.starts_with("socketcan:");
  const bool udp_uri = external && o.bus.starts_with("udp://");
  if (!socketcan && o.bus != "udp" && !udp_uri)
    throw std::invalid_argument(external ? "bus must be socketcan:IFACE or udp://LOCAL?peer=REMOTE, not " + o.bus
                                         : "bus must be udp or socketcan:IFACE, not " + o.bus);
  if (external && o.bus == "udp")
    throw std::invalid_argument("hil: a loopback udp pair has no room for the controller; give socketcan:IFACE or udp://LOCAL?peer=REMOTE");
  if (external && o.gps_out.empty()) throw std::invalid_argument("hil: no GPS output for the controller (gps_out)");
  if (external && !(o.controller_timeout_s > 0))
    throw std::invalid_argument("hil: the controller timeout must be > 0 s");
  const std::string iface = socketcan ? o.bus.substr(10) : "";

  vehicle_model::Scenario scenario = vehicle_model::load_scenario(o.scenario_path);
  for (std::size_t i = 0; i < scenario.faults.size(); ++i)
    if (vehicle_model::is_vsl_fault(scenario.faults[i].kind))
      throw std::invalid_argument(scenario.source + ": faults[" + std::to_string(i) +
                                  "]: VSL faults act on lockstep's in-process feed; a real-time run serves the real sail-vsl "
                                  "(stop it, or firewall its port, to fault it)");
  fs::create_directories(dir / "logs");
  TempState state;
  auto say = [&](const std::string& what) {
    if (!o.progress) return;
    if (o.on_message) o.on_message("sail-bench: " + what);
    else std::fprintf(stderr, "sail-bench: %s\n", what.c_str());
  };

  // The scenario as the plant runs it: a copy with the seed when one is given.
  std::string scenario_file = o.scenario_path;
  if (o.seed) {
    sail::text::FileText f = sail::text::read_file_capped(o.scenario_path);
    if (!f) throw std::runtime_error(o.scenario_path + ": " + f.problem);
    nlohmann::json j;
    try {
      j = sail::text::parse_json_document(f.text);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(o.scenario_path + ": " + e.what());
    }
    j["seed"] = *o.seed;
    if (j.contains("params") && j["params"].is_string()) {
      const fs::path p = j["params"].get<std::string>();
      if (p.is_relative() && !p.empty())
        j["params"] = (fs::absolute(o.scenario_path).parent_path() / p).lexically_normal().string();
    }
    scenario_file = (dir / "scenario.json").string();
    std::ofstream(scenario_file, std::ios::binary) << j.dump(2) << '\n';
    scenario.seed = *o.seed;
  }

  ProcessesResult result;
  std::vector<std::unique_ptr<ChildProcess>> children;  // in start order
  auto fail_result = [&](const std::string& problem) {
    result.problem = problem;
    return problem;
  };

  // 1. The VSL feed.
  const fs::path db = state.path / "vsl.db", token = state.path / "token";
  write_text(token, random_token() + "\n", 0600);
  {
    ChildProcess init("sail-vsl init", {(bin / "sail-vsl").string(), "init", "--db", db.string()},
                      dir / "logs" / "sail-vsl-init.stderr");
    if (!init.wait_for(ms(o.startup_timeout_s)) || init.exit_code() != 0) {
      std::string tail;
      for (const auto& l : init.last_lines()) tail += "\n  " + l;
      throw std::runtime_error("sail-vsl init failed (" + init.status_text() + ")" + tail);
    }
  }
  // The schedule's postings at t = 0 go into the database before the server's first
  // snapshot, so the scenario's opening limits are in force from the start, as in
  // lockstep's feed; else the first snapshot period (15 s) shows the corridor's 70 mph
  // defaults and step_up starts by speeding up to 70 mph. The plant posts them again at
  // t = 0; a repeated posting changes nothing.
  if (scenario.vsl.mode == vehicle_model::VslSpec::Mode::schedule)
    for (const auto& p : scenario.vsl.schedule) {
      if (p.t_s > 0) continue;
      ChildProcess post("sail-vsl post",
                        {(bin / "sail-vsl").string(), "post", "--db", db.string(), "--gantry", std::to_string(p.gantry),
                         "--mph", std::to_string(p.mph), "--source", "sail-plant", "--operator", "traffic-ops"},
                        dir / "logs" / "sail-vsl-post.stderr");
      if (!post.wait_for(ms(o.startup_timeout_s)) || post.exit_code() != 0) {
        std::string tail;
        for (const auto& l : post.last_lines()) tail += "\n  " + l;
        throw std::runtime_error("sail-vsl post failed (" + post.status_text() + ")" + tail);
      }
    }
  std::ostringstream period;
  period << o.snapshot_period_s;
  std::vector<std::string> vsl_args{(bin / "sail-vsl").string(), "serve", "--db", db.string(), "--listen",
                                    o.vsl_listen, "--token-file", token.string(), "--snapshot-period", period.str()};
  children.push_back(std::make_unique<ChildProcess>("sail-vsl", vsl_args, dir / "logs" / "sail-vsl.stderr"));
  ChildProcess* vsl = children.back().get();
  const auto serving = vsl->wait_for_line("serving http://", ms(o.startup_timeout_s));
  const int http_port = serving ? port_of_serving_line(*serving) : -1;
  std::string problem;
  if (http_port <= 0) problem = fail_result("sail-vsl serve did not start (" + vsl->status_text() + ")");
  // A restarted server listens where the first one did (the firmware and plant keep its URL).
  vsl_args[5] = o.vsl_listen.substr(0, o.vsl_listen.rfind(':') + 1) + std::to_string(http_port);
  // The plant posts to the server on this machine: a wildcard listen is reached on loopback.
  std::string vsl_host = o.vsl_listen.substr(0, o.vsl_listen.rfind(':'));
  if (vsl_host.empty() || vsl_host == "0.0.0.0" || vsl_host == "*") vsl_host = "127.0.0.1";
  const std::string vsl_base = "http://" + vsl_host + ":" + std::to_string(http_port);
  if (problem.empty()) say("sail-vsl serving " + vsl_base + (external ? " (listening on " + o.vsl_listen + ")" : ""));

  // 2. The bus (and its recorder on a real bus).
  std::string plant_bus, firmware_bus;
  ChildProcess* recorder = nullptr;
  if (problem.empty()) {
    if (socketcan) {
      plant_bus = firmware_bus = o.bus;
      children.push_back(std::make_unique<ChildProcess>(
          "candump", std::vector<std::string>{"candump", "-L", iface}, dir / "logs" / "candump.stderr",
          (dir / "bus.log").string()));
      recorder = children.back().get();
      if (!wait_for_can_listener(iface, *recorder, ms(o.startup_timeout_s)))
        problem = fail_result("candump -L " + iface + " did not start listening (" + recorder->status_text() + ")");
    } else if (udp_uri) {
      plant_bus = o.bus;
    } else {
      const int a = free_udp_port();
      int b = free_udp_port();
      while (b == a) b = free_udp_port();
      const std::string pa = "127.0.0.1:" + std::to_string(a), pb = "127.0.0.1:" + std::to_string(b);
      plant_bus = "udp://" + pa + "?peer=" + pb + "&name=can0";
      firmware_bus = "udp://" + pb + "?peer=" + pa + "&name=can0";
    }
  }

  // 3. The plant (it makes the GPS pty), then the firmware on the pty's link.
  const fs::path gps_link = state.path / "gps";
  ChildProcess* plant = nullptr;
  ChildProcess* firmware = nullptr;
  std::vector<std::string> firmware_args;
  Clock::time_point plant_started = Clock::now();
  if (problem.empty()) {
    std::vector<std::string> args{(bin / "sail-plant").string(), "--realtime", "--bus", plant_bus, "--gps",
                                  external ? o.gps_out : "pty:" + gps_link.string(), "--scenario", scenario_file, "--log",
                                  (dir / "plant.csv").string(), "--gps-log", (dir / "gps.nmea").string(),
                                  "--postings", (dir / "postings.jsonl").string(), "--vsl-url", vsl_base,
                                  "--vsl-token-file", token.string()};
    if (!socketcan) args.insert(args.end(), {"--record", (dir / "bus.log").string()});
    if (o.duration_s) {
      std::ostringstream d;
      d << *o.duration_s;
      args.insert(args.end(), {"--duration", d.str()});
    }
    if (!o.params_path.empty()) args.insert(args.end(), {"--params", o.params_path});
    if (external) {
      std::ostringstream t;
      t << o.controller_timeout_s;
      args.insert(args.end(), {"--wait-for-controller", t.str()});
    }
    children.push_back(std::make_unique<ChildProcess>("sail-plant", args, dir / "logs" / "sail-plant.stderr"));
    plant = children.back().get();
    plant_started = Clock::now();  // the plant's scenario clock (--realtime) starts about now
    if (external) {
      // The plant has its bus and GPS open once it says what it waits for.
      if (!plant->wait_for_line("waiting up to", ms(o.startup_timeout_s)))
        problem = fail_result("sail-plant did not start (" + plant->status_text() + ")");
      else
        say("waiting up to " + fmt_seconds(o.controller_timeout_s) + " s for the controller's ACC_CONTROL on " + o.bus +
            " (GPS out on " + o.gps_out + "; its VSL URL: http://<this machine>:" + std::to_string(http_port) +
            "/vsl/current.json)");
    } else if (!wait_for_path(gps_link, *plant, ms(o.startup_timeout_s)))
      problem = fail_result("sail-plant made no GPS pty at " + gps_link.string() + " (" + plant->status_text() + ")");
  }
  if (problem.empty() && !external) {
    std::vector<std::string> args{(bin / "sail-firmware").string(), "--bus", firmware_bus, "--gps",
                                  "pty:" + gps_link.string(), "--vsl-url", vsl_base + "/vsl/current.json",
                                  "--telemetry-log", (dir / "telemetry.log").string(), "--vsl-log",
                                  (dir / "vsl.jsonl").string()};
    if (!o.firmware_config_path.empty()) args.insert(args.end(), {"--config", o.firmware_config_path});
    firmware_args = args;
    children.push_back(std::make_unique<ChildProcess>("sail-firmware", args, dir / "logs" / "sail-firmware.stderr"));
    firmware = children.back().get();
    say("running " + scenario.name + " in real time (" + (socketcan ? o.bus + ", candump -L" : "udp:// loopback") +
        ", " + std::to_string(children.size()) + " processes)");
  }

  // 4. Until the plant ends its scenario; any other process ending first fails the run.
  // The scenario's process_restart faults: SIGKILL at start_s, the same command again at end_s.
  struct Restart {
    const vehicle_model::Fault* fault;
    bool killed = false, started = false;
  };
  std::vector<Restart> restarts;
  for (const auto& f : scenario.faults)
    if (f.kind == vehicle_model::Fault::Kind::process_restart) {
      if (f.process == "firmware" && external)
        throw std::invalid_argument(scenario.source + ": faults: process_restart of the firmware: in hil mode the bench starts no firmware");
      restarts.push_back({&f});
    }
  std::vector<const ChildProcess*> killed_on_purpose;
  int restart_count = 0;
  std::vector<bool> early(children.size(), false);
  if (problem.empty()) {
    const double duration = o.duration_s.value_or(scenario.duration_s);
    const auto deadline =
        Clock::now() + ms(duration + 30.0 + o.startup_timeout_s + (external ? o.controller_timeout_s : 0.0));
    bool clock_started = !external;
    auto clock_start = plant_started;
    while (problem.empty()) {
      if (!clock_started) {
        if (auto line = plant->wait_for_line("the scenario clock starts", milliseconds(0))) {
          clock_started = true;
          clock_start = Clock::now();
          const auto at = line->find("sail-plant: ");
          say("running " + scenario.name + " in real time against the controller on " + o.bus + ": " +
              (at == std::string::npos ? *line : line->substr(at + 12)));
        }
      }
      if (plant->poll()) break;
      const double t_run = std::chrono::duration<double>(Clock::now() - plant_started).count();
      if (clock_started && o.on_tick)
        o.on_tick(std::min(duration, std::chrono::duration<double>(Clock::now() - clock_start).count()), duration);
      for (Restart& r : restarts) {
        ChildProcess*& target = r.fault->process == "firmware" ? firmware : vsl;
        if (!r.killed && t_run >= r.fault->start_s) {
          target->send_signal(SIGKILL);
          target->wait_for(milliseconds(2000));
          killed_on_purpose.push_back(target);
          r.killed = true;
          say("killed " + target->name() + " (SIGKILL) at t = " + fmt_seconds(t_run) + " s (scenario fault process_restart)");
        }
        if (r.killed && !r.started && t_run >= r.fault->end_s) {
          const std::string name = target->name();
          const fs::path log = dir / "logs" / (name + ".restart" + std::to_string(++restart_count) + ".stderr");
          children.push_back(std::make_unique<ChildProcess>(name, r.fault->process == "firmware" ? firmware_args : vsl_args, log));
          early.push_back(false);
          target = children.back().get();
          r.started = true;
          say("started " + name + " again at t = " + fmt_seconds(t_run) + " s (stderr in " + log.string() + ")");
        }
      }
      for (std::size_t i = 0; i < children.size(); ++i)
        if (std::find(killed_on_purpose.begin(), killed_on_purpose.end(), children[i].get()) == killed_on_purpose.end() &&
            children[i].get() != plant && children[i]->poll()) {
          early[i] = true;
          problem = fail_result(children[i]->name() + " ended during the run (" + children[i]->status_text() + ")");
        }
      if (Clock::now() >= deadline) problem = fail_result("sail-plant did not end its scenario in time");
      if (o.stop_requested && o.stop_requested->load()) problem = fail_result("stopped by a signal");
      std::this_thread::sleep_for(milliseconds(50));
    }
  }

  // 5. Stop in reverse order of need: the plant (if still running), the firmware, the
  // recorder (after the firmware's last frames), the server.
  std::vector<bool> killed(children.size(), false);
  auto stop = [&](ChildProcess* c) {
    if (!c) return;
    for (std::size_t i = 0; i < children.size(); ++i)
      if (children[i].get() == c) killed[i] = !c->stop(ms(o.stop_grace_s));
  };
  stop(plant);
  stop(firmware);
  if (recorder) {
    std::this_thread::sleep_for(milliseconds(200));  // the kernel hands candump the last frames
    stop(recorder);
  }
  stop(vsl);

  result.all_ok = problem.empty();
  for (std::size_t i = 0; i < children.size(); ++i) {
    ChildProcess& c = *children[i];
    ProcessOutcome out;
    out.name = c.name();
    out.status = c.status_text();
    out.ended_early = early[i];
    out.needed_sigkill = killed[i];
    const bool is_plant = &c == plant;
    // candump ends on SIGINT with status 0; the plant ends by itself (3: a collision,
    // which the report counts, not a process failure).
    const bool on_purpose = std::find(killed_on_purpose.begin(), killed_on_purpose.end(), &c) != killed_on_purpose.end();
    if (on_purpose) out.status += " (process_restart: killed on purpose)";
    out.ok = on_purpose || (!early[i] && !killed[i] && c.term_signal() == 0 &&
                            (c.exit_code() == 0 || (is_plant && c.exit_code() == 3)));
    out.stderr_tail = c.last_lines();
    if (!out.ok) {
      result.all_ok = false;
      if (result.problem.empty() && is_plant && external && c.exit_code() == kPlantNoController)
        result.problem = "no ACC_CONTROL from the controller on " + o.bus + " within " +
                         fmt_seconds(o.controller_timeout_s) +
                         " s: is sail-firmware running on the Pi (systemctl status sail-firmware), " +
                         (socketcan ? "on this bus, at its bit rate? (candump " + iface + " here shows what arrives)"
                                    : "sending to this machine's end of the udp:// pair?");
      if (result.problem.empty()) result.problem = c.name() + " " + out.status + (killed[i] ? " (needed SIGKILL)" : "");
    }
    result.processes.push_back(std::move(out));
  }
  children.clear();  // reaps, joins the stderr threads

  result.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  if (fs::exists(dir / "bus.log") && fs::file_size(dir / "bus.log") > 0) {
    ReportFromLogOptions ro;
    ro.scenario = scenario.name;
    ro.seed = scenario.seed;
    ro.mode = o.mode;
    ro.wall_s = result.wall_s;
    ro.analysis = o.analysis;
    ro.plant_log = fs::exists(dir / "plant.csv") ? (dir / "plant.csv").string() : "none";
    try {
      result.report = report_from_log_dir(dir, ro);
      result.have_report = true;
    } catch (const std::exception& e) {
      result.all_ok = false;
      if (result.problem.empty()) result.problem = std::string("report: ") + e.what();
    }
  } else {
    result.all_ok = false;
    if (result.problem.empty()) result.problem = "no bus.log was recorded";
  }
  return result;
}

}  // namespace sail::bench
