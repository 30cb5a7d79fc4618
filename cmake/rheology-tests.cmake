# Tests of the rheology area beyond the shared GoogleTest binary.
#
# marginal_rheology_tests: the rheology GoogleTest sources alone (also part of
# marginal_tests), for quick iteration on this area; not built by default.
add_executable(marginal_rheology_tests EXCLUDE_FROM_ALL
  tests/unit/test_damping_laws.cpp
  tests/consistency/test_rheology_consistency.cpp
  tests/regression/test_rheology_reference.cpp)
target_link_libraries(marginal_rheology_tests PRIVATE marginal GTest::gtest GTest::gtest_main)
target_compile_definitions(marginal_rheology_tests PRIVATE
  MARGINAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  MARGINAL_REFERENCE_DIR="${CMAKE_SOURCE_DIR}/../shared/reference-data")
