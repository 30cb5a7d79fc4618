// CHOLMOD wrapper: see include/marginal/linear/SparseCholesky.hpp.
#include "marginal/linear/SparseCholesky.hpp"

#include "marginal/core/HugePages.hpp"

#include <chrono>
#include <cmath>
#include <algorithm>
#include <cstring>
#include <initializer_list>
#include <limits>

#include <cholmod.h>
#include <omp.h>

#include "marginal/linear/GeometricDissection.hpp"

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CHOLMOD's OpenMP regions run serially (SparseCholesky.hpp, CholmodThreads): every OpenMP
// region started inside the guard is inactive (max-active-levels 0); the setting is restored
// on exit. Inside a parallel region (where nested regions are inactive anyway) it does nothing.
class SerialOpenMp {
public:
    explicit SerialOpenMp(bool on)
        : m_active(on && !omp_in_parallel()), m_levels(m_active ? omp_get_max_active_levels() : 0) {
        if (m_active) omp_set_max_active_levels(0);
    }
    ~SerialOpenMp() {
        if (m_active) omp_set_max_active_levels(m_levels);
    }
    SerialOpenMp(const SerialOpenMp&) = delete;
    SerialOpenMp& operator=(const SerialOpenMp&) = delete;

private:
    bool m_active;
    int m_levels;
};

// A non-owning cholmod_sparse view of an Eigen upper-triangle matrix.
// A non-owning cholmod_sparse view of a square upper-triangle CSC matrix (x null: a pattern).
cholmod_sparse viewCsc(std::size_t n, const int* p, const int* i, const double* x) {
    cholmod_sparse s;
    std::memset(&s, 0, sizeof(s));
    s.nrow = s.ncol = n;
    s.nzmax = static_cast<size_t>(p[n]);
    s.p = const_cast<int*>(p);
    s.i = const_cast<int*>(i);
    s.x = const_cast<double*>(x);
    s.stype = 1;  // upper triangle stored
    s.itype = CHOLMOD_INT;
    s.xtype = x ? CHOLMOD_REAL : CHOLMOD_PATTERN;
    s.dtype = CHOLMOD_DOUBLE;
    s.sorted = 1;
    s.packed = 1;
    return s;
}

cholmod_sparse viewUpper(const SparseMat& A) {
    MARGINAL_CHECK(A.rows() == A.cols() && A.isCompressed(), "Cholesky: expected a square compressed matrix");
    return viewCsc(static_cast<std::size_t>(A.rows()), A.outerIndexPtr(), A.innerIndexPtr(), A.valuePtr());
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

constexpr int kGeometric = 1000;  // our own: geometric nested dissection + CAMD (not a CHOLMOD method)

// Ordering::Best on the node graph tries a nested dissection only when AMD's factor needs
// more flops than this: measured on this project's 2-core machine (docs/bench-elasticity.md),
// at N = 65536 (AMD 2.8e9 flops) AMD alone was fastest in total (ordering + factorization:
// 0.48-0.63 s, geometric 0.63-0.78 s, METIS 0.72-0.83 s); at N = 262144 (AMD 2.8e10) the
// geometric dissection won (2.97 s against AMD 3.25 s and METIS 3.82 s).
constexpr double kNestedDissectionFlops = 1e10;

const char* orderingName(int ordering) {
    switch (ordering) {
        case kGeometric: return "geometric";
        case CHOLMOD_METIS: return "metis";
        case CHOLMOD_AMD: return "amd";
        case CHOLMOD_GIVEN: return "given";
        default: return "other";
    }
}
}  // namespace

