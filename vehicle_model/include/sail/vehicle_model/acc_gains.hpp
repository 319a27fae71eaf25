// A gains file for the traffic's ACC drivers (the Gunter et al. linear model, LinearParams):
// what `sail-calibrate fit-controller --model stock-acc --out F` writes, and what a
// scenario's traffic.acc_gains_file loads.
//
//   {"format": "sail.acc_gains/1", "model": "gunter_linear",
//    "form": "a = k1 (s - min_gap - tau v) + k2 (v_l - v)",
//    "gains": {"k1": 0.1, "k2": 0.4, "tau_s": 1.5, "min_gap_m": 2.0},
//    "stddev": {...}, "fit": {...}, "source": "..."}
//
// Only "gains" is read (k1, k2 and tau_s required, min_gap_m optional); "stddev", "fit",
// "source", "form" and "description" document it. Unknown keys are errors.
#pragma once

#include <string>

#include "sail/vehicle_model/traffic.hpp"

namespace sail::vehicle_model {

struct AccGains {
  double k1 = 0.10;        // 1/s^2
  double k2 = 0.40;        // 1/s
  double tau_s = 1.5;      // s
  double min_gap_m = 2.0;  // m (the file's, or LinearParams' default when absent)
  std::string source;      // the file's "source", "" when absent
};

// Throws std::invalid_argument "<source>: <key>: <what>" for bad JSON, unknown keys, a
// missing gain or a value out of range (k1 0..5, k2 0..5, tau_s 0.1..10, min_gap_m 0..50).
AccGains parse_acc_gains(const std::string& text, const std::string& source);
AccGains load_acc_gains(const std::string& path);

// The gains set into an ACC driver's parameters (the others kept).
void apply(const AccGains& g, LinearParams& p);

}  // namespace sail::vehicle_model
