# Benchmark of the rheology area (issue 5), run by bench/run-rheology.sh.
# bench_rheology: fast rational Krylov sweep vs per-frequency complex LU (Eigen SparseLU,
# the thesis's method, and UMFPACK) on the same K and B.
add_executable(bench_rheology bench/rheology/bench_rheology.cpp)
target_link_libraries(bench_rheology PRIVATE marginal CLI11::CLI11)
