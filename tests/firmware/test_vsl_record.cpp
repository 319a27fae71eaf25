// vsl.jsonl, the VSL responses a firmware was handed: each kind of response written as one
// JSON line and read back to the same response, and bad lines refused with the reason.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "sail/firmware/vsl_record.hpp"

namespace sail::firmware {
namespace {

VslResponse response(std::int64_t id, int status, std::string body, std::string error = {}) {
  VslResponse r;
  r.id = id;
  r.http_status = status;
  r.body = std::move(body);
  r.error = std::move(error);
  r.not_modified = status == 304;
  return r;
}

TEST(FwVslRecord, JsonBodyInlineWithoutItsLineBreaks) {
  const std::string body = "{\"gantries\": [\n  {\"id\": 74, \"posted_mph\": 45}\n]}\n";
  const std::string line = vsl_record_line(response(3, 200, body), 1637062201480000000, VslBodyKind::json);
  EXPECT_EQ(line, "{\"t_ns\":1637062201480000000,\"id\":3,\"status\":200,"
                  "\"snapshot\":{\"gantries\": [  {\"id\": 74, \"posted_mph\": 45}]}}");
  // Unchecked, a JSON body is found to be JSON and written the same way.
  EXPECT_EQ(vsl_record_line(response(3, 200, body), 1637062201480000000, VslBodyKind::unchecked), line);
  const VslRecord back = parse_vsl_record_line(line);
  EXPECT_EQ(back.t_ns, 1637062201480000000);
  EXPECT_EQ(back.response.id, 3);
  EXPECT_EQ(back.response.http_status, 200);
  EXPECT_FALSE(back.response.not_modified);
  EXPECT_EQ(nlohmann::json::parse(back.response.body), nlohmann::json::parse(body));
  EXPECT_EQ(back.response.error, "");
}

TEST(FwVslRecord, NotModifiedAndTransportFailure) {
  const std::string nm = vsl_record_line(response(4, 304, ""), 5, VslBodyKind::unchecked);
  EXPECT_EQ(nm, "{\"t_ns\":5,\"id\":4,\"status\":304}");
  const VslRecord a = parse_vsl_record_line(nm);
  EXPECT_TRUE(a.response.not_modified);
  EXPECT_EQ(a.response.body, "");

  const std::string failed =
      vsl_record_line(response(5, 0, "", "timeout after 2 s (\"slow\" server)"), 6, VslBodyKind::unchecked);
  EXPECT_EQ(failed, "{\"t_ns\":6,\"id\":5,\"status\":0,\"error\":\"timeout after 2 s (\\\"slow\\\" server)\"}");
  const VslRecord b = parse_vsl_record_line(failed);
  EXPECT_EQ(b.response.http_status, 0);
  EXPECT_EQ(b.response.error, "timeout after 2 s (\"slow\" server)");
}

// What a real server may send instead of a snapshot: kept byte for byte as a string, so
// the replayed firmware meets the same bad body (and still one JSON object per line).
TEST(FwVslRecord, BodyThatIsNotJsonIsKeptAsAString) {
  const std::string html = "<html>\n<body>502 Bad Gateway</body>\n</html>\n";
  const std::string line = vsl_record_line(response(6, 502, html), 7, VslBodyKind::unchecked);
  EXPECT_EQ(line, "{\"t_ns\":7,\"id\":6,\"status\":502,\"body\":\"<html>\\n<body>502 Bad Gateway</body>\\n</html>\\n\"}");
  EXPECT_EQ(parse_vsl_record_line(line).response.body, html);
  const std::string truncated = "{\"gantries\": [{\"id\": 74, \"posted";
  EXPECT_EQ(parse_vsl_record_line(vsl_record_line(response(7, 200, truncated), 8, VslBodyKind::unchecked)).response.body,
            truncated);
  // Invalid UTF-8 cannot go into a JSON string as it is: replaced, the line stays valid.
  const std::string bad_utf8 = "x\xff" "y";
  const std::string l = vsl_record_line(response(8, 200, bad_utf8), 9, VslBodyKind::unchecked);
  EXPECT_EQ(parse_vsl_record_line(l).response.body, "x\xEF\xBF\xBDy");
}

TEST(FwVslRecord, BadLinesAreRefusedWithTheReason) {
  try {
    (void)parse_vsl_record_line("{\"t_ns\":1,\"status\":200}");
    FAIL() << "a line without id was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "[json.exception.out_of_range.403] key 'id' not found");
  }
  auto refused = [](const std::string& line) {
    try {
      (void)parse_vsl_record_line(line);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(refused("{\"t_ns\":\"soon\",\"id\":1,\"status\":200}"),
            "t_ns: expected an integer of nanoseconds >= 0, got \"soon\"");
  // A float does not convert (1e30 past int64 was undefined behaviour), nor a negative time,
  // nor a status a truncation would have made 1410065408.
  EXPECT_EQ(refused("{\"t_ns\":1e30,\"id\":1,\"status\":200}"), "t_ns: expected an integer of nanoseconds >= 0, got 1e+30");
  EXPECT_EQ(refused("{\"t_ns\":-5,\"id\":1,\"status\":200}"), "t_ns: expected an integer of nanoseconds >= 0, got -5");
  EXPECT_EQ(refused("{\"t_ns\":9223372036854775808,\"id\":1,\"status\":200}"),
            "t_ns: expected an integer of nanoseconds >= 0, got 9223372036854775808");
  EXPECT_EQ(refused("{\"t_ns\":1,\"id\":1.5,\"status\":200}"), "id: expected an integer >= 0, got 1.5");
  EXPECT_EQ(refused("{\"t_ns\":1,\"id\":1,\"status\":1e10}"),
            "status: expected an HTTP status 0-999 (0: the transport failed), got 10000000000.0");
  EXPECT_EQ(refused("{\"t_ns\":1,\"id\":1,\"status\":1000}"),
            "status: expected an HTTP status 0-999 (0: the transport failed), got 1000");
  EXPECT_EQ(refused("[1, 2]"), "expected an object {\"t_ns\", \"id\", \"status\", ...}, got array");
  EXPECT_EQ(refused("{\"t_ns\":9223372036854775807,\"id\":0,\"status\":0}"), "(accepted)");
  EXPECT_THROW((void)parse_vsl_record_line("not json"), std::invalid_argument);
}

}  // namespace
}  // namespace sail::firmware
