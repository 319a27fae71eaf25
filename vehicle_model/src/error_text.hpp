// Numbers in the vehicle model's error messages (internal to the library).
#pragma once

#include <sstream>
#include <string>

namespace sail::vehicle_model {

// Ten significant digits: "0.05", "1e+99", "nan", what a user typed back at them.
inline std::string error_number(double x) {
  std::ostringstream os;
  os.precision(10);
  os << x;
  return os.str();
}

}  // namespace sail::vehicle_model
