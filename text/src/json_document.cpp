#include "sail/text/json_document.hpp"

#include <algorithm>
#include <string>

namespace sail::text {

using json = nlohmann::json;

std::string line_column_text(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1, line_start = 0;
  for (std::size_t i = 0; i < offset; ++i)
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  return "line " + std::to_string(line) + ", column " + std::to_string(offset - line_start + 1);
}

namespace {

// nlohmann's DOM builder behind a depth count, so a document nested too deeply is refused
// before it is built; its errors are kept to be worded with a line and a column.
class LimitedSax {
 public:
  LimitedSax(json& root, int max_depth) : dom_(root, true), max_depth_(max_depth) {}

  bool null() { return dom_.null(); }
  bool boolean(bool v) { return dom_.boolean(v); }
  bool number_integer(json::number_integer_t v) { return dom_.number_integer(v); }
  bool number_unsigned(json::number_unsigned_t v) { return dom_.number_unsigned(v); }
  bool number_float(json::number_float_t v, const std::string& s) { return dom_.number_float(v, s); }
  bool string(std::string& v) { return dom_.string(v); }
  bool binary(json::binary_t& v) { return dom_.binary(v); }
  bool start_object(std::size_t n) { return open() && dom_.start_object(n); }
  bool start_array(std::size_t n) { return open() && dom_.start_array(n); }
  bool end_object() {
    --depth_;
    return dom_.end_object();
  }
  bool end_array() {
    --depth_;
    return dom_.end_array();
  }
  bool key(std::string& k) { return dom_.key(k); }
  bool parse_error(std::size_t position, const std::string& token, const nlohmann::detail::exception& ex) {
    position_ = position;
    if (ex.id == 406) {  // number overflow: point at the number, not past it
      position_ = position > token.size() ? position - token.size() + 1 : 1;
      reason_ = "number " + token + " is out of range";
      return false;
    }
    // "[json.exception.parse_error.101] parse error at line 1, column 2: syntax error ..."
    // without the prefix, whose place is given the project's way.
    std::string w = ex.what();
    std::size_t colon = w.find(": ", w.find("column"));
    reason_ = "not valid JSON: " + (colon == std::string::npos ? w : w.substr(colon + 2));
    return false;
  }

  const std::string& reason() const { return reason_; }
  std::size_t position() const { return position_; }  // 1-based, of the last byte read
  bool too_deep() const { return too_deep_; }

 private:
  bool open() {
    if (depth_ >= max_depth_) {
      too_deep_ = true;
      reason_ = "nested deeper than " + std::to_string(max_depth_) + " levels";
      return false;
    }
    ++depth_;
    return true;
  }

  nlohmann::detail::json_sax_dom_parser<json> dom_;
  int max_depth_;
  int depth_ = 0;
  bool too_deep_ = false;
  std::string reason_;
  std::size_t position_ = 0;
};

}  // namespace

// The SAX interface gives no positions outside errors, so the bracket is found again here.
std::size_t too_deep_offset(std::string_view text, int max_depth) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) return i;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return text.size();
}

json parse_json_document(std::string_view text, const JsonLimits& limits) {
  if (text.size() > limits.max_bytes)
    throw std::invalid_argument("larger than " + byte_size_text(limits.max_bytes) + ", the most read from one document");
  json root;
  LimitedSax sax(root, limits.max_depth);
  bool ok = false;
  try {
    ok = json::sax_parse(text.begin(), text.end(), &sax);
  } catch (const json::exception& e) {
    // The DOM builder's own refusals (none are known for text input) keep their words.
    throw std::invalid_argument(std::string("not valid JSON: ") + e.what());
  }
  if (ok) return root;
  if (sax.too_deep())
    throw std::invalid_argument(line_column_text(text, too_deep_offset(text, limits.max_depth)) + ": " + sax.reason());
  std::size_t at = sax.position() > 0 ? sax.position() - 1 : 0;
  throw std::invalid_argument(line_column_text(text, at) + ": " + (sax.reason().empty() ? "not valid JSON" : sax.reason()));
}

}  // namespace sail::text
