cmake_minimum_required(VERSION 3.20)
project(marginal VERSION 0.1.0 LANGUAGES C CXX)

# ---------------------------------------------------------------- options
option(MARGINAL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MARGINAL_BENCH "Build the benchmarks" ON)
option(MARGINAL_TESTS "Build the tests" ON)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Portable code generation: no -march=native in the default build.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

add_compile_options(-Wall -Wextra -Wpedantic -Wno-unused-parameter)
# sqrt never sets errno (the code does not read it): lets the compiler use the sqrtsd
# instruction without a branch to libm in the pair loops. Results are unchanged (IEEE
# sqrt is correctly rounded either way).
add_compile_options(-fno-math-errno)
if(MARGINAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---------------------------------------------------------------- dependencies
# Every one of these is a Debian 12 package listed in scripts/debian-packages.txt.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
foreach(lib cholmod umfpack amd colamd camd ccolamd suitesparseconfig metis)
  find_library(SS_${lib} ${lib} REQUIRED)
  list(APPEND SUITESPARSE_LIBS ${SS_${lib}})
endforeach()
# NOTE: link OpenBLAS by name so that the optimized BLAS/LAPACK is used whatever
# update-alternatives says (Debian's default libblas.so.3 may be the reference BLAS).
find_library(OPENBLAS_LIB NAMES openblas REQUIRED)
find_library(LAPACKE_LIB NAMES lapacke REQUIRED)

# ---------------------------------------------------------------- library
set(MARGINAL_SOURCES "")
set(MARGINAL_APP_SOURCES "")
set(MARGINAL_TEST_SOURCES "")
# One fragment per area lists its own sources (explicit lists, no globbing).
foreach(area core systems minimize protocols linear modes rheology io app tests)
  if(EXISTS ${CMAKE_SOURCE_DIR}/cmake/${area}.cmake)
    include(${CMAKE_SOURCE_DIR}/cmake/${area}.cmake)
  endif()
endforeach()

configure_file(cmake/Version.hpp.in ${CMAKE_BINARY_DIR}/generated/marginal/Version.hpp)

add_library(marginal ${MARGINAL_SOURCES})
target_include_directories(marginal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:include>)
target_include_directories(marginal SYSTEM PUBLIC ${CHOLMOD_INCLUDE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(marginal PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json
  fmt::fmt ${SUITESPARSE_LIBS} ${LAPACKE_LIB} ${OPENBLAS_LIB} ${HDF5_C_LIBRARIES})
target_compile_definitions(marginal PUBLIC EIGEN_USE_BLAS)

add_executable(marginal_cli ${MARGINAL_APP_SOURCES})
set_target_properties(marginal_cli PROPERTIES OUTPUT_NAME marginal)
target_link_libraries(marginal_cli PRIVATE marginal CLI11::CLI11)

# ---------------------------------------------------------------- tests
if(MARGINAL_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(marginal_tests ${MARGINAL_TEST_SOURCES})
  target_link_libraries(marginal_tests PRIVATE marginal GTest::gtest GTest::gtest_main)
  target_compile_definitions(marginal_tests PRIVATE
    MARGINAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    MARGINAL_REFERENCE_DIR="${CMAKE_SOURCE_DIR}/../shared/reference-data")
  # NOTE: one label only: gtest_discover_tests flattens a list value ("a;b") into separate
  # property names, which once left the sanitizer build with no labelled test at all.
  gtest_discover_tests(marginal_tests PROPERTIES LABELS fast DISCOVERY_TIMEOUT 120)
  # marginal_<area>_tests: one area's GoogleTest sources alone (they are also part of
  # marginal_tests), for quick iteration on that area; not built by default.
  function(marginal_area_test_binary area)
    add_executable(marginal_${area}_tests EXCLUDE_FROM_ALL ${MARGINAL_${area}_TEST_SOURCES})
    target_link_libraries(marginal_${area}_tests PRIVATE marginal GTest::gtest GTest::gtest_main)
    target_compile_definitions(marginal_${area}_tests PRIVATE
      MARGINAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      MARGINAL_REFERENCE_DIR="${CMAKE_SOURCE_DIR}/../shared/reference-data")
  endfunction()
  marginal_area_test_binary(modes)
  marginal_area_test_binary(rheology)
  # Command-line tests (scripts driving build/bin/marginal), one fragment per area. Not in
  # the sanitizer build, which builds only marginal_tests (make test-asan).
  if(NOT MARGINAL_SANITIZE)
    foreach(area core linear modes rheology io)
      include(${CMAKE_SOURCE_DIR}/cmake/${area}-tests.cmake OPTIONAL)
    endforeach()
  endif()
endif()

if(MARGINAL_BENCH)
  find_package(benchmark REQUIRED)
  foreach(area core linear modes rheology)
    include(${CMAKE_SOURCE_DIR}/cmake/${area}-bench.cmake OPTIONAL)
  endforeach()
endif()

# ---------------------------------------------------------------- install / package config
include(GNUInstallDirs)
install(TARGETS marginal EXPORT marginalTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS marginal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/marginal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT marginalTargets NAMESPACE marginal:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/marginal)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/marginalConfig.cmake.in
  ${CMAKE_BINARY_DIR}/marginalConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/marginal)
install(FILES ${CMAKE_BINARY_DIR}/marginalConfig.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/marginal)
