// Periodic simulation cell with a general cell matrix.
//
// The lattice vectors are the columns of h [D, D]; a point r has fractional
// coordinates s = h^-1 r, and the cell is { h s : s in [0, 1)^D }. A rectangular
// Lx x Ly cell is h = diag(Lx, Ly); simple shear by gamma of a square cell is
// h = [[L, gamma L], [0, L]] (Lees-Edwards). Volume V = det h (area in 2D).
//
// Minimum image: s_ij <- s_ij - round(s_ij) in fractional coordinates. This is the true
// minimum image for every separation shorter than half the smallest perpendicular
// width of the cell (whatever the tilt), which is why interaction ranges are checked
// against minWidth() / 2 (see NeighbourList).
#pragma once

#include <cmath>

#include <Eigen/Dense>

#include "marginal/core/Check.hpp"
#include "marginal/core/Types.hpp"

namespace marginal {

template <int D>
class Cell {
public:
    Cell() : Cell(Mat<D>::Identity()) {}
    explicit Cell(const Mat<D>& h) { setMatrix(h); }

    /// Cubic (square) cell of side L.
    static Cell cube(double L) { return Cell(Mat<D>::Identity() * L); }

    const Mat<D>& matrix() const { return m_h; }
    const Mat<D>& inverse() const { return m_hinv; }
    double volume() const { return m_volume; }

    void setMatrix(const Mat<D>& h) {
        MARGINAL_CHECK(std::isfinite(h.sum()), "cell matrix has non-finite entries");
        const double v = h.determinant();
        MARGINAL_CHECK(v > 0.0, "cell matrix must have a positive determinant (got {})", v);
        m_h = h;
        m_hinv = h.inverse();
        m_volume = v;
        m_rectangular = h.isDiagonal(0.0);
    }

    bool isRectangular() const { return m_rectangular; }

    /// Perpendicular width of the cell across lattice direction a: the distance between
    /// the two faces spanned by the other lattice vectors (= 1 / |row a of h^-1|).
    double width(int a) const { return 1.0 / m_hinv.row(a).norm(); }
    double minWidth() const {
        double w = width(0);
        for (int a = 1; a < D; ++a) w = std::min(w, width(a));
        return w;
    }

    /// Minimum-image version of a separation vector r.
    Vec<D> minimumImage(const Vec<D>& r) const {
        if (m_rectangular) {
            Vec<D> out;
            for (int a = 0; a < D; ++a) {
                const double L = m_h(a, a);
                out[a] = r[a] - L * std::nearbyint(r[a] / L);
            }
            return out;
        }
        Vec<D> s = m_hinv * r;
        for (int a = 0; a < D; ++a) s[a] -= std::nearbyint(s[a]);
        return m_h * s;
    }

    /// Fractional coordinates of r wrapped into [0, 1).
    Vec<D> wrappedFractional(const Vec<D>& r) const {
        Vec<D> s = m_hinv * r;
        for (int a = 0; a < D; ++a) {
            s[a] -= std::floor(s[a]);
            if (s[a] >= 1.0) s[a] = 0.0;  // guard against rounding to exactly 1
        }
        return s;
    }

    /// r mapped into the primary cell.
    Vec<D> wrap(const Vec<D>& r) const { return m_h * wrappedFractional(r); }

    /// Affine deformation by the deformation gradient F: h <- F h. Particle positions
    /// are mapped by the caller with the same F (see affineDeform in Packing).
    void deform(const Mat<D>& F) { setMatrix(F * m_h); }

private:
    Mat<D> m_h;
    Mat<D> m_hinv;
    double m_volume = 1.0;
    bool m_rectangular = true;
};

/// Strain helpers (SPEC 1): Voigt strain e -> deformation gradient F = 1 + eps.
/// 2D: e = (e_xx, e_yy, 2 e_xy). 3D: e = (e_xx, e_yy, e_zz, 2 e_yz, 2 e_xz, 2 e_xy).
template <int D>
Mat<D> voigtGenerator(int a);

template <>
inline Mat<2> voigtGenerator<2>(int a) {
    Mat<2> M = Mat<2>::Zero();
    if (a == 0) M(0, 0) = 1.0;
    else if (a == 1) M(1, 1) = 1.0;
    else { M(0, 1) = 0.5; M(1, 0) = 0.5; }
    return M;
}

template <>
inline Mat<3> voigtGenerator<3>(int a) {
    Mat<3> M = Mat<3>::Zero();
    if (a < 3) { M(a, a) = 1.0; return M; }
    const int p[3][2] = {{1, 2}, {0, 2}, {0, 1}};
    M(p[a - 3][0], p[a - 3][1]) = 0.5;
    M(p[a - 3][1], p[a - 3][0]) = 0.5;
    return M;
}

/// Simple-shear generator: F = 1 + gamma * M with M = e_x e_y^T (x displaced along y).
template <int D>
Mat<D> simpleShearGenerator() {
    Mat<D> M = Mat<D>::Zero();
    M(0, 1) = 1.0;
    return M;
}

/// Voigt stress vector (sigma_xx, sigma_yy, sigma_xy) of a symmetric tensor.
template <int D>
Eigen::Matrix<double, kVoigt<D>, 1> toVoigtStress(const Mat<D>& s) {
    Eigen::Matrix<double, kVoigt<D>, 1> v;
    if constexpr (D == 2) {
        v << s(0, 0), s(1, 1), s(0, 1);
    } else {
        v << s(0, 0), s(1, 1), s(2, 2), s(1, 2), s(0, 2), s(0, 1);
    }
    return v;
}

}  // namespace marginal
