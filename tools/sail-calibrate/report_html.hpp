// sail-calibrate's HTML report: self-contained (inline SVG, no script, no network), like
// sail-bench's report.html.
#pragma once

#include <string>
#include <vector>

#include "sail/calibration/plant_fit.hpp"
#include "sail/vehicle_model/params.hpp"

// Measured and simulated speed and acceleration per window, the speed residuals, and the
// coefficients: the fit's (with their +-1 sd) when `fit` is given, and every coefficient of
// `doc` with its source. Throws std::runtime_error when the file cannot be written.
void write_calibration_report(const std::string& path, const std::string& log, const sail::vehicle_model::ParamsDocument& doc,
                              const sail::calibration::PlantFitResult* fit, const std::vector<sail::calibration::WindowTrace>& traces);
