// CHOLMOD wrapper: see include/marginal/linear/SparseCholesky.hpp.
#include "marginal/linear/SparseCholesky.hpp"

#include <chrono>
#include <cstring>

#include <cholmod.h>

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A non-owning cholmod_sparse view of an Eigen upper-triangle matrix.
cholmod_sparse viewUpper(const SparseMat& A) {
    cholmod_sparse s;
    std::memset(&s, 0, sizeof(s));
    s.nrow = static_cast<size_t>(A.rows());
    s.ncol = static_cast<size_t>(A.cols());
    s.nzmax = static_cast<size_t>(A.nonZeros());
    s.p = const_cast<int*>(A.outerIndexPtr());
    s.i = const_cast<int*>(A.innerIndexPtr());
    s.x = const_cast<double*>(A.valuePtr());
    s.stype = 1;  // upper triangle stored
    s.itype = CHOLMOD_INT;
    s.xtype = CHOLMOD_REAL;
    s.dtype = CHOLMOD_DOUBLE;
    s.sorted = 1;
    s.packed = 1;
    return s;
}

cholmod_dense viewDense(const MatX& B) {
    cholmod_dense d;
    std::memset(&d, 0, sizeof(d));
    d.nrow = static_cast<size_t>(B.rows());
    d.ncol = static_cast<size_t>(B.cols());
    d.nzmax = d.nrow * d.ncol;
    d.d = d.nrow;
    d.x = const_cast<double*>(B.data());
    d.xtype = CHOLMOD_REAL;
    d.dtype = CHOLMOD_DOUBLE;
    return d;
}
}  // namespace

struct SparseCholesky::Impl {
    cholmod_common c;
    cholmod_factor* L = nullptr;
    Impl() {
        cholmod_start(&c);
        c.print = 0;
        c.error_handler = nullptr;
        c.supernodal = CHOLMOD_SUPERNODAL;
        c.final_ll = 1;
    }
    ~Impl() {
        if (L) cholmod_free_factor(&L, &c);
        cholmod_finish(&c);
    }
};

SparseCholesky::SparseCholesky() : m_impl(std::make_unique<Impl>()) {}
SparseCholesky::~SparseCholesky() = default;

void SparseCholesky::analyze(const SparseMat& upper, Ordering ordering) {
    MARGINAL_CHECK(upper.rows() == upper.cols(), "Cholesky: matrix must be square");
    auto& c = m_impl->c;
    if (m_impl->L) cholmod_free_factor(&m_impl->L, &c);
    m_n = upper.rows();
    const double t0 = now();
    switch (ordering) {
        case Ordering::Best:
            c.nmethods = 2;
            c.method[0].ordering = CHOLMOD_AMD;
            c.method[1].ordering = CHOLMOD_METIS;
            break;
        case Ordering::Amd:
            c.nmethods = 1;
            c.method[0].ordering = CHOLMOD_AMD;
            break;
        case Ordering::Metis:
            c.nmethods = 1;
            c.method[0].ordering = CHOLMOD_METIS;
            break;
    }
    c.postorder = 1;
    cholmod_sparse A = viewUpper(upper);
    m_impl->L = cholmod_analyze(&A, &c);
    MARGINAL_CHECK(m_impl->L != nullptr && c.status >= CHOLMOD_OK,
                   "CHOLMOD analysis failed (status {}): out of memory?", c.status);
    m_stats = {};
    for (int k = 0; k < c.nmethods; ++k) {
        if (c.method[k].ordering == CHOLMOD_AMD) m_stats.flopsAmd = c.method[k].fl;
        if (c.method[k].ordering == CHOLMOD_METIS) m_stats.flopsMetis = c.method[k].fl;
    }
    m_stats.ordering = c.method[c.selected].ordering == CHOLMOD_METIS ? "metis" : "amd";
    m_stats.flops = c.fl;
    m_stats.nnzL = c.lnz;
    m_stats.analyzeSeconds = now() - t0;
}

bool SparseCholesky::factorize(const SparseMat& upper, double shift) {
    MARGINAL_CHECK(m_impl->L != nullptr, "Cholesky: factorize() before analyze()");
    auto& c = m_impl->c;
    cholmod_sparse A = viewUpper(upper);
    const double t0 = now();
    double beta[2] = {shift, 0.0};
    cholmod_factorize_p(&A, beta, nullptr, 0, m_impl->L, &c);
    m_stats.factorSeconds = now() - t0;
    m_ok = (c.status == CHOLMOD_OK) && m_impl->L->minor == m_impl->L->n;
    m_rcond = m_ok ? cholmod_rcond(m_impl->L, &c) : 0.0;
    return m_ok;
}

MatX SparseCholesky::solve(const MatX& B) const {
    MARGINAL_CHECK(m_ok, "Cholesky: solve() without a successful factorization");
    MARGINAL_CHECK(B.rows() == m_n, "Cholesky: right-hand side has {} rows, expected {}", B.rows(), m_n);
    auto& c = m_impl->c;
    cholmod_dense b = viewDense(B);
    cholmod_dense* x = cholmod_solve(CHOLMOD_A, m_impl->L, &b, &c);
    MARGINAL_CHECK(x != nullptr, "CHOLMOD solve failed (status {})", c.status);
    MatX X = Eigen::Map<const MatX>(static_cast<double*>(x->x), B.rows(), B.cols());
    cholmod_free_dense(&x, &c);
    return X;
}

VecX SparseCholesky::solve(const VecX& b) const {
    MatX B = b;
    return solve(B).col(0);
}

}  // namespace marginal
