# The plant: dynamics, the PCM, cruise, driver, route, traffic and its operations, radar,
# GPS and the NMEA it writes (read back with the firmware's parser, the product's), the
# car's CAN messages, params and scenarios.
sail_test_binary(sail_vehicle_model_tests NO_UNITY LIBS sail_vehicle_model sail_firmware_core nlohmann_json::nlohmann_json)
# round_half_away.hpp is the plant's own (src/), tested directly against std::round.
target_include_directories(sail_vehicle_model_tests PRIVATE ${CMAKE_SOURCE_DIR}/vehicle_model/src)
