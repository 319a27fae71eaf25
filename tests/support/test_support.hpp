// What every test folder shares: where the sources, the reference data and the built
// programs are, a scratch directory, whole files in and out, a command line run through the
// shell with its status and output, and the message an expected error carries.
#pragma once

#include <stdlib.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string>

namespace sail::test {

// A cross build's tests run under the target's emulator (CMAKE_CROSSCOMPILING_EMULATOR, e.g.
// qemu-aarch64), and so must the programs they start: without binfmt_misc the kernel
// cannot exec a foreign binary.
#ifdef SAIL_TEST_EMULATOR
inline constexpr const char* kEmulator = SAIL_TEST_EMULATOR;
#else
inline constexpr const char* kEmulator = "";
#endif

// The built program's file.
// (append, not operator+: GCC 12 raises a false -Warray-bounds on the latter once inlined
// into a long test such as the firmware program's.)
inline std::string bin_path(const std::string& name) {
  std::string path(SAIL_BIN_DIR);
  return path.append(1, '/').append(name);
}
// True when every one of `programs` is built: a test of programs skips otherwise.
inline bool built(std::initializer_list<const char*> programs) {
  for (const char* p : programs)
    if (!std::filesystem::exists(bin_path(p))) return false;
  return true;
}
// The command line that starts it (behind the emulator in a cross build).
inline std::string bin(const std::string& name) {
  std::string command;
  if (*kEmulator) command.append(kEmulator).append(1, ' ');
  return command.append(SAIL_BIN_DIR).append(1, '/').append(name);
}
inline std::string shared(const std::string& rel) { return std::string(SAIL_SHARED_DIR) + "/" + rel; }
inline std::string source(const std::string& rel) { return std::string(SAIL_SOURCE_DIR) + "/" + rel; }

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A fresh directory under /tmp, removed with everything in it when the object goes.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/sail-test-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

// The what() of the std::invalid_argument `f` throws, or "(no error)": a test of a refusal
// compares the exact message.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

struct RunResult {
  int status = -1;
  std::string out, err;
};

// Runs `cmd` through the shell with stdin from /dev/null; its exit status (128 + signal when
// killed) and both outputs.
inline RunResult run(const std::string& cmd) {
  TempDir d;
  std::string full = cmd + " >" + (d / "out") + " 2>" + (d / "err") + " </dev/null";
  int rc = std::system(full.c_str());
  RunResult r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + WTERMSIG(rc);
  r.out = slurp(d / "out");
  r.err = slurp(d / "err");
  return r;
}

}  // namespace sail::test
