# The programs' shared plumbing: exit codes of what the work throws, the stop-on-signal
# flag under real signals.
sail_test_binary(sail_cli_tests LIBS sail_cli)
