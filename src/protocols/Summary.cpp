// System summaries: see systems/Summary.hpp.
#include "marginal/systems/Summary.hpp"

#include <limits>

#include "marginal/linear/Assemble.hpp"

namespace marginal {

namespace {
void coordination(SystemSummary& s, const InteractionTerms<2>& t) {
    const auto rattler = findRattlers<2>(t.nNodes, t.pairs);
    for (bool r : rattler) s.nRattlers += r;
    for (const auto& c : t.pairs) s.nContacts += (!rattler[c.i] && !rattler[c.j]);
    const Index active = s.n - s.nRattlers;
    s.z = active > 0 ? 2.0 * s.nContacts / active : 0.0;
}
}  // namespace

SystemSummary summarize(const Packing<2>& p) {
    SystemSummary s;
    s.n = p.size();
    PackingModel<2> model;
    Points<2> f;
    const auto st = model.compute(p, &f);
    s.energy = st.energy;
    s.stress = st.stress;
    s.pressure = st.pressure();
    s.maxForce = f.size() ? f.cwiseAbs().maxCoeff() : 0.0;
    s.phi = p.packingFraction();
    s.volume = p.cell.volume();
    coordination(s, termsOf(p, model));
    return s;
}

SystemSummary summarize(const Network<2>& net) {
    SystemSummary s;
    s.n = net.size();
    s.phi = std::numeric_limits<double>::quiet_NaN();
    s.volume = net.cell.volume();
    const auto t = termsOf(net);
    // Energy, forces (= -gradient) and stress from the same evaluators as the Hessians.
    VecX grad = VecX::Zero(2 * t.nNodes);
    PairDerivatives<2> d;
    for (const auto& c : t.pairs) {
        Spring{c.stiffness, c.restLength}.evaluate<2>(c.r, true, d);
        s.energy += d.energy;
        grad.segment<2>(2 * c.i) -= d.gradient;
        grad.segment<2>(2 * c.j) += d.gradient;
        const Vec<2> sv = d.gradient;
        s.stress += (c.r * sv.transpose()) / t.cell.volume();
    }
    for (const auto& an : t.angles) {
        const auto bd = Bending{an.kappa, an.theta0}.evaluate(an.a, an.b, true);
        s.energy += bd.energy;
        grad.segment<2>(2 * an.i) += bd.gradient.segment<2>(0);
        grad.segment<2>(2 * an.j) += bd.gradient.segment<2>(2);
        grad.segment<2>(2 * an.k) += bd.gradient.segment<2>(4);
        // sigma = (1/V) sum_k X_k g_k^T (symmetric for a rotation-invariant term)
        s.stress += (an.a * bd.gradient.segment<2>(0).transpose() + an.b * bd.gradient.segment<2>(4).transpose()) /
                    t.cell.volume();
    }
    s.stress = 0.5 * (s.stress + s.stress.transpose());
    s.pressure = -s.stress.trace() / 2.0;
    s.maxForce = grad.size() ? grad.cwiseAbs().maxCoeff() : 0.0;
    coordination(s, t);
    return s;
}

}  // namespace marginal
