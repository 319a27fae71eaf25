# The I-24 corridor table (format sail.i24_corridor/1: centre line, VSL gantries, detector
# stations, SMART Corridor polygon): its types, its one parser and the table itself,
# compiled in. Pure (the standard library and nlohmann-json), so the firmware core, the VSL
# feed and the plant all read the table the same way.
sail_embed_text(generated_corridor ${CMAKE_CURRENT_SOURCE_DIR}/data/i24_corridor.json sail::corridor i24_corridor_text)
add_library(sail_corridor src/corridor.cpp ${generated_corridor})
target_include_directories(sail_corridor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(sail_corridor PUBLIC cxx_std_20)
target_link_libraries(sail_corridor PRIVATE sail_text nlohmann_json::nlohmann_json)
# Where the table lives in the source tree, for tests and tools that check or regenerate it.
target_compile_definitions(sail_corridor PRIVATE SAIL_CORRIDOR_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

install(FILES data/i24_corridor.json DESTINATION ${SAIL_INSTALL_DATADIR}/corridor)
