// Bond-bending angle (SPEC 2.2, thesis ch. 4.3): three nodes i, j (vertex), k with arm
// vectors a = X_i - X_j and b = X_k - X_j; theta is the counter-clockwise angle from a
// to b in [0, 2 pi), and U = (kappa/2)(theta - theta0)^2.
//
// Derivatives (2D): with phi(v) = atan2(v_y, v_x), theta = phi(b) - phi(a) (mod 2 pi) and
//   dphi/dv = (-v_y, v_x) / |v|^2 =: t(v),
//   d2phi/dv2 = [ 2 v_x v_y, v_y^2 - v_x^2 ; v_y^2 - v_x^2, -2 v_x v_y ] / |v|^4.
// With respect to the node positions (X_i, X_j, X_k):
//   dtheta/dX_i = -t(a),  dtheta/dX_k = t(b),  dtheta/dX_j = t(a) - t(b),
//   U'' = kappa dtheta dtheta^T + kappa (theta - theta0) d2theta   (the second part is the
//   pre-stress term, dropped "without pre-stress").
#pragma once

#include <cmath>
#include <numbers>

#include "marginal/core/Types.hpp"

namespace marginal {

struct BendingDerivatives {
    double energy = 0.0;
    double theta = 0.0;
    Eigen::Matrix<double, 6, 1> gradient = Eigen::Matrix<double, 6, 1>::Zero();  ///< d/d(X_i, X_j, X_k)
    Eigen::Matrix<double, 6, 6> hessian = Eigen::Matrix<double, 6, 6>::Zero();
};

struct Bending {
    double kappa = 0.0;
    double theta0 = 0.0;

    /// Angle from a to b, counter-clockwise, in [0, 2 pi).
    static double angle(const Vec<2>& a, const Vec<2>& b) {
        double th = std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
        if (th < 0.0) th += 2.0 * std::numbers::pi;
        return th;
    }

    BendingDerivatives evaluate(const Vec<2>& a, const Vec<2>& b, bool prestress = true) const {
        BendingDerivatives out;
        out.theta = angle(a, b);
        // bring the deviation into (-pi, pi] so that theta0 near 0 or 2 pi is handled
        double dev = out.theta - theta0;
        dev -= 2.0 * std::numbers::pi * std::nearbyint(dev / (2.0 * std::numbers::pi));
        out.energy = 0.5 * kappa * dev * dev;
        auto t = [](const Vec<2>& v) -> Vec<2> { return Vec<2>(-v.y(), v.x()) / v.squaredNorm(); };
        auto h = [](const Vec<2>& v) {
            const double r4 = v.squaredNorm() * v.squaredNorm();
            Mat<2> m;
            m << 2 * v.x() * v.y(), v.y() * v.y() - v.x() * v.x(), v.y() * v.y() - v.x() * v.x(),
                -2 * v.x() * v.y();
            return Mat<2>(m / r4);
        };
        Eigen::Matrix<double, 6, 1> dth;
        dth << -t(a), t(a) - t(b), t(b);
        out.gradient = kappa * dev * dth;
        out.hessian = kappa * dth * dth.transpose();
        if (prestress) {
            // d2theta: arm a couples (i, j) with -h(a); arm b couples (k, j) with +h(b)
            Eigen::Matrix<double, 6, 6> d2 = Eigen::Matrix<double, 6, 6>::Zero();
            const Mat<2> ha = h(a), hb = h(b);
            // theta = phi(b) - phi(a); a = X_i - X_j, b = X_k - X_j
            d2.block<2, 2>(0, 0) += -ha;
            d2.block<2, 2>(0, 2) += ha;
            d2.block<2, 2>(2, 0) += ha;
            d2.block<2, 2>(2, 2) += -ha + hb;
            d2.block<2, 2>(2, 4) += -hb;
            d2.block<2, 2>(4, 2) += -hb;
            d2.block<2, 2>(4, 4) += hb;
            out.hessian += kappa * dev * d2;
        }
        return out;
    }
};

}  // namespace marginal
