list(APPEND MARGINAL_SOURCES
  src/io/TextFormat.cpp
  src/io/SystemFile.cpp
  src/io/Hdf5.cpp
  src/io/Export.cpp)
