# Tests of the modes area beyond the shared GoogleTest binary.
#
# marginal_modes_tests (the area's GoogleTest sources alone) is made in CMakeLists.txt.

# The `marginal modes` command-line contract (keys, sum rules, files, exit codes).
add_test(NAME modes.cli
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/consistency/test_modes_cli.sh
          $<TARGET_FILE:marginal_cli> ${CMAKE_SOURCE_DIR}/../shared/reference-data)
set_tests_properties(modes.cli PROPERTIES LABELS "fast" TIMEOUT 300)