void blockPattern(const SparseMat& upper, int blockSize, std::vector<int>& gp, std::vector<int>& gi) {
    MARGINAL_CHECK(upper.rows() % blockSize == 0, "Cholesky: {} rows are not whole blocks of {}", upper.rows(),
                   blockSize);
    const Index nb = upper.rows() / blockSize;
    gp.assign(nb + 1, 0);
    gi.clear();
    gi.reserve(static_cast<std::size_t>(upper.nonZeros() / (blockSize * blockSize) + 2 * nb));
    std::vector<Index> mark(nb, -1);
    const int* outer = upper.outerIndexPtr();
    const int* inner = upper.innerIndexPtr();
    for (Index cb = 0; cb < nb; ++cb) {
        gp[cb] = static_cast<int>(gi.size());
        for (int b = 0; b < blockSize; ++b)
            for (int q = outer[cb * blockSize + b]; q < outer[cb * blockSize + b + 1]; ++q) {
                const Index rb = inner[q] / blockSize;
                if (mark[rb] != cb) {
                    mark[rb] = cb;
                    gi.push_back(static_cast<int>(rb));
                }
            }
        std::sort(gi.begin() + gp[cb], gi.end());
    }
    gp[nb] = static_cast<int>(gi.size());
}

namespace {
// A non-owning cholmod_sparse view of a pattern from blockPattern (upper triangle).
cholmod_sparse viewPattern(const std::vector<int>& gp, const std::vector<int>& gi) {
    return viewCsc(gp.size() - 1, gp.data(), gi.data(), nullptr);
}
}  // namespace

std::vector<int> constrainedNodeOrder(const std::vector<int>& gp, const std::vector<int>& gi,
                                      const std::vector<int>& constraint) {
    const std::size_t nn = gp.size() - 1;
    MARGINAL_CHECK(constraint.size() == nn, "Cholesky: {} constraints for {} nodes", constraint.size(), nn);
    cholmod_common c;
    cholmod_start(&c);
    c.print = 0;
    c.error_handler = nullptr;
    cholmod_sparse G = viewPattern(gp, gi);
    std::vector<int> order(nn), cm(constraint);
    bool ok = cholmod_camd(&G, nullptr, 0, cm.data(), order.data(), &c) && c.status >= CHOLMOD_OK;
    if (ok) {
        c.nmethods = 1;
        c.method[0].ordering = CHOLMOD_GIVEN;
        c.postorder = 1;
        c.supernodal = CHOLMOD_SIMPLICIAL;
        cholmod_factor* L = cholmod_analyze_p(&G, order.data(), nullptr, 0, &c);
        ok = L != nullptr && c.status >= CHOLMOD_OK;
        if (ok) std::copy(static_cast<const int*>(L->Perm), static_cast<const int*>(L->Perm) + nn, order.begin());
        if (L) cholmod_free_factor(&L, &c);
    }
    cholmod_finish(&c);
    MARGINAL_CHECK(ok, "CHOLMOD's CAMD ordering failed (status {}): out of memory?", c.status);
    const int last = nn > 0 ? *std::max_element(constraint.begin(), constraint.end()) : 0;
    std::stable_partition(order.begin(), order.end(), [&](int u) { return constraint[u] != last; });
    return order;
}

struct SparseCholesky::Impl {
    cholmod_common c;
    cholmod_factor* L = nullptr;
    explicit Impl(Kind kind) {
        useHugePagesInSuiteSparse();
        cholmod_start(&c);
        c.print = 0;
        c.error_handler = nullptr;
        if (kind == Kind::Cholesky) {
            c.supernodal = CHOLMOD_SUPERNODAL;
            c.final_ll = 1;
        } else {
            c.supernodal = CHOLMOD_SIMPLICIAL;
            c.final_ll = 0;
        }
    }
    ~Impl() {
        if (L) cholmod_free_factor(&L, &c);
        cholmod_finish(&c);
    }
};

SparseCholesky::SparseCholesky(Kind kind) : m_impl(std::make_unique<Impl>(kind)), m_kind(kind) {}
SparseCholesky::~SparseCholesky() = default;

void SparseCholesky::analyze(const SparseMat& upper, Ordering ordering) {
    MARGINAL_CHECK(upper.rows() == upper.cols(), "Cholesky: matrix must be square");
    auto& c = m_impl->c;
    if (m_impl->L) cholmod_free_factor(&m_impl->L, &c);
    m_ok = false;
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
        case Ordering::Geometric:
            throw Error("Cholesky: the geometric ordering needs node coordinates (analyze with NodeCoordinates)");
    }
    c.postorder = 1;
    cholmod_sparse A = viewUpper(upper);
    m_impl->L = cholmod_analyze(&A, &c);
    finishAnalysis(t0);
}

