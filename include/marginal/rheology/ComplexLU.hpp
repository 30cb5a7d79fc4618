// Complex sparse LU factorization through UMFPACK (umfpack_zi_*), the "direct method"
// of the frequency sweep: A = K + i omega B is complex symmetric (not Hermitian), so a
// general LU with pivoting is used. The symbolic analysis (column ordering, elimination
// tree) depends only on the pattern and is computed once for the whole sweep; each
// frequency costs one numeric factorization (threshold pivoting may still choose
// different rows, which UMFPACK handles within the same symbolic object).
#pragma once

#include <complex>
#include <memory>

#include "marginal/linear/HessianAssembly.hpp"

namespace marginal {

using VecXcd = Eigen::VectorXcd;
using MatXcd = Eigen::MatrixXcd;

class ComplexLU {
public:
    ComplexLU();
    ~ComplexLU();
    ComplexLU(const ComplexLU&) = delete;
    ComplexLU& operator=(const ComplexLU&) = delete;

    /// Symbolic analysis of the pattern of a full (both triangles) square matrix.
    void analyze(const SparseMat& fullPattern);
    /// Numeric factorization of the matrix with the analyzed pattern and values
    /// re + i im (aligned with the pattern's value array). Throws if singular.
    void factorize(const VecX& re, const VecX& im);
    /// Solve A x = b.
    VecXcd solve(const VecXcd& b) const;

    double analyzeSeconds() const { return m_analyzeSeconds; }
    double factorSeconds() const { return m_factorSeconds; }  ///< total over calls
    double solveSeconds() const { return m_solveSeconds; }    ///< total over calls
    double nnzLU() const { return m_nnzLU; }                  ///< last factorization

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
    double m_analyzeSeconds = 0.0, m_factorSeconds = 0.0, m_nnzLU = 0.0;
    mutable double m_solveSeconds = 0.0;
};

}  // namespace marginal
