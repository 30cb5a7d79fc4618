# Command-line tests of the linear area (moduli, hessian + scipy, network pd/rc).
add_test(NAME linear.cli
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/consistency/test_elasticity_cli.sh
          $<TARGET_FILE:marginal_cli> ${CMAKE_SOURCE_DIR}/../shared/reference-data ${CMAKE_SOURCE_DIR})
set_tests_properties(linear.cli PROPERTIES LABELS "fast" TIMEOUT 300)
