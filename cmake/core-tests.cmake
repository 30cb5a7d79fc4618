# Command-line tests of the foundation (pack / relax / info): the report describes the
# written file, recomputed from scratch without our code (tests/cli/h5check.py).
add_test(NAME cli_pack_report
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/test_report.sh $<TARGET_FILE:marginal_cli> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli_pack_report PROPERTIES LABELS "fast" TIMEOUT 300)
