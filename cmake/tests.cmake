list(APPEND MARGINAL_TEST_SOURCES
  tests/unit/test_core.cpp
  tests/regression/test_reference_moduli.cpp)
