# Benchmarks of the linear area (issue 3), run by bench/run-elasticity.sh.
# bench_elasticity: CHOLMOD (marginal) vs Eigen SimplicialLDLT on the same K_pp, tiling of
# packings into large test systems, timing of one moduli computation.
add_executable(bench_elasticity bench/elasticity/bench_elasticity.cpp)
target_link_libraries(bench_elasticity PRIVATE marginal CLI11::CLI11 ${CMAKE_DL_LIBS})
