# The plant fit (recorded drives -> fitted vehicle params, through the bench's own
# dynamics on Ceres Jets) and the controller fit (the firmware's gains from its telemetry,
# a stock ACC's car-following gains). Only sail-calibrate and its tests link it (the
# firmware never does).
find_package(Ceres REQUIRED)
add_library(sail_calibration src/drive.cpp src/plant_fit.cpp src/controller_fit.cpp)
target_include_directories(sail_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sail_calibration PUBLIC sail_can sail_vehicle_model
  PRIVATE sail_firmware_core sail_firmware_dbc nlohmann_json::nlohmann_json Ceres::ceres)

install(DIRECTORY params/ DESTINATION ${SAIL_INSTALL_DATADIR}/params FILES_MATCHING PATTERN "*.json")
