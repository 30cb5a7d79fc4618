# GoogleTest sources of the foundation (unit, consistency, regression). Other areas append
# their own sources in their own fragments.
list(APPEND MARGINAL_TEST_SOURCES
  tests/unit/test_core.cpp
  tests/unit/test_neighbour_list.cpp
  tests/unit/test_io.cpp
  tests/consistency/test_packing_derivatives.cpp
  tests/consistency/test_fire.cpp
  tests/regression/test_reference_moduli.cpp)
