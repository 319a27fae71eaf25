// Bounded reads and JSON documents with limits: what every reader of outside files uses so
// that /dev/zero, a FIFO, 100,000 nested brackets or 1e400 get an error with a place, not a
// machine out of memory, a crash or a library's internal message.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <sstream>
#include <string>
#include <thread>

#include "sail/text/file.hpp"
#include "sail/text/json_document.hpp"

namespace sail::text {
namespace {

std::string error_of(std::string_view text, JsonLimits limits = {}) {
  try {
    parse_json_document(text, limits);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string nested(int levels, char open = '[', char close = ']') {
  return std::string(static_cast<std::size_t>(levels), open) + std::string(static_cast<std::size_t>(levels), close);
}

TEST(TextJsonDocument, ParsesDocumentsWithinTheLimits) {
  auto j = parse_json_document(R"({"a": [1, 2.5, "x"], "b": {"c": null}})");
  EXPECT_EQ(j["a"][1].get<double>(), 2.5);
  EXPECT_TRUE(j["b"]["c"].is_null());
  EXPECT_EQ(parse_json_document(nested(256)).dump().size(), 512u);
}

TEST(TextJsonDocument, RefusesNestingPastTheDepthWithThePlace) {
  EXPECT_EQ(error_of(nested(257)), "line 1, column 257: nested deeper than 256 levels");
  EXPECT_EQ(error_of(nested(100000, '{', '}')), "line 1, column 2: not valid JSON: syntax error while parsing object key - "
                                                 "unexpected '{'; expected string literal");
  std::string deep_objects;
  for (int i = 0; i < 100000; ++i) deep_objects += "{\"k\":";
  EXPECT_EQ(error_of(deep_objects), "line 1, column 1281: nested deeper than 256 levels");
  EXPECT_EQ(error_of("{\n \"a\":\n" + nested(5), {.max_depth = 4}), "line 3, column 4: nested deeper than 4 levels");
  // Brackets inside strings are not nesting.
  EXPECT_NO_THROW(parse_json_document("[\"" + std::string(1000, '[') + "\\\"[\"]"));
}

TEST(TextJsonDocument, NamesNumbersPastADouble) {
  EXPECT_EQ(error_of("{\"mph\": 1e400}"), "line 1, column 9: number 1e400 is out of range");
  EXPECT_EQ(error_of("[1,\n -1e999]"), "line 2, column 2: number -1e999 is out of range");
}

TEST(TextJsonDocument, SaysWhereTextIsNotJson) {
  EXPECT_EQ(error_of(""), "line 1, column 1: not valid JSON: syntax error while parsing value - unexpected end of input; "
                          "expected '[', '{', or a literal");
  EXPECT_EQ(error_of("{\"a\": 1,\n}"), "line 2, column 1: not valid JSON: syntax error while parsing object key - "
                                       "unexpected '}'; expected string literal");
  EXPECT_EQ(error_of("[1] x"), "line 1, column 5: not valid JSON: syntax error while parsing value - invalid literal; "
                               "last read: '1] x'; expected end of input");
}

TEST(TextJsonDocument, RefusesTextPastTheSizeLimit) {
  EXPECT_EQ(error_of("[1, 2, 3]", {.max_bytes = 8}), "larger than 8 bytes, the most read from one document");
  EXPECT_NO_THROW(parse_json_document("[1, 2, 3]", {.max_bytes = 9}));
}

TEST(TextLineColumn, CountsLinesAndColumnsFromOne) {
  EXPECT_EQ(line_column_text("ab\ncd", 0), "line 1, column 1");
  EXPECT_EQ(line_column_text("ab\ncd", 3), "line 2, column 1");
  EXPECT_EQ(line_column_text("ab\ncd", 4), "line 2, column 2");
  EXPECT_EQ(line_column_text("ab", 99), "line 1, column 3");
}

class TextFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("sail_text_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& body) {
    auto p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << body;
    return p;
  }
  std::filesystem::path dir_;
};

TEST_F(TextFiles, ReadsARegularFileWhole) {
  auto f = read_file_capped(write("a.json", std::string("{\"x\": 1}\n\0tail", 14)));
  ASSERT_TRUE(f);
  EXPECT_EQ(f.text, std::string("{\"x\": 1}\n\0tail", 14));
}

TEST_F(TextFiles, RefusesARegularFilePastTheCapBeforeReading) {
  auto f = read_file_capped(write("big", std::string(2048, 'x')), 2047);
  EXPECT_FALSE(f);
  EXPECT_FALSE(f.open_failed);
  EXPECT_EQ(f.problem, "is larger than 2047 bytes, the most read from one file");
  EXPECT_TRUE(f.text.empty());
  EXPECT_TRUE(read_file_capped(write("big", std::string(2048, 'x')), 2048));
}

TEST_F(TextFiles, StopsACharacterDeviceAtTheCap) {
  auto f = read_file_capped("/dev/zero", std::size_t{1} << 20);
  EXPECT_EQ(f.problem, "is larger than 1 MiB, the most read from one file");
  EXPECT_TRUE(f.text.empty());
  auto empty = read_file_capped("/dev/null");
  EXPECT_TRUE(empty);
  EXPECT_EQ(empty.text, "");
}

TEST_F(TextFiles, ReadsAFifoUntilItEndsOrPassesTheCap) {
  // The writer's end sees EPIPE once the reader has stopped at its cap.
  std::signal(SIGPIPE, SIG_IGN);
  const auto fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] {
    int fd = ::open(fifo.c_str(), O_WRONLY);
    std::string chunk(4096, 'y');
    for (int i = 0; i < 64; ++i)
      if (::write(fd, chunk.data(), chunk.size()) < 0) break;  // the reader stopped at its cap
    ::close(fd);
  });
  auto f = read_file_capped(fifo, 100000);
  writer.join();
  EXPECT_EQ(f.problem, "is larger than 100000 bytes, the most read from one file");

