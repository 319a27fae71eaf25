# The plant: RAV4 longitudinal dynamics, cruise state machine, human driver, I-24 route,
# traffic and traffic operations, radar and GPS sensors, the car's CAN messages.
# The default params file (the car fitted to a recorded drive) is compiled in, so the main
# job runs on a machine without the source tree.
set(SAIL_DEFAULT_PARAMS ${CMAKE_SOURCE_DIR}/calibration/params/rav4_2020_default.json)
sail_embed_text(generated_params ${SAIL_DEFAULT_PARAMS} sail::vehicle_model default_params_text)
add_library(sail_vehicle_model
  src/acc_gains.cpp
  src/car_can.cpp
  src/cruise.cpp
  src/driver.cpp
  src/dynamics.cpp
  src/gps.cpp
  src/gps_output.cpp
  src/nmea.cpp
  src/params.cpp
  src/plant.cpp
  src/plant_log.cpp
  src/radar.cpp
  src/route.cpp
  src/scenario.cpp
  src/traffic.cpp
  src/traffic_ops.cpp
  ${generated_params})
target_include_directories(sail_vehicle_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
target_link_libraries(sail_vehicle_model PUBLIC sail_can sail_project_dbc sail_corridor nlohmann_json::nlohmann_json PRIVATE sail_text)
target_compile_definitions(sail_vehicle_model PUBLIC SAIL_PARAMS_DIR="${CMAKE_SOURCE_DIR}/calibration/params"
  SAIL_VEHICLE_MODEL_SCENARIOS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")

install(DIRECTORY scenarios/ DESTINATION ${SAIL_INSTALL_DATADIR}/scenarios FILES_MATCHING PATTERN "*.json")
