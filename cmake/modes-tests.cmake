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

# The `marginal modes` command-line contract (keys, sum rules, files, exit codes).
add_test(NAME modes.cli
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/consistency/test_modes_cli.sh
          $<TARGET_FILE:marginal_cli> ${CMAKE_SOURCE_DIR}/../shared/reference-data)
set_tests_properties(modes.cli PROPERTIES LABELS "fast" TIMEOUT 300)
