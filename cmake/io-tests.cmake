# Command-line tests of the readers and writers: the corpus of broken inputs and impossible
# parameters (one line on stderr, exit status, no output left behind), exact round trips,
# byte-identical outputs for the same seed, h5py readability.
add_test(NAME cli_errors
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/test_errors.sh $<TARGET_FILE:marginal_cli> ${CMAKE_SOURCE_DIR})
add_test(NAME cli_roundtrip
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/test_roundtrip.sh $<TARGET_FILE:marginal_cli> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli_errors cli_roundtrip PROPERTIES LABELS "fast" TIMEOUT 300)
