# The Raspberry Pi's Debian package (cpack -G DEB in a build tree: sail-firmware_<version>_<arch>.deb):
# sail-firmware and sail-can, a default config in /etc/sail/, the systemd service and its
# system user, the can0 network file, log rotation for /var/log/sail/.
set(pkg ${CMAKE_CURRENT_SOURCE_DIR})
set(doc ${CMAKE_INSTALL_DATADIR}/doc/sail-firmware)
# The default config: every parameter with its default, as the built firmware prints it.
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/firmware.json
  COMMAND ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:sail-firmware> --print-config > ${CMAKE_CURRENT_BINARY_DIR}/firmware.json
  DEPENDS sail-firmware VERBATIM)
# Debian wants the changelog compressed with the greatest compression and no timestamp.
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz
  COMMAND gzip -9n -c ${pkg}/changelog > ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz
  DEPENDS ${pkg}/changelog VERBATIM)
add_custom_target(sail_firmware_package_files ALL
  DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/firmware.json ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz)

install(FILES ${CMAKE_CURRENT_BINARY_DIR}/firmware.json DESTINATION /etc/sail COMPONENT firmware)
install(FILES ${pkg}/sail-firmware.default DESTINATION /etc/default RENAME sail-firmware COMPONENT firmware)
install(FILES ${pkg}/sail-firmware.logrotate DESTINATION /etc/logrotate.d RENAME sail-firmware COMPONENT firmware)
install(FILES ${pkg}/sail-firmware.service DESTINATION lib/systemd/system COMPONENT firmware)
install(FILES ${pkg}/sail-firmware.sysusers DESTINATION lib/sysusers.d RENAME sail-firmware.conf COMPONENT firmware)
install(FILES ${pkg}/80-sail-can0.network DESTINATION lib/systemd/network COMPONENT firmware)
install(FILES ${pkg}/copyright ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz DESTINATION ${doc} COMPONENT firmware)

set(CPACK_PACKAGE_NAME sail-firmware)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "SAIL bench developers <sail-bench@example.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "ACC setpoints from variable speed limits (SAIL bench firmware)")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "The SAIL bench's production controller for a Toyota RAV4 on a
Raspberry Pi with a CAN interface: it reads the car's CAN, a GPS and
the I-24 SMART Corridor's variable speed limit feed and writes
ACC_CONTROL. Also sail-can, the CAN kit's tool.")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
# Debian's name for the target: the cross build makes an arm64 package on an amd64 machine.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
endif()
set(SAIL_DEB_ARCH ${CPACK_DEBIAN_PACKAGE_ARCHITECTURE} CACHE INTERNAL "The Debian architecture of the build's package")
set(CPACK_COMPONENTS_ALL firmware)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_NAME sail-firmware)
set(CPACK_DEBIAN_FIRMWARE_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "can-utils, logrotate")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_CONTROL_EXTRA ${pkg}/postinst ${CMAKE_CURRENT_BINARY_DIR}/conffiles)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/conffiles "/etc/sail/firmware.json\n/etc/default/sail-firmware\n/etc/logrotate.d/sail-firmware\n")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
