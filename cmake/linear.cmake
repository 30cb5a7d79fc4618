list(APPEND MARGINAL_SOURCES
  src/linear/SparseCholesky.cpp
  src/linear/Elasticity.cpp)
