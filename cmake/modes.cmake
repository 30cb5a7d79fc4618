# The modes area (issue 4): normal modes, DOS, couplings, Lanczos measures, Grueneisen.
list(APPEND MARGINAL_SOURCES
  src/modes/ModeProblem.cpp
  src/modes/DenseEigen.cpp
  src/modes/ModeProperties.cpp
  src/modes/PseudoInverse.cpp
  src/modes/ShiftInvert.cpp
  src/modes/Lanczos.cpp
  src/modes/StochasticDos.cpp
  src/modes/Spectrum.cpp
  src/modes/Gruneisen.cpp
  src/modes/NormalModes.cpp)
set(MARGINAL_modes_TEST_SOURCES
  tests/regression/test_modes_reference.cpp
  tests/consistency/test_modes_lanczos.cpp
  tests/consistency/test_modes_gruneisen.cpp)
list(APPEND MARGINAL_TEST_SOURCES ${MARGINAL_modes_TEST_SOURCES})
