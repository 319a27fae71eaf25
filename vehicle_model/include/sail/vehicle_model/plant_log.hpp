// The plant's state log: the CSV that sail-plant --log writes at 10 Hz and lockstep writes
// as DIR/plant.csv, which `sail-bench report` reads back (bench/from_log.hpp). Every number
// is written to its double's last digit (%.17g), so a report rebuilt from it has the run's
// own figures, not ones rounded to the millimetre.
#pragma once

#include <string>
#include <string_view>

#include "sail/vehicle_model/plant.hpp"

namespace sail::vehicle_model {

// The header, without the newline.
std::string_view plant_log_header() noexcept;
// One row for a plant state, with its newline (empty fields for a missing lead or pilot).
std::string plant_log_line(const PlantState& state);

}  // namespace sail::vehicle_model
