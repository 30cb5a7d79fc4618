# Benchmarks of the modes area (issue 4), run by bench/run-modes.sh.
# bench_modes_dense: writes the dense K of a system as .npy (for numpy.linalg.eigh on the
# same matrix) and times marginal's LAPACK route (dsyevd, dsyevr).
add_executable(bench_modes_dense bench/modes/bench_modes_dense.cpp)
target_link_libraries(bench_modes_dense PRIVATE marginal CLI11::CLI11)
