// Cholesky factors sharing one fill-reducing ordering: see rheology/CholeskyFamily.hpp.
#include "marginal/rheology/CholeskyFamily.hpp"

#include <chrono>
#include <vector>

#include "marginal/linear/SparseCholesky.hpp"

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

struct CholeskyFamily::Impl {
    std::vector<int> permutation;  // the best of AMD / METIS, chosen once
    std::vector<std::unique_ptr<SparseCholesky>> factors;
};

CholeskyFamily::CholeskyFamily() : m_impl(std::make_unique<Impl>()) {}
CholeskyFamily::~CholeskyFamily() = default;

Index CholeskyFamily::size() const { return static_cast<Index>(m_impl->factors.size()); }

void CholeskyFamily::analyze(const SparseMat& upper) {
    MARGINAL_CHECK(upper.rows() == upper.cols(), "Cholesky family: matrix must be square");
    const double t0 = now();
    SparseCholesky first;
    first.analyze(upper, SparseCholesky::Ordering::Best);
    m_impl->permutation = first.permutation();
    m_n = upper.rows();
    m_nnzL = first.stats().nnzL;
    m_flops = first.stats().flops;
    m_ordering = first.stats().ordering;
    m_analyzeSeconds = now() - t0;
}

bool CholeskyFamily::factor(const SparseMat& upper) {
    MARGINAL_CHECK(!m_impl->permutation.empty(), "Cholesky family: factor() before analyze()");
    MARGINAL_CHECK(upper.rows() == m_n, "Cholesky family: matrix has {} rows, analyzed {}", upper.rows(), m_n);
    const double t0 = now();
    auto f = std::make_unique<SparseCholesky>();
    f->analyze(upper, m_impl->permutation);  // symbolic only: the ordering is given
    const bool ok = f->factorize(upper);
    m_factorSeconds += now() - t0;
    if (!ok) return false;
    m_impl->factors.push_back(std::move(f));
    return true;
}

MatX CholeskyFamily::solve(Index k, const MatX& B) const {
    MARGINAL_CHECK(k >= 0 && k < size(), "Cholesky family: no factor {}", k);
    const double t0 = now();
    MatX X = m_impl->factors[static_cast<size_t>(k)]->solve(B);
    m_solveSeconds += now() - t0;
    return X;
}

}  // namespace marginal
