// The strain degrees of freedom of the extended Hessian (SPEC 1, 4).
//
// Each strain coordinate e_a acts on the cell and on every relative vector through the
// deformation gradient F = 1 + sum_a e_a M_a (linear in e). The standard set is the
// Voigt strains (2D: e_xx, e_yy, 2 e_xy) followed by the simple shear gamma
// (F = 1 + gamma e_x e_y^T), so that one factorization yields C and G_simple_shear.
#pragma once

#include <string>
#include <vector>

#include "marginal/core/Cell.hpp"

namespace marginal {

template <int D>
struct StrainColumns {
    std::vector<Mat<D>, Eigen::aligned_allocator<Mat<D>>> generators;
    std::vector<std::string> names;

    Index size() const { return static_cast<Index>(generators.size()); }

    /// Voigt strains, then simple shear (index kVoigt<D>).
    static StrainColumns voigtAndSimpleShear() {
        StrainColumns s;
        for (int a = 0; a < kVoigt<D>; ++a) s.generators.push_back(voigtGenerator<D>(a));
        if constexpr (D == 2) s.names = {"e_xx", "e_yy", "2e_xy"};
        else s.names = {"e_xx", "e_yy", "e_zz", "2e_yz", "2e_xz", "2e_xy"};
        s.generators.push_back(simpleShearGenerator<D>());
        s.names.push_back("gamma");
        return s;
    }
    static StrainColumns voigt() {
        auto s = voigtAndSimpleShear();
        s.generators.pop_back();
        s.names.pop_back();
        return s;
    }
    static StrainColumns simpleShear() {
        StrainColumns s;
        s.generators.push_back(simpleShearGenerator<D>());
        s.names.push_back("gamma");
        return s;
    }
};

}  // namespace marginal
