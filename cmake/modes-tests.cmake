# Tests of the modes area beyond the shared GoogleTest binary.
#
# marginal_modes_tests: the modes GoogleTest sources alone (also part of marginal_tests),
# for quick iteration on this area; not built by default.
add_executable(marginal_modes_tests EXCLUDE_FROM_ALL
  tests/regression/test_modes_reference.cpp
  tests/consistency/test_modes_lanczos.cpp
  tests/consistency/test_modes_gruneisen.cpp)
target_link_libraries(marginal_modes_tests PRIVATE marginal GTest::gtest GTest::gtest_main)
target_compile_definitions(marginal_modes_tests PRIVATE
  MARGINAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  MARGINAL_REFERENCE_DIR="${CMAKE_SOURCE_DIR}/../shared/reference-data")
