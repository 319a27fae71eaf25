# The plant: RAV4 longitudinal dynamics, cruise state machine, human driver, I-24 route,
# traffic and traffic operations, radar and GPS sensors, the car's CAN messages.
file(GLOB SAIL_VEHICLE_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# The default params file (the car fitted to a recorded drive) is compiled in, so the main
# job runs on a machine without the source tree.
set(SAIL_DEFAULT_PARAMS ${CMAKE_SOURCE_DIR}/calibration/params/rav4_2020_default.json)
sail_embed_text(generated_params ${SAIL_DEFAULT_PARAMS} sail::vm default_params_text)
add_library(sail_vehicle_model ${SAIL_VEHICLE_MODEL_SOURCES} ${generated_params})
target_include_directories(sail_vehicle_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
target_link_libraries(sail_vehicle_model PUBLIC sail_can sail_project_dbc nlohmann_json::nlohmann_json)
target_compile_definitions(sail_vehicle_model PUBLIC SAIL_VEHICLE_MODEL_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  SAIL_PARAMS_DIR="${CMAKE_SOURCE_DIR}/calibration/params"
  SAIL_VEHICLE_MODEL_SCENARIOS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")
