// Dense symmetric eigen-decomposition through LAPACK (LAPACKE over OpenBLAS).
//
// Two drivers: dsyevd (divide and conquer, the fastest for all eigenvectors and the one
// numpy.linalg.eigh calls) and dsyevr (MRRR, less workspace). The workspace is queried
// and allocated here, so the memory a decomposition needs is known exactly and reported:
// a matrix of n = 2000 DOFs takes 32 MB for the matrix/eigenvectors plus dsyevd's
// 2 n^2 + 6 n + 1 doubles of workspace.
#pragma once

#include <string>

#include "marginal/core/Types.hpp"

namespace marginal {

enum class DenseDriver { Syevd, Syevr };

struct DenseEigenStats {
    std::string driver;         ///< "dsyevd" or "dsyevr"
    double seconds = 0.0;
    double matrixBytes = 0.0;   ///< the matrix (overwritten by the eigenvectors)
    double workspaceBytes = 0.0;///< LAPACK workspace (+ the separate Z of dsyevr)
};

/// Eigenvalues (ascending) of the symmetric matrix A [n, n] (both triangles set);
/// A is overwritten by the orthonormal eigenvectors (column k for eigenvalue k).
/// Throws marginal::Error if LAPACK reports a failure.
VecX symmetricEigen(MatX& A, DenseDriver driver = DenseDriver::Syevd, DenseEigenStats* stats = nullptr);

/// Bytes a decomposition of an n x n matrix with `driver` needs (matrix + workspace).
double denseEigenBytes(Index n, DenseDriver driver = DenseDriver::Syevd);

/// Peak resident memory of this process so far [bytes] (getrusage).
double peakResidentBytes();

}  // namespace marginal