void SparseCholesky::analyze(const SparseMat& upper, Ordering ordering, int blockSize) {
    analyze(upper, ordering, blockSize, nullptr);
}

void SparseCholesky::analyze(const SparseMat& upper, Ordering ordering, int blockSize, const NodeCoordinates* coords) {
    MARGINAL_CHECK(ordering != Ordering::Geometric || coords != nullptr,
                   "Cholesky: the geometric ordering needs node coordinates");
    if (blockSize <= 1 && ordering != Ordering::Geometric) {
        analyze(upper, ordering);
        return;
    }
    blockSize = std::max(1, blockSize);
    MARGINAL_CHECK(upper.rows() == upper.cols(), "Cholesky: matrix must be square");
    MARGINAL_CHECK(upper.rows() % blockSize == 0, "Cholesky: {} rows are not whole blocks of {}", upper.rows(),
                   blockSize);
    auto& c = m_impl->c;
    if (m_impl->L) cholmod_free_factor(&m_impl->L, &c);
    m_ok = false;
    m_n = upper.rows();
    const double t0 = now();
    // the block (node) graph: upper-triangle pattern, one entry per coupled pair of blocks
    const Index nb = m_n / blockSize;
    std::vector<int> gp, gi;
    blockPattern(upper, blockSize, gp, gi);
    cholmod_sparse G = viewPattern(gp, gi);
    if (coords)
        MARGINAL_CHECK(coords->fractional.cols() == nb, "Cholesky: {} node coordinates for {} nodes",
                       coords->fractional.cols(), nb);
    // Best: AMD first; a nested dissection (geometric with coordinates, else METIS) only if
    // AMD's factorization is expensive enough for it to pay (kNestedDissectionFlops)
    std::vector<int> methods;
    if (ordering == Ordering::Best || ordering == Ordering::Amd) methods.push_back(CHOLMOD_AMD);
    if (ordering == Ordering::Metis) methods.push_back(CHOLMOD_METIS);
    if (ordering == Ordering::Geometric) methods.push_back(kGeometric);
    const int nestedDissection = coords ? kGeometric : CHOLMOD_METIS;
    // Each ordering is judged on the node graph: a simplicial symbolic analysis there gives
    // the node column counts c_k of L, and with dense b x b diagonal blocks the DOF-level L
    // is their block expansion, whose b columns of node k hold b c_k - t entries
    // (t = 0 .. b-1): nnz(L) = sum_k (b^2 c_k - b (b - 1) / 2) and the flops sum the squares,
    // exactly what CHOLMOD counts on the DOF matrix. Only the chosen ordering gets the
    // (supernodal) DOF-level analysis.
    CholeskyStats st;
    std::vector<int> bestPerm;
    double bestFlops = 0.0;
    int bestMethod = CHOLMOD_AMD;
    const int savedSupernodal = c.supernodal;
    for (std::size_t m = 0; m < methods.size(); ++m) {
        const int method = methods[m];
        std::vector<int> pb(nb);
        int ok = 0;
        if (method == CHOLMOD_AMD) {
            ok = cholmod_amd(&G, nullptr, 0, pb.data(), &c);
        } else if (method == CHOLMOD_METIS) {
            ok = cholmod_metis(&G, nullptr, 0, 0, pb.data(), &c);
        } else {
            // the dissection's sets, each ordered by constrained minimum degree (CAMD)
            std::vector<int> as, adj;
            patternAdjacency(gp, gi, {}, as, adj);
            std::vector<int> sets = geometricDissection(as, adj, coords->fractional, coords->widths);
            ok = cholmod_camd(&G, nullptr, 0, sets.data(), pb.data(), &c);
        }
        MARGINAL_CHECK(ok && c.status >= CHOLMOD_OK, "CHOLMOD {} ordering failed (status {})", orderingName(method),
                       c.status);
        c.nmethods = 1;
        c.method[0].ordering = CHOLMOD_GIVEN;
        c.postorder = 0;
        c.supernodal = CHOLMOD_SIMPLICIAL;
        cholmod_factor* Ln = cholmod_analyze_p(&G, pb.data(), nullptr, 0, &c);
        c.supernodal = savedSupernodal;
        MARGINAL_CHECK(Ln != nullptr && c.status >= CHOLMOD_OK, "CHOLMOD analysis failed (status {}): out of memory?",
                       c.status);
        const int* cc = static_cast<const int*>(Ln->ColCount);
        double lnz = 0.0, fl = 0.0;
        for (Index k = 0; k < nb; ++k)
            for (int t = 0; t < blockSize; ++t) {
                const double col = static_cast<double>(blockSize) * cc[k] - t;
                lnz += col;
                fl += col * col;
            }
        cholmod_free_factor(&Ln, &c);
        (method == CHOLMOD_AMD ? st.flopsAmd : method == CHOLMOD_METIS ? st.flopsMetis : st.flopsGeometric) = fl;
        (method == CHOLMOD_AMD ? st.lnzAmd : method == CHOLMOD_METIS ? st.lnzMetis : st.lnzGeometric) = lnz;
        if (ordering == Ordering::Best && method == CHOLMOD_AMD && fl > kNestedDissectionFlops)
            methods.push_back(nestedDissection);
        // kept: the fewer flops (the factorization's time; nnz(L) differ less)
        if (bestPerm.empty() || fl < bestFlops) {
            bestFlops = fl;
            bestMethod = method;
            bestPerm.resize(m_n);
            for (Index k = 0; k < nb; ++k)
                for (int a = 0; a < blockSize; ++a) bestPerm[k * blockSize + a] = pb[k] * blockSize + a;
        }
    }
    analyze(upper, bestPerm);  // the DOF-level analysis (fills flops, nnzL and method)
    m_stats.flopsAmd = st.flopsAmd;
    m_stats.flopsMetis = st.flopsMetis;
    m_stats.lnzAmd = st.lnzAmd;
    m_stats.lnzMetis = st.lnzMetis;
    m_stats.flopsGeometric = st.flopsGeometric;
    m_stats.lnzGeometric = st.lnzGeometric;
    m_stats.ordering = orderingName(bestMethod);
    m_stats.blockSize = blockSize;
    m_stats.analyzeSeconds = now() - t0;
}

