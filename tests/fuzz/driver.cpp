// Runs a libFuzzer-style target without libFuzzer: deterministic random inputs and
// mutations of seed files, so every compiler and the sanitizer build exercise the
// parsers on hostile input in ctest. With clang, configure -DSAIL_FUZZ=ON for real
// coverage-guided fuzzing of the same targets.
//   fuzz_X ITERATIONS [SEED_FILE_OR_DIR...]
// A directory stands for its files (tests/fuzz/corpus/X, tests/fuzz/regressions/X): every
// seed runs once as it is first, so each crash libFuzzer found is replayed in every build.
// With SAIL_FUZZ_LAST=FILE each input is written there before it runs, so a crash
// leaves the input that caused it.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {
std::vector<std::uint8_t> read_file(const char* path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  return {s.begin(), s.end()};
}

void mutate(std::vector<std::uint8_t>& v, std::mt19937_64& rng) {
  static const char* kTokens[] = {"BO_ ", "SG_ ", " : ", "|", "@0-", "@1+", "(", ")", "[", "]", "\"", ";", "\n",
                                  "#", "##", "(1436509052.249713) ", "vcan0 ", "R", "0x", "-", "9999999999999999999",
                                  "CM_ ", "VAL_ ", "SG_MUL_VAL_ ", "m1M", " M ", ",", "\r\n", "Rx", "d 8 ",
                                  "{", "}", "null", "true", "1e400", "-0.5", "$GPRMC,", "$GPGGA,", "*", "&", "=",
                                  "LOBJ", "LOGG"};
  int edits = 1 + static_cast<int>(rng() % 8);
  for (int e = 0; e < edits; ++e) {
    std::size_t pos = v.empty() ? 0 : rng() % (v.size() + 1);
    switch (rng() % 6) {
      case 0:  // flip a bit
        if (!v.empty()) v[pos % v.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;
      case 1:  // delete a run
        if (!v.empty()) {
          std::size_t n = std::min<std::size_t>(v.size() - pos % v.size(), 1 + rng() % 16);
          v.erase(v.begin() + static_cast<long>(pos % v.size()), v.begin() + static_cast<long>(pos % v.size() + n));
        }
        break;
      case 2: {  // insert a token
        const char* t = kTokens[rng() % (sizeof kTokens / sizeof *kTokens)];
        v.insert(v.begin() + static_cast<long>(pos), t, t + std::char_traits<char>::length(t));
        break;
      }
      case 3:  // random byte
        v.insert(v.begin() + static_cast<long>(pos), static_cast<std::uint8_t>(rng()));
        break;
      case 4:  // truncate
        v.resize(pos);
        break;
      case 5: {  // duplicate a run
        if (v.empty()) break;
        std::size_t a = rng() % v.size(), n = std::min<std::size_t>(v.size() - a, 1 + rng() % 64);
        std::vector<std::uint8_t> run(v.begin() + static_cast<long>(a), v.begin() + static_cast<long>(a + n));
        v.insert(v.begin() + static_cast<long>(pos), run.begin(), run.end());
        break;
      }
    }
  }
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s ITERATIONS [SEED_FILE...]\n", argv[0]);
    return 2;
  }
  long iterations = std::strtol(argv[1], nullptr, 10);
  std::vector<std::vector<std::uint8_t>> seeds;
  for (int i = 2; i < argc; ++i) {
    std::error_code ec;
    if (std::filesystem::is_directory(argv[i], ec)) {
      std::vector<std::filesystem::path> files;
      for (const auto& e : std::filesystem::directory_iterator(argv[i]))
        if (e.is_regular_file()) files.push_back(e.path());
      std::sort(files.begin(), files.end());
      for (const auto& f : files) seeds.push_back(read_file(f.c_str()));
    } else if (std::filesystem::exists(argv[i], ec)) {  // a missing folder has no seeds yet
      seeds.push_back(read_file(argv[i]));
    }
  }
  for (const auto& s : seeds) LLVMFuzzerTestOneInput(s.data(), s.size());
  const char* last = std::getenv("SAIL_FUZZ_LAST");
  std::mt19937_64 rng(12345);
  for (long i = 0; i < iterations; ++i) {
    std::vector<std::uint8_t> input;
    if (!seeds.empty() && i % 4 != 0) {
      const auto& s = seeds[rng() % seeds.size()];
      // Large seeds are cut to a random window so each run stays fast.
      std::size_t a = s.size() > 4096 ? rng() % (s.size() - 4096) : 0;
      input.assign(s.begin() + static_cast<long>(a), s.begin() + static_cast<long>(std::min(s.size(), a + 4096)));
      mutate(input, rng);
    } else {
      input.resize(rng() % 256);
      for (auto& b : input) b = static_cast<std::uint8_t>(rng());
    }
    if (last) {
      std::ofstream out(last, std::ios::binary | std::ios::trunc);
      out.write(reinterpret_cast<const char*>(input.data()), static_cast<std::streamsize>(input.size()));
    }
    LLVMFuzzerTestOneInput(input.data(), input.size());
  }
  std::printf("%s: %ld inputs, no crash\n", argv[0], iterations + static_cast<long>(seeds.size()));
  return 0;
}
