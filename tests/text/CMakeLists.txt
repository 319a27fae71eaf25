# The text helpers: JSON strings as a JSON parser reads them back, short decimal figures.
sail_test_binary(sail_text_tests LIBS sail_text nlohmann_json::nlohmann_json)