void SparseCholesky::analyze(const SparseMat& upper, const std::vector<int>& permutation, bool postorder) {
    MARGINAL_CHECK(upper.rows() == upper.cols(), "Cholesky: matrix must be square");
    MARGINAL_CHECK(static_cast<Index>(permutation.size()) == upper.rows(),
                   "Cholesky: permutation has {} entries, expected {}", permutation.size(), upper.rows());
    auto& c = m_impl->c;
    if (m_impl->L) cholmod_free_factor(&m_impl->L, &c);
    m_ok = false;
    m_n = upper.rows();
    const double t0 = now();
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_GIVEN;
    c.postorder = postorder ? 1 : 0;
    cholmod_sparse A = viewUpper(upper);
    std::vector<int> perm = permutation;
    m_impl->L = cholmod_analyze_p(&A, perm.data(), nullptr, 0, &c);
    finishAnalysis(t0);
}

void SparseCholesky::finishAnalysis(double t0) {
    auto& c = m_impl->c;
    MARGINAL_CHECK(m_impl->L != nullptr && c.status >= CHOLMOD_OK,
                   "CHOLMOD analysis failed (status {}): out of memory?", c.status);
    m_stats = {};
    for (int k = 0; k < c.nmethods; ++k) {
        if (c.method[k].ordering == CHOLMOD_AMD) {
            m_stats.flopsAmd = c.method[k].fl;
            m_stats.lnzAmd = c.method[k].lnz;
        }
        if (c.method[k].ordering == CHOLMOD_METIS) {
            m_stats.flopsMetis = c.method[k].fl;
            m_stats.lnzMetis = c.method[k].lnz;
        }
    }
    m_stats.ordering = orderingName(c.method[c.selected].ordering);
    m_stats.method = m_kind == Kind::Cholesky ? "supernodal LL^T" : "simplicial LDL^T";
    m_stats.flops = c.fl;
    m_stats.nnzL = c.lnz;
    m_stats.analyzeSeconds = now() - t0;
}

