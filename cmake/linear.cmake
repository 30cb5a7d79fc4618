# The linear area (issue 3): Hessian assembly, CHOLMOD, elasticity, networks.
list(APPEND MARGINAL_SOURCES
  src/core/HugePages.cpp
  src/linear/SparseCholesky.cpp
  src/linear/GeometricDissection.cpp
  src/linear/SplitSchur.cpp
  src/linear/ZeroModes.cpp
  src/linear/LinearResponse.cpp
  src/linear/Elasticity.cpp
  src/protocols/Networks.cpp)
list(APPEND MARGINAL_TEST_SOURCES
  tests/consistency/test_hessian_fd.cpp
  tests/consistency/test_elasticity.cpp
  tests/unit/test_networks.cpp
  tests/regression/test_reference_moduli.cpp)
