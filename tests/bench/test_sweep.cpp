// sweep.csv read back for merge, and the matrix's seeds: every field whole and in range,
// named by column, so a shard's "-1" never cancels another's collision.
#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

#include "sail/bench/sweep.hpp"
#include "test_support.hpp"

namespace sail::bench {
namespace {

const std::string kRow = "0,step_up,base,1,3,4.5,0,,0,1.6,0.9,300,30,0,0,0,0,,,,0,2.5,";

// The error reading a sweep.csv of the header and `row`, or "(no error)".
std::string csv_error(const std::string& row) {
  sail::test::TempDir d;
  std::ofstream(d / "sweep.csv") << sweep_csv_header() << "\n" << row << "\n";
  try {
    read_sweep_csv(d / "sweep.csv");
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    return what.substr(what.find("sweep.csv:"));
  }
  return "(no error)";
}

// kRow with field `i` (from 0) replaced.
std::string with_field(std::size_t i, const std::string& value) {
  std::string out;
  std::size_t k = 0, start = 0;
  for (;;) {
    const std::size_t comma = kRow.find(',', start);
    out += (k == 0 ? "" : ",") + (k == i ? value : kRow.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
    ++k;
  }
  return out;
}

TEST(BenchSweep, ReadBackFieldsAreWholeInRangeAndNamed) {
  EXPECT_EQ(csv_error(kRow), "(no error)");
  EXPECT_EQ(csv_error(with_field(8, "-1")), "sweep.csv:2: column collisions: expected an integer >= 0, got \"-1\"");
  EXPECT_EQ(csv_error(with_field(0, "-1")), "sweep.csv:2: column job: expected an integer >= 0, got \"-1\"");
  EXPECT_EQ(csv_error(with_field(3, "18446744073709551616")),
            "sweep.csv:2: column seed: expected an integer >= 0, got \"18446744073709551616\"");
  EXPECT_EQ(csv_error(with_field(4, "2.9")), "sweep.csv:2: column rise_count: expected an integer >= 0, got \"2.9\"");
  EXPECT_EQ(csv_error(with_field(6, "3abc")), "sweep.csv:2: column fall_count: expected an integer >= 0, got \"3abc\"");
  EXPECT_EQ(csv_error(with_field(4, "")), "sweep.csv:2: column rise_count: expected an integer >= 0, got \"\"");
  EXPECT_EQ(csv_error(with_field(5, "nan")),
            "sweep.csv:2: column rise_mean_s: expected a finite number >= 0 or an empty field, got \"nan\"");
  EXPECT_EQ(csv_error(with_field(9, "inf")),
            "sweep.csv:2: column min_time_gap_s: expected a finite number or an empty field, got \"inf\"");
  EXPECT_EQ(csv_error(with_field(10, "1.5")),
            "sweep.csv:2: column compliance: expected a finite number in [0, 1] or an empty field, got \"1.5\"");
  EXPECT_EQ(csv_error(with_field(21, "-2")),
            "sweep.csv:2: column wall_s: expected a finite number >= 0 or an empty field, got \"-2\"");
  EXPECT_EQ(csv_error(with_field(16, "-1")), "sweep.csv:2: column hazards: expected an integer >= 0, got \"-1\"");
  EXPECT_EQ(csv_error(with_field(20, "2")), "sweep.csv:2: column avoidable: expected 0 or 1, got \"2\"");
  // A collision gap may be negative; an empty figure is no figure.
  EXPECT_EQ(csv_error(with_field(9, "-0.2")), "(no error)");
}

std::string matrix_error(const std::string& text) {
  return sail::test::error_of([&] { parse_matrix(text, "m.json", [](const std::string& s) { return s; }); });
}

TEST(BenchSweep, SeedRangesAreBounded) {
  EXPECT_EQ(matrix_error(R"({"scenarios": ["a"], "seeds": {"from": 0, "count": 10000000000}})"),
            "m.json: seeds.count: expected an integer from 1 to 1000000");
  EXPECT_EQ(matrix_error(R"({"scenarios": ["a"], "seeds": {"from": 18446744073709551615, "count": 2}})"),
            "m.json: seeds: from 18446744073709551615 + count 2 passes the largest seed, 18446744073709551615");
  EXPECT_EQ(parse_matrix(R"({"scenarios": ["a"], "seeds": {"from": 18446744073709551614, "count": 2}})", "m.json",
                         [](const std::string& s) { return s; })
                .back()
                .seed,
            18446744073709551615u);
}

}  // namespace
}  // namespace sail::bench
