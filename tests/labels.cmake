# ctest include file, run in each test folder after its GoogleTest binary's tests are
# discovered (the list SAIL_TESTS, names "<folder>.<Suite>.<Test>"): labels each test by its
# name, one rule for every binary. "integration": the test drives a program, a socket, an
# HTTP server or a database file (everything in tests/integration/, and suites named
# *Integration* in a part's folder); "unit": the rest, pure code in process.
foreach(t IN LISTS SAIL_TESTS)
  if(t MATCHES "^integration\\." OR t MATCHES "^[a-z_]+\\.[A-Za-z0-9_]*Integration")
    set_tests_properties("${t}" PROPERTIES LABELS integration)
    # The fault matrix's real-process case: also under ctest -L faults, with bench_fault_matrix.
    if(t MATCHES "^integration\\.BenchProcesses\\.FirmwareKilledAndRestarted")
      set_tests_properties("${t}" PROPERTIES LABELS "integration;faults")
    endif()
  else()
    set_tests_properties("${t}" PROPERTIES LABELS unit)
  endif()
endforeach()