  std::thread short_writer([&] {
    int fd = ::open(fifo.c_str(), O_WRONLY);
    if (::write(fd, "[1]", 3) != 3) std::abort();
    ::close(fd);
  });
  auto g = read_file_capped(fifo, 100000);
  short_writer.join();
  ASSERT_TRUE(g) << g.problem;
  EXPECT_EQ(g.text, "[1]");
}

TEST_F(TextFiles, NamesWhatCannotBeOpened) {
  auto missing = read_file_capped((dir_ / "none").string());
  EXPECT_TRUE(missing.open_failed);
  EXPECT_EQ(missing.problem, "No such file or directory");
  auto dir = read_file_capped(dir_.string());
  EXPECT_FALSE(dir.open_failed);
  EXPECT_EQ(dir.problem, "is a directory");
}

TEST(TextByteSize, WordsSizesAsPeopleDo) {
  EXPECT_EQ(byte_size_text(kMaxDocumentBytes), "64 MiB");
  EXPECT_EQ(byte_size_text(kMaxLineBytes), "1 MiB");
  EXPECT_EQ(byte_size_text(4096), "4 KiB");
  EXPECT_EQ(byte_size_text(1000), "1000 bytes");
}

TEST(TextReadLine, ReadsLinesAndStopsAtTheBound) {
  std::istringstream in("ab\n\ncdef\nlast");
  std::string line;
  EXPECT_EQ(read_line_capped(in, line, 4), LineRead::line);
  EXPECT_EQ(line, "ab");
  EXPECT_EQ(read_line_capped(in, line, 4), LineRead::line);
  EXPECT_EQ(line, "");
  EXPECT_EQ(read_line_capped(in, line, 4), LineRead::line);
  EXPECT_EQ(line, "cdef");
  EXPECT_EQ(read_line_capped(in, line, 4), LineRead::line);
  EXPECT_EQ(line, "last");
  EXPECT_EQ(read_line_capped(in, line, 4), LineRead::end);

  std::istringstream longer("abcde\n");
  EXPECT_EQ(read_line_capped(longer, line, 4), LineRead::too_long);
}

}  // namespace
}  // namespace sail::text
