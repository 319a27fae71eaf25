# The project DBC, compiled into a tiny library so every program has it without a path.
set(SAIL_PROJECT_DBC ${CMAKE_CURRENT_SOURCE_DIR}/toyota_rav4_tss2.dbc)
set(generated ${CMAKE_CURRENT_BINARY_DIR}/project_dbc.cpp)
add_custom_command(OUTPUT ${generated}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${SAIL_PROJECT_DBC} -DOUTPUT=${generated} -DNAMESPACE=sail::dbc
          -DNAME=toyota_rav4_tss2_text -P ${CMAKE_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${SAIL_PROJECT_DBC} ${CMAKE_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding toyota_rav4_tss2.dbc")
add_library(sail_project_dbc ${generated})
target_include_directories(sail_project_dbc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The firmware's telemetry DBC (sail_firmware.dbc, owned by firmware_shim), compiled in the
# same way so sail-firmware and the bench decode the same layout without a path.
set(SAIL_FIRMWARE_DBC ${CMAKE_CURRENT_SOURCE_DIR}/sail_firmware.dbc)
set(generated_firmware_dbc ${CMAKE_CURRENT_BINARY_DIR}/sail_firmware_dbc.cpp)
add_custom_command(OUTPUT ${generated_firmware_dbc}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${SAIL_FIRMWARE_DBC} -DOUTPUT=${generated_firmware_dbc} -DNAMESPACE=sail::dbc
          -DNAME=sail_firmware_text -P ${CMAKE_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${SAIL_FIRMWARE_DBC} ${CMAKE_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding sail_firmware.dbc")
add_library(sail_firmware_dbc ${generated_firmware_dbc})
