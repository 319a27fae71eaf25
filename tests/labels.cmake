# ctest include file, run in each test folder after its GoogleTest binary's tests are
# discovered (the list SAIL_TESTS, names "<folder>.<Suite>.<Test>"): labels each test by its
# name, one rule for every binary. "integration": the test drives a program, a socket, an
# HTTP server or a database file (everything in tests/integration/, and suites named
# *Integration* in a part's folder); "unit": the rest, pure code in process.
#
# "tsan" as well: the test starts threads, in process or in a program it runs, and so is
# what the ThreadSanitizer tree (SAIL_TSAN, build-tsan/) runs. A new threaded test goes
# here, under the thread it exercises, and its file in its binary's TSAN_SOURCES
# (sail_test_binary, tests/CMakeLists.txt): the TSan tree compiles those files alone.
set(sail_tsan_tests
  # SimClock and SimBus shared between threads; the log reader on a live pipe.
  "^can\\.ClockSim\\.ConcurrentAdvanceEndsAtTheMaximum$"
  "^can\\.SimBus\\.(RealClockWaitsForTheFrame|ConcurrentSendersAllArrive)$"
  "^can\\.LogOpen\\.LivePipeYieldsTheFirstFrameBeforeEndOfInput$"
  # The libcurl VslClient's thread against a cpp-httplib test server (its own threads),
  # in process and inside sail-firmware.
  "^firmware\\.FwIntegration\\.(SimBusAndHttpServerThroughOutages|ClientReportsTransportFailures)$"
  "^firmware\\.FwIntegrationProgram\\.(RunsOnUdpAndStopsCleanlyOnSigterm|VslLogRecordsEveryResponseTheFirmwareGets)$"
  # The VSL server: httplib's listener and worker pool, the snapshot builder; in process
  # and as sail-vsl serve (with concurrent posting clients).
  "^vsl\\.VslIntegrationServer\\."
  "^vsl\\.VslIntegrationCli\\.ServeAnswersCurlAndStopsCleanlyOnSigterm$"
  "^vsl\\.VslIntegrationDurability\\."
  # sail-bench: the processes and hil modes (a stderr drainer thread per child; sail-vsl
  # serve, sail-firmware's VslClient, sail-plant's VslPoster), the sweep's worker pool on
  # two threads (--jobs 2; the other sweep tests run the default --jobs 1, one worker and
  # nothing concurrent, for 1.5 and 3.5 min under TSan on the shared 2 cores).
  "^integration\\.BenchProcesses\\."
  "^integration\\.BenchHil\\.(AControllerThatNeverSendsIsAClearErrorAfterTheTimeout|TheScenarioClockStartsAtTheControllersFirstAccControl)$"
  "^integration\\.SailBench\\.SweepShardsMergeToTheSameRowsAsOneRun$")
foreach(t IN LISTS SAIL_TESTS)
  if(t MATCHES "^integration\\." OR t MATCHES "^[a-z_]+\\.[A-Za-z0-9_]*Integration")
    set(labels integration)
    # The fault matrix's real-process case: also under ctest -L faults, with bench_fault_matrix.
    if(t MATCHES "^integration\\.BenchProcesses\\.FirmwareKilledAndRestarted")
      list(APPEND labels faults)
    endif()
  else()
    set(labels unit)
  endif()
  foreach(re IN LISTS sail_tsan_tests)
    if(t MATCHES "${re}")
      list(APPEND labels tsan)
      break()
    endif()
  endforeach()
  set_tests_properties("${t}" PROPERTIES LABELS "${labels}")
endforeach()
