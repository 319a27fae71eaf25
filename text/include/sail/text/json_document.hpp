// JSON documents read from outside (configs, scenarios, params, bands, matrices, VSL
// snapshots and records), parsed with limits: nlohmann's parser follows any nesting, and
// 100,000 levels crashed sail-firmware --config; a number past a double (1e400) surfaces
// as an internal out_of_range error with no position.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string_view>

#include "sail/text/file.hpp"

namespace sail::text {

struct JsonLimits {
  std::size_t max_bytes = kMaxDocumentBytes;
  int max_depth = 256;  // arrays and objects inside one another; real configs use 4 or 5
};

// Parses text as one JSON document. Throws std::invalid_argument with a message that names
// the place and leaves the file's name to the caller:
//   "line 1, column 257: nested deeper than 256 levels"
//   "line 2, column 12: number 1e400 is out of range"
//   "line 3, column 1: not valid JSON: syntax error while parsing object - unexpected '}'; expected string literal"
//   "larger than 64 MiB, the most read from one document"
nlohmann::json parse_json_document(std::string_view text, const JsonLimits& limits = {});

// The offset of the first '[' or '{' (outside strings) that opens a level deeper than
// max_depth, or text.size() when there is none. For parsers of their own (SAX) that must
// refuse such nesting before a DOM is built from the same text.
std::size_t too_deep_offset(std::string_view text, int max_depth);

// "line L, column C" of the byte at offset (0-based) in text.
std::string line_column_text(std::string_view text, std::size_t offset);

}  // namespace sail::text
