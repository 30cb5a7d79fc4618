# Tests of the rheology area beyond the shared GoogleTest binary.
#
# marginal_rheology_tests (the area's GoogleTest sources alone) is made in CMakeLists.txt.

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
