// UMFPACK complex LU: see rheology/ComplexLU.hpp.
#include "marginal/rheology/ComplexLU.hpp"

#include <chrono>
#include <vector>

#include <umfpack.h>

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

struct ComplexLU::Impl {
    SparseMat pattern;
    void* symbolic = nullptr;
    void* numeric = nullptr;
    VecX re, im;  // values of the current factorization (UMFPACK's solve refines with A)
    double control[UMFPACK_CONTROL];
    double info[UMFPACK_INFO];
    Impl() { umfpack_zi_defaults(control); }
    ~Impl() {
        if (numeric) umfpack_zi_free_numeric(&numeric);
        if (symbolic) umfpack_zi_free_symbolic(&symbolic);
    }
};

ComplexLU::ComplexLU() : m_impl(std::make_unique<Impl>()) {}
ComplexLU::~ComplexLU() = default;

void ComplexLU::analyze(const SparseMat& fullPattern) {
    MARGINAL_CHECK(fullPattern.rows() == fullPattern.cols(), "complex LU: matrix must be square");
    MARGINAL_CHECK(fullPattern.isCompressed(), "complex LU: pattern must be compressed");
    auto& im = *m_impl;
    if (im.numeric) umfpack_zi_free_numeric(&im.numeric);
    if (im.symbolic) umfpack_zi_free_symbolic(&im.symbolic);
    im.pattern = fullPattern;
    const double t0 = now();
    const int n = static_cast<int>(fullPattern.rows());
    const int status = umfpack_zi_symbolic(n, n, im.pattern.outerIndexPtr(), im.pattern.innerIndexPtr(), nullptr,
                                           nullptr, &im.symbolic, im.control, im.info);
    MARGINAL_CHECK(status == UMFPACK_OK, "UMFPACK symbolic analysis failed (status {})", status);
    m_analyzeSeconds = now() - t0;
}

void ComplexLU::factorize(const VecX& re, const VecX& imag) {
    auto& im = *m_impl;
    MARGINAL_CHECK(im.symbolic != nullptr, "complex LU: factorize() before analyze()");
    MARGINAL_CHECK(re.size() == im.pattern.nonZeros() && imag.size() == im.pattern.nonZeros(),
                   "complex LU: {} values for a pattern of {} entries", re.size(), im.pattern.nonZeros());
    if (im.numeric) umfpack_zi_free_numeric(&im.numeric);
    im.re = re;
    im.im = imag;
    const double t0 = now();
    const int status = umfpack_zi_numeric(im.pattern.outerIndexPtr(), im.pattern.innerIndexPtr(), im.re.data(),
                                          im.im.data(), im.symbolic, &im.numeric, im.control, im.info);
    m_factorSeconds += now() - t0;
    MARGINAL_CHECK(status == UMFPACK_OK, "UMFPACK numeric factorization failed (status {}{})", status,
                   status == UMFPACK_WARNING_singular_matrix ? ": singular matrix" : "");
    m_nnzLU = im.info[UMFPACK_LNZ] + im.info[UMFPACK_UNZ];
}

VecXcd ComplexLU::solve(const VecXcd& b) const {
    auto& im = *m_impl;
    MARGINAL_CHECK(im.numeric != nullptr, "complex LU: solve() without a factorization");
    const Index n = im.pattern.rows();
    MARGINAL_CHECK(b.size() == n, "complex LU: right-hand side has {} rows, expected {}", b.size(), n);
    const double t0 = now();
    VecX bx = b.real(), bz = b.imag(), xx(n), xz(n);
    const int status = umfpack_zi_solve(UMFPACK_A, im.pattern.outerIndexPtr(), im.pattern.innerIndexPtr(),
                                        im.re.data(), im.im.data(), xx.data(), xz.data(), bx.data(), bz.data(),
                                        im.numeric, im.control, im.info);
    MARGINAL_CHECK(status == UMFPACK_OK, "UMFPACK solve failed (status {})", status);
    VecXcd x(n);
    x.real() = xx;
    x.imag() = xz;
    m_solveSeconds += now() - t0;
    return x;
}

}  // namespace marginal
