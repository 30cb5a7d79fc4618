// Equilibration protocols: see protocols/Relax.hpp.
#include "marginal/protocols/Relax.hpp"

#include <cmath>

#include "marginal/linear/Assemble.hpp"
#include "marginal/linear/SparseCholesky.hpp"

namespace marginal {

namespace {

// Fixed cell: DOFs are the positions, flattened (x0, y0, x1, y1, ...).
template <int D>
class FixedCellObjective {
public:
    FixedCellObjective(Packing<D>& p, PackingModel<D>& model, double tol)
        : m_p(p), m_model(model), m_tol(tol) {}
    double evaluate(const VecX& x, VecX& g) {
        m_p.positions = Eigen::Map<const Points<D>>(x.data(), D, m_p.size());
        m_state = m_model.compute(m_p, &m_forces);
        g = -Eigen::Map<const VecX>(m_forces.data(), x.size());
        return m_state.energy;
    }
    bool converged(const VecX&, const VecX& g) const { return g.size() == 0 || g.cwiseAbs().maxCoeff() < m_tol; }
    void rebase(VecX&) {}
    std::string describe(const VecX&, const VecX& g) const {
        return fmt::format("max |force| = {:.3e} (tolerance {:.1e}), energy = {:.6e}",
                           g.cwiseAbs().maxCoeff(), m_tol, m_state.energy);
    }
    const PackingState<D>& state() const { return m_state; }

private:
    Packing<D>& m_p;
    PackingModel<D>& m_model;
    double m_tol;
    Points<D> m_forces;
    PackingState<D> m_state;
};

// Stress control: DOFs (positions, eps_p, eps_q), the strains re-referenced to zero after
// every step (thesis 2.45-2.47). Gradients at zero strain:
//   dH/deps_p = D V (p_t - p),   dH/deps_q = 2 V (q - q_t),   q = (s_xx - s_yy)/2.
template <int D>
class EnthalpyObjective {
public:
    EnthalpyObjective(Packing<D>& p, PackingModel<D>& model, double tol, const PressureOptions& po,
                      double pressureTol)
        : m_p(p), m_model(model), m_tol(tol), m_po(po), m_ptol(pressureTol) {}
    Index cellOffset() const { return D * m_p.size(); }
    double evaluate(const VecX& x, VecX& g) {
        const Index n = cellOffset();
        m_p.positions = Eigen::Map<const Points<D>>(x.data(), D, m_p.size());
        m_state = m_model.compute(m_p, &m_forces);
        g.resize(n + 2);
        g.head(n) = -Eigen::Map<const VecX>(m_forces.data(), n);
        const double V = m_p.cell.volume();
        const double p = m_state.pressure();
        const double q = 0.5 * (m_state.stress(0, 0) - m_state.stress(1, 1));
        g[n] = D * V * (m_po.target - p);
        g[n + 1] = 2.0 * V * (q - m_po.shearTarget);
        return m_state.energy + m_po.target * V;
    }
    void rebase(VecX& x) {
        const Index n = cellOffset();
        const double ep = x[n], eq = x[n + 1];
        if (ep == 0.0 && eq == 0.0) return;
        Mat<D> F = Mat<D>::Identity() * (1.0 + ep);
        F(0, 0) *= (1.0 + eq);
        F(1, 1) /= (1.0 + eq);
        Eigen::Map<Points<D>> pos(x.data(), D, m_p.size());
        pos = F * pos;
        m_p.cell.deform(F);
        x[n] = x[n + 1] = 0.0;
    }
    double pressureError() const { return std::abs(m_state.pressure() - m_po.target); }
    double shearError() const {
        return std::abs(0.5 * (m_state.stress(0, 0) - m_state.stress(1, 1)) - m_po.shearTarget);
    }
    bool converged(const VecX&, const VecX& g) const {
        const Index n = cellOffset();
        return g.head(n).cwiseAbs().maxCoeff() < m_tol && pressureError() <= m_ptol * m_po.target &&
               shearError() <= m_ptol * m_po.target;
    }
    std::string describe(const VecX&, const VecX& g) const {
        return fmt::format("max |force| = {:.3e} (tolerance {:.1e}), pressure = {:.6e} (target {:.6e})",
                           g.head(cellOffset()).cwiseAbs().maxCoeff(), m_tol, m_state.pressure(), m_po.target);
    }
    const PackingState<D>& state() const { return m_state; }

private:
    Packing<D>& m_p;
    PackingModel<D>& m_model;
    double m_tol;
    PressureOptions m_po;
    double m_ptol;
    Points<D> m_forces;
    PackingState<D> m_state;
};

template <int D>
VecX flat(const Points<D>& x) {
    return Eigen::Map<const VecX>(x.data(), x.size());
}

template <int D>
void fillReport(RelaxReport& r, Packing<D>& p, PackingModel<D>& model) {
    Points<D> f;
    const auto st = model.compute(p, &f);
    r.energy = st.energy;
    r.maxForce = f.size() ? f.cwiseAbs().maxCoeff() : 0.0;
    r.stress = st.stress.template topLeftCorner<2, 2>();
    r.pressure = st.pressure();
}

}  // namespace

template <int D>
double maxForce(const Packing<D>& p, PackingState<D>* state) {
    PackingModel<D> model;
    Points<D> f;
    const auto st = model.compute(p, &f);
    if (state) *state = st;
    return f.size() ? f.cwiseAbs().maxCoeff() : 0.0;
}

template <int D>
int newtonPolish(Packing<D>& p, PackingModel<D>& model, double tol, int maxSteps) {
    const StrainColumns<D> none;
    AssembleOptions ao;
    ao.prestress = true;
    ao.removeRattlers = false;  // rattlers handled by the Levenberg shift
    ao.pin = false;
    Points<D> f;
    model.compute(p, &f);
    double fmax = f.cwiseAbs().maxCoeff();
    int steps = 0;
    SparseCholesky chol;
    bool analyzed = false;
    Index lastNnz = -1;
    for (; steps < maxSteps && fmax >= tol; ++steps) {
        const auto terms = termsOf(p, model);
        auto red = assemble<D>(terms, none, ao);
        const auto& K = red.blocks.Kpp;
        // Levenberg shift: regularizes rattlers and the translations; tiny compared with
        // the stiffness of the rigid backbone, so convergence stays fast.
        const double shift = std::max(1e-12, std::min(1e-8, 1e-2 * fmax));
        if (!analyzed || K.nonZeros() != lastNnz) {
            chol.analyze(K);
            analyzed = true;
            lastNnz = K.nonZeros();
        }
        if (!chol.factorize(K, shift)) break;  // indefinite: not near a minimum yet
        const VecX dx = chol.solve(VecX(flat<D>(f)));  // K dx = F  (F = -grad)
        const Points<D> x0 = p.positions;
        double step = 1.0;
        bool accepted = false;
        for (int ls = 0; ls < 4; ++ls, step *= 0.5) {
            p.positions = x0 + step * Eigen::Map<const Points<D>>(dx.data(), D, p.size());
            Points<D> f1;
            model.compute(p, &f1);
            const double fmax1 = f1.cwiseAbs().maxCoeff();
            if (fmax1 < fmax) {
                f = f1;
                fmax = fmax1;
                accepted = true;
                break;
            }
        }
        if (!accepted) {
            p.positions = x0;
            break;
        }
    }
    return steps;
}

template <int D>
RelaxReport relaxFixedCell(Packing<D>& p, const RelaxOptions& opt) {
    MARGINAL_CHECK(opt.forceTol > 0.0, "--tol must be positive (got {})", opt.forceTol);
    RelaxReport rep;
    PackingModel<D> model(opt.skin);
    std::string stages = "fire";
    const int rounds = opt.newton ? 4 : 1;
    for (int round = 0; round < rounds; ++round) {
        const double tol = opt.newton ? std::max(opt.forceTol, opt.newtonSwitch) : opt.forceTol;
        FixedCellObjective<D> obj(p, model, tol);
        VecX x = flat<D>(p.positions);
        const auto fr = fire(obj, x, opt.fire, {}, opt.progress);
        p.positions = Eigen::Map<const Points<D>>(x.data(), D, p.size());
        rep.iterations += fr.iterations;
        if (!opt.newton) break;
        rep.newtonSteps += newtonPolish(p, model, opt.forceTol, opt.newtonMaxSteps);
        if (rep.newtonSteps > 0 && stages.find("newton") == std::string::npos) stages += "+newton";
        Points<D> f;
        model.compute(p, &f);
        if (f.cwiseAbs().maxCoeff() < opt.forceTol) break;
        // Newton could not finish (contact changes, rattlers): FIRE all the way down.
        FixedCellObjective<D> fin(p, model, opt.forceTol);
        x = flat<D>(p.positions);
        const auto fr2 = fire(fin, x, opt.fire, {}, opt.progress);
        p.positions = Eigen::Map<const Points<D>>(x.data(), D, p.size());
        rep.iterations += fr2.iterations;
        stages += "+fire";
        break;
    }
    fillReport(rep, p, model);
    rep.stages = stages;
    return rep;
}

template <int D>
RelaxReport relaxToPressure(Packing<D>& p, const PressureOptions& po, const RelaxOptions& opt) {
    MARGINAL_CHECK(po.target > 0.0 && std::isfinite(po.target), "--pressure must be positive (got {})", po.target);
    MARGINAL_CHECK(po.relTol > 0.0, "pressure tolerance must be positive (got {})", po.relTol);
    RelaxReport rep;
    if (po.route == PressureOptions::Route::Cell) {
        PackingModel<D> model(opt.skin);
        const double N = static_cast<double>(p.size());
        std::string stages = "enthalpy-fire";
        for (int round = 0; round < 6; ++round) {
            // Coarse stage with the cell free, then fixed-cell polish; repeat if the
            // polish moved the pressure out of tolerance.
            const double tol = opt.newton ? std::max(opt.forceTol, opt.newtonSwitch) : opt.forceTol;
            EnthalpyObjective<D> obj(p, model, tol, po, 0.5 * po.relTol);
            VecX x(D * p.size() + 2);
            x.head(D * p.size()) = flat<D>(p.positions);
            x.tail(2).setZero();
            std::vector<FireBlock> blocks = {{0, D * p.size(), 1.0},
                                             {D * p.size(), 2, po.cellMassFactor * N * N, po.cellVmax}};
            const auto fr = fire(obj, x, opt.fire, blocks, opt.progress);
            p.positions = Eigen::Map<const Points<D>>(x.data(), D, p.size());
            rep.iterations += fr.iterations;
            if (opt.newton) {
                const int ns = newtonPolish(p, model, opt.forceTol, opt.newtonMaxSteps);
                rep.newtonSteps += ns;
                if (ns > 0 && stages.find("newton") == std::string::npos) stages += "+newton";
            }
            Points<D> f;
            const auto st = model.compute(p, &f);
            const double q = 0.5 * (st.stress(0, 0) - st.stress(1, 1));
            const bool forcesOk = f.cwiseAbs().maxCoeff() < opt.forceTol;
            const bool stressOk = std::abs(st.pressure() - po.target) <= po.relTol * po.target &&
                                  std::abs(q - po.shearTarget) <= po.relTol * po.target;
            if (forcesOk && stressOk) break;
            if (stressOk && !forcesOk) {
                // finish the forces at fixed cell, then re-check the pressure
                RelaxOptions o2 = opt;
                const auto r2 = relaxFixedCell(p, o2);
                rep.iterations += r2.iterations;
                rep.newtonSteps += r2.newtonSteps;
                const auto st2 = model.compute(p, &f);
                if (std::abs(st2.pressure() - po.target) <= po.relTol * po.target) break;
            }
            if (round == 5)
                throw ConvergenceError(fmt::format(
                    "stress control did not reach the target: pressure {:.6e} (target {:.6e}), max |force| {:.3e}",
                    st.pressure(), po.target, f.cwiseAbs().maxCoeff()));
        }
        fillReport(rep, p, model);
        rep.stages = stages;
        return rep;
    }

    // Route Steps: secant on p(phi) with bracketing; each step an affine volume change
    // followed by fixed-cell re-minimization.
    MARGINAL_CHECK(po.shearTarget == 0.0, "a shear-stress target needs the cell route (--route cell)");
    auto r0 = relaxFixedCell(p, opt);
    rep.iterations += r0.iterations;
    rep.newtonSteps += r0.newtonSteps;
    double phi = p.packingFraction(), pr = r0.pressure;
    double loPhi = -1, loP = 0, hiPhi = -1, hiP = 0;
    for (int step = 0;; ++step) {
        if (std::abs(pr - po.target) <= po.relTol * po.target) break;
        if (step >= po.maxSteps)
            throw ConvergenceError(fmt::format(
                "volume steps did not reach the target pressure in {} steps: pressure {:.6e} (target {:.6e}) at phi {:.6f}",
                po.maxSteps, pr, po.target, phi));
        if (pr < po.target) { loPhi = phi; loP = pr; } else { hiPhi = phi; hiP = pr; }
        double next;
        if (loPhi > 0 && hiPhi > 0) {
            // secant inside the bracket (regula falsi), kept away from the ends
            next = loPhi + (po.target - loP) * (hiPhi - loPhi) / (hiP - loP);
            const double w = hiPhi - loPhi;
            next = std::clamp(next, loPhi + 0.05 * w, hiPhi - 0.05 * w);
        } else if (pr > 0.0) {
            // p ~ c (phi - phi_J): estimate the slope from the mixture (c ~ 0.5) and step
            const double slope = 0.5;
            next = phi + (po.target - pr) / slope;
            next = std::clamp(next, phi * 0.98, phi * 1.02);
        } else {
            next = phi * 1.005;  // unjammed: compress gently
        }
        p.setPackingFraction(next);
        phi = next;
        auto r = relaxFixedCell(p, opt);
        rep.iterations += r.iterations;
        rep.newtonSteps += r.newtonSteps;
        pr = r.pressure;
        ++rep.volumeSteps;
    }
    PackingModel<D> model(opt.skin);
    fillReport(rep, p, model);
    rep.stages = "fire+volume-steps";
    return rep;
}

template RelaxReport relaxFixedCell<2>(Packing<2>&, const RelaxOptions&);
template RelaxReport relaxToPressure<2>(Packing<2>&, const PressureOptions&, const RelaxOptions&);
template double maxForce<2>(const Packing<2>&, PackingState<2>*);
template int newtonPolish<2>(Packing<2>&, PackingModel<2>&, double, int);
template RelaxReport relaxFixedCell<3>(Packing<3>&, const RelaxOptions&);
template double maxForce<3>(const Packing<3>&, PackingState<3>*);

}  // namespace marginal
