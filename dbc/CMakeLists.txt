# The project DBC, compiled into a tiny library so every program has it without a path.
set(SAIL_PROJECT_DBC ${CMAKE_CURRENT_SOURCE_DIR}/toyota_rav4_tss2.dbc)
sail_embed_text(generated ${SAIL_PROJECT_DBC} sail::dbc toyota_rav4_tss2_text)
add_library(sail_project_dbc ${generated})
target_include_directories(sail_project_dbc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The firmware's telemetry DBC (sail_firmware.dbc, owned by firmware), compiled in the
# same way so sail-firmware and the bench decode the same layout without a path.
set(SAIL_FIRMWARE_DBC ${CMAKE_CURRENT_SOURCE_DIR}/sail_firmware.dbc)
sail_embed_text(generated_firmware_dbc ${SAIL_FIRMWARE_DBC} sail::dbc sail_firmware_text)
add_library(sail_firmware_dbc ${generated_firmware_dbc})

install(FILES toyota_rav4_tss2.dbc sail_firmware.dbc DESTINATION ${SAIL_INSTALL_DATADIR}/dbc)
