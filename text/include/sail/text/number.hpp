// Numbers as short decimal text for people (messages, tables, chart ticks).
#pragma once

#include <string>

namespace sail::text {

// x with `decimals` decimals, then trailing zeros and a bare point dropped, and "-0" as
// "0": 12.5, 3, 4.347 (printf's text for infinities and NaN as it is).
std::string trimmed_fixed(double x, int decimals);

}  // namespace sail::text
