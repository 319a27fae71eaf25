# sail_text: the text helpers every part shares (JSON strings, short decimal figures).
# It depends on the standard library only, so any library of the project may link it.
add_library(sail_text src/json.cpp src/number.cpp)
target_include_directories(sail_text PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(sail_text PUBLIC cxx_std_20)
