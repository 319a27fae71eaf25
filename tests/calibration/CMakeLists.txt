# The plant fit: drive extraction from frames with known answers, and fits of synthetic
# drives simulated with known coefficients (recovered over several seeds). The controller
# fit: the lockstep bench's own telemetry, run in process (so it links sail_bench).
# COST: ctest -j starts these first. The recovery test is the longest of the suite (it
# profiles the dead time of four drives; a minute and more under the sanitizers), and
# started last it would be the whole run's tail.
sail_test_binary(sail_calibration_tests LIBS sail_calibration sail_bench PROPERTIES COST 1000)
