# The plant fit: recorded drives -> fitted vehicle params, through the bench's own dynamics
# on Ceres Jets. Only sail-calibrate and its tests link it (the firmware never does).
find_package(Ceres REQUIRED)
add_library(sail_calibration src/drive.cpp src/plant_fit.cpp)
target_include_directories(sail_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sail_calibration PUBLIC sail_can sail_vehicle_model PRIVATE Ceres::ceres)
