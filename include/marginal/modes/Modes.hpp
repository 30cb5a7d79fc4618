// Umbrella header of the modes area: normal modes, densities of states, couplings to
// shear, spectral measures by Lanczos quadrature, Grueneisen parameters (SPEC 5).
#pragma once

#include "marginal/modes/DenseEigen.hpp"
#include "marginal/modes/Gruneisen.hpp"
#include "marginal/modes/Lanczos.hpp"
#include "marginal/modes/ModeProblem.hpp"
#include "marginal/modes/ModeProperties.hpp"
#include "marginal/modes/NormalModes.hpp"
#include "marginal/modes/PseudoInverse.hpp"
#include "marginal/modes/ShiftInvert.hpp"
#include "marginal/modes/Spectrum.hpp"
#include "marginal/modes/StochasticDos.hpp"