bool SparseCholesky::cholmodRegionsSerial(CholmodThreads t) {
#ifdef CHOLMOD_OMP_NUM_THREADS
    constexpr int kCholmodThreads = CHOLMOD_OMP_NUM_THREADS;
#else
    constexpr int kCholmodThreads = 4;
#endif
    return t == CholmodThreads::Serial || (t == CholmodThreads::Auto && omp_get_max_threads() < kCholmodThreads);
}

bool SparseCholesky::factorize(const SparseMat& upper, double shift) {
    MARGINAL_CHECK(m_impl->L != nullptr, "Cholesky: factorize() before analyze()");
    MARGINAL_CHECK(upper.rows() == m_n, "Cholesky: matrix has {} rows, the analysis {}", upper.rows(), m_n);
    auto& c = m_impl->c;
    cholmod_sparse A = viewUpper(upper);
    const double t0 = now();
    double beta[2] = {shift, 0.0};
    {
        const SerialOpenMp guard(cholmodRegionsSerial(m_cholmodThreads));
        cholmod_factorize_p(&A, beta, nullptr, 0, m_impl->L, &c);
    }
    m_stats.factorSeconds = now() - t0;
    // LL^T: any non-positive pivot stops the factorization (minor < n). LDL^T: negative
    // pivots are fine, a zero (or NaN) pivot is not.
    m_ok = c.status >= CHOLMOD_OK && c.status != CHOLMOD_NOT_POSDEF && m_impl->L->minor == m_impl->L->n;
    m_rcond = m_ok ? cholmod_rcond(m_impl->L, &c) : 0.0;
    if (m_ok && !(m_rcond > 0.0)) m_ok = false;  // a zero or NaN pivot slipped through
    return m_ok;
}

std::vector<int> SparseCholesky::permutation() const {
    MARGINAL_CHECK(m_impl->L != nullptr, "Cholesky: permutation() before analyze()");
    const int* p = static_cast<const int*>(m_impl->L->Perm);
    return std::vector<int>(p, p + m_n);
}

Inertia SparseCholesky::inertia(double zeroTol) const {
    MARGINAL_CHECK(m_ok, "Cholesky: inertia() without a successful factorization");
    Inertia in;
    const cholmod_factor* L = m_impl->L;
    if (L->is_ll) {
        in.positive = m_n;
        return in;
    }
    // simplicial LDL^T: D(j, j) is the first entry of column j
    const int* Lp = static_cast<const int*>(L->p);
    const double* Lx = static_cast<const double*>(L->x);
    double dmax = 0.0;
    for (Index j = 0; j < m_n; ++j) dmax = std::max(dmax, std::abs(Lx[Lp[j]]));
    for (Index j = 0; j < m_n; ++j) {
        const double d = Lx[Lp[j]];
        if (std::abs(d) <= zeroTol * dmax) ++in.zero;
        else if (d > 0.0) ++in.positive;
        else ++in.negative;
    }
    return in;
}

namespace {
// B through CHOLMOD's solve `systems` in turn (CHOLMOD_A: A^-1 B; CHOLMOD_P then CHOLMOD_L:
// L^-1 P B), as a dense [n, k] matrix.
MatX applySystems(cholmod_factor* L, cholmod_common& c, const MatX& B, std::initializer_list<int> systems) {
    if (B.cols() == 0) return MatX(B.rows(), 0);
    cholmod_dense b = viewDense(B);
    cholmod_dense* x = nullptr;
    for (int sys : systems) {
        cholmod_dense* y = cholmod_solve(sys, L, x ? x : &b, &c);
        if (x) cholmod_free_dense(&x, &c);
        MARGINAL_CHECK(y != nullptr, "CHOLMOD solve (system {}) failed (status {})", sys, c.status);
        x = y;
    }
    MatX X = Eigen::Map<const MatX>(static_cast<double*>(x->x), B.rows(), B.cols());
    cholmod_free_dense(&x, &c);
    return X;
}
}  // namespace

