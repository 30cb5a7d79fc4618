// The standard description of a packing or network: counts, packing fraction, stress,
// coordination without rattlers (SPEC 1, 2.1).
#pragma once

#include "marginal/linear/InteractionTerms.hpp"
#include "marginal/systems/PackingModel.hpp"

namespace marginal {

struct SystemSummary {
    Index n = 0;
    Index nRattlers = 0;
    Index nContacts = 0;   ///< contacts (bonds) between non-rattlers
    double phi = 0.0;      ///< packings only (NaN for networks)
    Mat<2> stress = Mat<2>::Zero();
    double pressure = 0.0;
    double z = 0.0;        ///< 2 N_contacts / N_non-rattlers
    double energy = 0.0;
    double maxForce = 0.0; ///< max |force component|
    double volume = 0.0;
};

/// Summary of a packing, recomputed from scratch.
SystemSummary summarize(const Packing<2>& p);
/// Summary of a network (energy, stress, forces from its springs and angles).
SystemSummary summarize(const Network<2>& n);

}  // namespace marginal
