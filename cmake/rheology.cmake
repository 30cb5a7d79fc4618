# Viscoelasticity (issue 5): damping laws, G*(omega), relaxation spectra, correlations.
list(APPEND MARGINAL_SOURCES
  src/rheology/DampedSystem.cpp
  src/rheology/EquivalentDamping.cpp
  src/rheology/CholeskyFamily.cpp
  src/rheology/ComplexLU.cpp
  src/rheology/Transfer.cpp
  src/rheology/ComplexModulus.cpp
  src/rheology/RelaxationSpectrum.cpp
  src/rheology/NonAffine.cpp)
set(MARGINAL_rheology_TEST_SOURCES
  tests/unit/test_damping_laws.cpp
  tests/consistency/test_rheology_consistency.cpp
  tests/regression/test_rheology_reference.cpp)
list(APPEND MARGINAL_TEST_SOURCES ${MARGINAL_rheology_TEST_SOURCES})
