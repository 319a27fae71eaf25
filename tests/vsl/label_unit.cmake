# Runs inside ctest after the discovered sail_vsl_tests: the pure-core tests get label unit.
foreach(t IN LISTS SAIL_VSL_TESTS)
  if(t MATCHES "^VslCore")
    set_tests_properties("${t}" PROPERTIES LABELS unit)
  endif()
endforeach()
