# Runs inside ctest after the discovered sail_firmware_tests: FwIntegration* tests (HTTP,
# buses, the built program) get label integration, the rest (pure core) unit.
foreach(t IN LISTS SAIL_FIRMWARE_TESTS)
  if(t MATCHES "^FwIntegration")
    set_tests_properties("${t}" PROPERTIES LABELS integration)
  else()
    set_tests_properties("${t}" PROPERTIES LABELS unit)
  endif()
endforeach()
