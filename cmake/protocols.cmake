list(APPEND MARGINAL_SOURCES
  src/protocols/Relax.cpp
  src/protocols/Summary.cpp)
