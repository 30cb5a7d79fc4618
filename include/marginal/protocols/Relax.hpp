// Bringing packings to mechanical equilibrium (SPEC 2.1, 3; thesis 2.7).
//
//  - relaxFixedCell: FIRE on the particle positions at fixed cell, optionally finished
//    by Newton steps (sparse Hessian + CHOLMOD) once the contact network is stable.
//  - relaxToPressure, route Cell: minimize the enthalpy H = U + p_t V - 2 q_t V ln(1+eps_q)
//    over positions and the cell strains (eps_p, eps_q) (thesis 2.44-2.47); the cell has
//    its own FIRE state, mass ~ N^2 and velocity cap 0.1; each step re-references the
//    current cell as zero strain.
//  - relaxToPressure, route Steps (the thesis's preparation): fixed-cell minimization,
//    then small affine volume steps with re-minimization, the packing fraction chosen by
//    safeguarded secant steps on p(phi), until |p - p_t| <= tol p_t.
#pragma once

#include <functional>
#include <string>

#include "marginal/minimize/Fire.hpp"
#include "marginal/systems/PackingModel.hpp"

namespace marginal {

struct RelaxOptions {
    double forceTol = 1e-10;        ///< stop when max |force component| < forceTol
    /// FIRE parameters: the thesis's, except dt_max = 5 dt0 = 0.5 tau instead of 10 dt0
    /// (above the leapfrog stability limit 2 / omega_max ~ 0.6 of unit-mass harmonic disks
    /// FIRE keeps resetting; measured 27x fewer iterations, docs/theory-minimization.md).
    FireParams fire{.dtMaxFactor = 5.0};
    /// Finish with Newton steps (sparse Hessian + Cholesky). Off by default: since the
    /// FIRE step got ~2.5x cheaper (half neighbour list) FIRE alone is faster in every
    /// measured case (docs/bench-fire.md).
    bool newton = false;
    double newtonSwitch = 1e-2;     ///< first switch to Newton at max |force| < newtonSwitch * p (then 100x lower)
    int newtonMaxSteps = 30;
    double skin = 0.3;              ///< Verlet skin
    FireProgress progress;          ///< called every 1000 FIRE iterations
};

struct PressureOptions {
    double target = 1e-3;           ///< target pressure p_t (> 0)
    double shearTarget = 0.0;       ///< target q_t (pure shear stress), route Cell only
    double relTol = 1e-3;           ///< |p - p_t| <= relTol * p_t
    enum class Route { Cell, Steps } route = Route::Steps;
    double cellMassFactor = 1.0;    ///< cell mass = cellMassFactor * N^2
    double cellVmax = 0.1;          ///< cap on the cell-strain velocity
    int maxSteps = 200;             ///< route Steps: volume steps
};

struct RelaxReport {
    long iterations = 0;            ///< FIRE iterations (all stages)
    int newtonSteps = 0;
    double energy = 0.0;
    double maxForce = 0.0;
    Mat<2> stress = Mat<2>::Zero();
    double pressure = 0.0;
    int volumeSteps = 0;            ///< route Steps
    std::string stages;             ///< e.g. "fire+newton"
};

/// Minimize at fixed cell. Throws ConvergenceError if the tolerance is not reached.
template <int D>
RelaxReport relaxFixedCell(Packing<D>& p, const RelaxOptions& opt);

/// Minimize to a target pressure (and q_t). Throws ConvergenceError on failure.
template <int D>
RelaxReport relaxToPressure(Packing<D>& p, const PressureOptions& popt, const RelaxOptions& opt);

/// Max |force component| and state of a configuration, recomputed from scratch.
template <int D>
double maxForce(const Packing<D>& p, PackingState<D>* state = nullptr);

/// Newton iterations at fixed cell (all particles, small Levenberg shift for rattlers).
/// Returns the number of steps taken; stops early (without failing) if a step does not
/// reduce the force. `p` is left at the best configuration found.
template <int D>
int newtonPolish(Packing<D>& p, PackingModel<D>& model, double tol, int maxSteps);

}  // namespace marginal
