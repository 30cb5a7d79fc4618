// LAPACK symmetric eigensolvers: see include/marginal/modes/DenseEigen.hpp.
#include "marginal/modes/DenseEigen.hpp"

#include <sys/resource.h>

#include <chrono>
#include <vector>

#include <lapacke.h>

#include "marginal/core/Check.hpp"

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Workspace {
    lapack_int lwork = 0, liwork = 0;
};

Workspace query(DenseDriver driver, lapack_int n, double* a, double* w, double* z, lapack_int* isuppz) {
    double wq = 0.0;
    lapack_int iq = 0, m = 0;
    lapack_int info = 0;
    if (driver == DenseDriver::Syevd)
        info = LAPACKE_dsyevd_work(LAPACK_COL_MAJOR, 'V', 'U', n, a, n, w, &wq, -1, &iq, -1);
    else
        info = LAPACKE_dsyevr_work(LAPACK_COL_MAJOR, 'V', 'A', 'U', n, a, n, 0.0, 0.0, 0, 0, 0.0, &m, w, z,
                                   n, isuppz, &wq, -1, &iq, -1);
    MARGINAL_CHECK(info == 0, "LAPACK workspace query failed (info = {})", info);
    return {static_cast<lapack_int>(wq), iq};
}
}  // namespace

double denseEigenBytes(Index n, DenseDriver driver) {
    const double nn = static_cast<double>(n) * static_cast<double>(n);
    // documented minimal workspaces (LAPACK dsyevd / dsyevr, JOBZ = 'V')
    if (driver == DenseDriver::Syevd) return 8.0 * (nn + 1 + 6.0 * n + 2.0 * nn + n) + 4.0 * (3 + 5.0 * n);
    return 8.0 * (2.0 * nn + 26.0 * n + n) + 4.0 * (10.0 * n + 2.0 * n);
}

VecX symmetricEigen(MatX& A, DenseDriver driver, DenseEigenStats* stats) {
    MARGINAL_CHECK(A.rows() == A.cols(), "symmetricEigen: matrix must be square ({} x {})", A.rows(), A.cols());
    const lapack_int n = static_cast<lapack_int>(A.rows());
    VecX w(n);
    if (n == 0) return w;
    const double t0 = now();
    MatX Z;
    std::vector<lapack_int> isuppz;
    if (driver == DenseDriver::Syevr) {
        Z.resize(n, n);
        isuppz.resize(2 * static_cast<size_t>(n));
    }
    const Workspace ws = query(driver, n, A.data(), w.data(), Z.data(), isuppz.data());
    std::vector<double> work(static_cast<size_t>(ws.lwork));
    std::vector<lapack_int> iwork(static_cast<size_t>(ws.liwork));
    lapack_int info = 0;
    if (driver == DenseDriver::Syevd) {
        info = LAPACKE_dsyevd_work(LAPACK_COL_MAJOR, 'V', 'U', n, A.data(), n, w.data(), work.data(), ws.lwork,
                                   iwork.data(), ws.liwork);
    } else {
        lapack_int m = 0;
        info = LAPACKE_dsyevr_work(LAPACK_COL_MAJOR, 'V', 'A', 'U', n, A.data(), n, 0.0, 0.0, 0, 0, 0.0, &m,
                                   w.data(), Z.data(), n, isuppz.data(), work.data(), ws.lwork, iwork.data(),
                                   ws.liwork);
        MARGINAL_CHECK(info != 0 || m == n, "dsyevr returned {} of {} eigenpairs", m, n);
    }
    MARGINAL_CHECK(info == 0, "LAPACK {} failed (info = {}): the eigen-decomposition did not converge",
                   driver == DenseDriver::Syevd ? "dsyevd" : "dsyevr", info);
    if (driver == DenseDriver::Syevr) A.swap(Z);
    if (stats) {
        stats->driver = driver == DenseDriver::Syevd ? "dsyevd" : "dsyevr";
        stats->seconds = now() - t0;
        stats->matrixBytes = 8.0 * static_cast<double>(n) * n;
        stats->workspaceBytes = 8.0 * (work.size() + Z.size() + w.size()) +
                                sizeof(lapack_int) * static_cast<double>(iwork.size() + isuppz.size());
    }
    return w;
}

double peakResidentBytes() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return 1024.0 * static_cast<double>(u.ru_maxrss);  // ru_maxrss is in kB on Linux
}

}  // namespace marginal
