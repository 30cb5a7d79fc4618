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

# The command-line contract (keys, default sweep, errors) and the exported problem
# checked with scipy: G* = 1 / (V b^T (K + i omega B)^-1 b).
add_test(NAME rheology.cli
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/test_rheology_cli.sh
          $<TARGET_FILE:marginal_cli> ${CMAKE_SOURCE_DIR}/../shared/reference-data)
set_tests_properties(rheology.cli PROPERTIES LABELS "fast" TIMEOUT 300)
add_test(NAME rheology.damping_export_scipy
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/cli/test_damping_export.py
          $<TARGET_FILE:marginal_cli> ${CMAKE_SOURCE_DIR}/../shared/reference-data)
set_tests_properties(rheology.damping_export_scipy PROPERTIES LABELS "fast" TIMEOUT 300)
