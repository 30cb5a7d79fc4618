// Umbrella header of the rheology folder: damped systems (K, B), frequency sweeps of
// G*(omega) (direct and rational Krylov), limits, nonlinear drag, relaxation spectra
// and the spatial structure of the motion (SPEC 6; thesis 2.6, chapter 6).
#pragma once

#include "marginal/rheology/CholeskyFamily.hpp"
#include "marginal/rheology/ComplexLU.hpp"
#include "marginal/rheology/ComplexModulus.hpp"
#include "marginal/rheology/DampedSystem.hpp"
#include "marginal/rheology/NonAffine.hpp"
#include "marginal/rheology/RelaxationSpectrum.hpp"
#include "marginal/rheology/Transfer.hpp"
