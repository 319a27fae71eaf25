# Runs inside ctest after the discovered sail_vsl_tests (LABELS set here append, so the
# discovery sets none): pure-core tests (VslCore*) get label unit, the rest integration.
foreach(t IN LISTS SAIL_VSL_TESTS)
  if(t MATCHES "^VslCore")
    set_tests_properties("${t}" PROPERTIES LABELS unit)
  else()
    set_tests_properties("${t}" PROPERTIES LABELS integration)
  endif()
endforeach()