MatX SparseCholesky::solve(const MatX& B) const {
    MARGINAL_CHECK(m_ok, "Cholesky: solve() without a successful factorization");
    MARGINAL_CHECK(B.rows() == m_n, "Cholesky: right-hand side has {} rows, expected {}", B.rows(), m_n);
    return applySystems(m_impl->L, m_impl->c, B, {CHOLMOD_A});
}

MatX SparseCholesky::solveForward(const MatX& B) const {
    MARGINAL_CHECK(m_ok, "Cholesky: solveForward() without a successful factorization");
    MARGINAL_CHECK(m_impl->L->is_ll, "Cholesky: solveForward() needs an LL^T factor (this one is LDL^T)");
    MARGINAL_CHECK(B.rows() == m_n, "Cholesky: right-hand side has {} rows, expected {}", B.rows(), m_n);
    return applySystems(m_impl->L, m_impl->c, B, {CHOLMOD_P, CHOLMOD_L});
}

MatX SparseCholesky::trailingFactor(Index m) const {
    MARGINAL_CHECK(m_ok, "Cholesky: trailingFactor() without a successful factorization");
    const cholmod_factor* L = m_impl->L;
    MARGINAL_CHECK(L->is_super && L->is_ll, "Cholesky: trailingFactor() needs a supernodal LL^T factor");
    MARGINAL_CHECK(m >= 0 && m <= m_n, "Cholesky: trailing block of {} columns of {}", m, m_n);
    const Index k0 = m_n - m;
    MatX T = MatX::Zero(m, m);
    const int* super = static_cast<const int*>(L->super);
    const int* pi = static_cast<const int*>(L->pi);
    const int* px = static_cast<const int*>(L->px);
    const int* ls = static_cast<const int*>(L->s);
    const double* lx = static_cast<const double*>(L->x);
    // supernode s: columns super[s] .. super[s + 1] - 1, its rows ls[pi[s] ..], values
    // column-major with nsrow rows; the diagonal block first
    for (Index s = static_cast<Index>(L->nsuper) - 1; s >= 0 && super[s + 1] > k0; --s) {
        const Index k1 = super[s], nsrow = pi[s + 1] - pi[s];
        for (Index k = std::max(k1, k0); k < super[s + 1]; ++k) {
            const double* col = lx + px[s] + (k - k1) * nsrow;
            for (Index t = k - k1; t < nsrow; ++t) T(ls[pi[s] + t] - k0, k - k0) = col[t];
        }
    }
    return T;
}

std::pair<double, double> SparseCholesky::diagonalRange(Index k0, Index k1) const {
    MARGINAL_CHECK(m_ok, "Cholesky: diagonalRange() without a successful factorization");
    const cholmod_factor* L = m_impl->L;
    MARGINAL_CHECK(L->is_super && L->is_ll, "Cholesky: diagonalRange() needs a supernodal LL^T factor");
    double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
    const int* super = static_cast<const int*>(L->super);
    const int* pi = static_cast<const int*>(L->pi);
    const int* px = static_cast<const int*>(L->px);
    const double* lx = static_cast<const double*>(L->x);
    for (Index s = 0; s < static_cast<Index>(L->nsuper) && super[s] < k1; ++s) {
        const Index nsrow = pi[s + 1] - pi[s];
        for (Index k = std::max<Index>(super[s], k0); k < std::min<Index>(super[s + 1], k1); ++k) {
            const double d = std::abs(lx[px[s] + (k - super[s]) * nsrow + (k - super[s])]);
            lo = std::min(lo, d);
            hi = std::max(hi, d);
        }
    }
    return {lo, hi};
}

VecX SparseCholesky::solve(const VecX& b) const {
    MatX B = b;
    return solve(B).col(0);
}

}  // namespace marginal
