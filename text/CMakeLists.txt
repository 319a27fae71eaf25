# sail_text: the text helpers every part shares: JSON strings, short decimal figures,
# bounded reads of whole files and lines, and JSON documents parsed with limits. It depends
# on the standard library and nlohmann-json (header-only) only, so any library of the
# project, the firmware's included, may link it.
add_library(sail_text src/json.cpp src/number.cpp src/file.cpp src/json_document.cpp src/svg.cpp)
target_include_directories(sail_text PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(sail_text PUBLIC cxx_std_20)
target_link_libraries(sail_text PUBLIC nlohmann_json::nlohmann_json)
