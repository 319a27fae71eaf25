// What the project's self-contained HTML pages (report.html, sail-can plot) share: text
// made safe inside HTML and SVG, and the step between an axis's ticks.
#pragma once

#include <string>
#include <string_view>

namespace sail::text {

// `&`, `<`, `>` and `"` as entities: safe in element text and in quoted attributes.
std::string html_escape(std::string_view text);

// 1, 2 or 5 times a power of ten, near range / target (1 for an empty or invalid range).
double nice_step(double range, int target);

}  // namespace sail::text
