list(APPEND MARGINAL_TEST_SOURCES
  tests/unit/test_core.cpp)
