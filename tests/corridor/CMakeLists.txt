# The corridor table: its one parser (every refusal with the file and the key), and the
# compiled-in I-24 table against the file it was made from.
sail_test_binary(sail_corridor_tests LIBS sail_corridor nlohmann_json::nlohmann_json)
