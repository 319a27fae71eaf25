#include "sail/cli/exit.hpp"

#include <cstdio>

namespace sail::cli {

std::optional<int> parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

int run(const char* program, const std::function<int()>& work, const RunOptions& options) {
  auto fail = [&](const std::exception& e, int code) {
    if (options.flush_stdout) std::fflush(stdout);
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return code;
  };
  try {
    return work();
  } catch (const UsageError& e) {
    return fail(e, 2);
  } catch (const std::invalid_argument& e) {
    return fail(e, 2);
  } catch (const std::exception& e) {
    return fail(e, options.failure_code);
  }
}

}  // namespace sail::cli
