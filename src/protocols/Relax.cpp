// Equilibration protocols: see protocols/Relax.hpp.
#include "marginal/protocols/Relax.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>

#include "marginal/linear/Assemble.hpp"
#include "marginal/linear/SparseCholesky.hpp"

namespace marginal {

namespace {

// Fixed cell: DOFs are the positions, flattened (x0, y0, x1, y1, ...).
template <int D>
class FixedCellObjective {
public:
    // Converged when max |force| < tol, or (switch stages) < relTol * pressure: the typical
    // contact force of a packing at pressure p is of order p d (2D), so a relative switch
    // means the same stage of settling at every pressure.
    FixedCellObjective(Packing<D>& p, PackingModel<D>& model, double tol, double relTol = 0.0)
        : m_p(p), m_model(model), m_tol(tol), m_relTol(relTol) {}
    // The positions are read from x in place (the packing's own are set after FIRE).
    double evaluate(const VecX& x, VecX& g) {
        g.resize(x.size());
        // the stress only where the stopping criterion needs the pressure
        m_state = m_model.computeGradient(m_p.cell, Eigen::Map<const Points<D>>(x.data(), D, m_p.size()), m_p.radii,
                                          g.data(), m_relTol > 0.0);
        return m_state.energy;
    }
    double tolerance() const { return std::max(m_tol, m_relTol * std::max(0.0, m_state.pressure())); }
    bool converged(const VecX&, const VecX& g) const { return g.size() == 0 || g.cwiseAbs().maxCoeff() < tolerance(); }
    void rebase(VecX&) {}
    std::string describe(const VecX&, const VecX& g) const {
        return fmt::format("max |force| = {:.3e} (tolerance {:.1e}), energy = {:.6e}",
                           g.cwiseAbs().maxCoeff(), tolerance(), m_state.energy);
    }
    const PackingState<D>& state() const { return m_state; }

private:
    Packing<D>& m_p;
    PackingModel<D>& m_model;
    double m_tol, m_relTol;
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
        g.resize(n + 2);
        m_state = m_model.computeGradient(m_p.cell, Eigen::Map<const Points<D>>(x.data(), D, m_p.size()), m_p.radii,
                                          g.data());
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

namespace {

// Newton's method for the energy at fixed cell (po == nullptr), or for the enthalpy
// H(u, eps_p, eps_q) = U + p_t V - 2 q_t V ln(1 + eps_q) with the cell strains of the
// stress-control route as two extra unknowns (po != nullptr). Each step solves
//     [[K_pp, K_pe], [K_ep, H_ee]] [du; de] = -[g_u; g_e]
// with the blocks from the one assembly path (strain generators M_p = 1 and
// M_q = diag(1, -1)); because F(eps_p, eps_q) = diag((1+eps_q)(1+eps_p), (1+eps_p)/(1+eps_q))
// is not linear in the strains, H_ee adds V sigma : d2F/de de and the second derivatives
// of the work terms (docs/theory-minimization.md).
//
// Rattlers (fewer than D + 1 contacts, found iteratively on the current contacts) make K
// singular and, through the pre-stress term -k delta / r of a lone contact, indefinite.
// Their contacts therefore enter with the Gauss-Newton part k n n^T only, and a tiny
// Levenberg shift regularizes their free directions and the translations; the rigid
// backbone keeps its exact Hessian, so convergence there is quadratic.
constexpr double kRattlerShift = 1e-4;  // [k]
constexpr double kMaxShiftFixedCell = 1e-6;      // [k], see newtonSteps
constexpr double kMaxShiftStressControl = 1e-1;  // [k], see newtonSteps

// MARGINAL_DEBUG_NEWTON set: every FIRE stage and Newton attempt says on stderr how it went.
bool debugNewton() {
    static const bool on = std::getenv("MARGINAL_DEBUG_NEWTON") != nullptr;
    return on;
}
// seconds since the first call (the time stamps of the debug lines)
double debugClock() {
    static const auto t0 = std::chrono::steady_clock::now();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

//
// volumeOnly: the cell keeps its shape and only eps_p is free (the Steps route's finish:
// the exact target pressure at fixed cell shape; the shear stress is not controlled).
template <int D>
int newtonSteps(Packing<D>& p, PackingModel<D>& model, double tol, int maxSteps, const PressureOptions* po,
                bool volumeOnly = false) {
    StrainColumns<D> strains;
    if (po && volumeOnly) {
        strains.generators = {Mat<D>::Identity()};
        strains.names = {"eps_p"};
    } else if (po) {
        Mat<D> Mq = Mat<D>::Zero();
        Mq(0, 0) = 1.0;
        Mq(1, 1) = -1.0;
        strains.generators = {Mat<D>::Identity(), Mq};
        strains.names = {"eps_p", "eps_q"};
    }
    const Index nc = strains.size();
    const Index n = D * p.size();
    // residual: max |force component|, and for stress control the stress errors
    auto residual = [&](const Points<D>& f, const PackingState<D>& st) {
        double r = f.cwiseAbs().maxCoeff() / tol;
        if (po) {
            const double q = 0.5 * (st.stress(0, 0) - st.stress(1, 1));
            const double ptol = 0.1 * po->relTol * po->target;
            r = std::max(r, std::abs(st.pressure() - po->target) / ptol);
            if (!volumeOnly) r = std::max(r, std::abs(q - po->shearTarget) / ptol);
        }
        return r;
    };
    Points<D> f;
    PackingState<D> st = model.compute(p, &f);
    double res = residual(f, st);
    int steps = 0, damped = 0;
    constexpr int kMaxDampedSteps = 6;
    SparseCholesky chol;
    std::vector<int> patternInner, patternOuter;
    const double res0 = res;
    for (; steps < maxSteps && res >= 1.0; ++steps) {
        // Near a minimum with a settled contact network Newton gains orders of magnitude
        // per step; still far from the tolerance after four steps means the network is
        // still changing, and FIRE is the cheaper way on.
        if (steps >= 4 && res > 1e-2 * res0) {
            if (debugNewton()) fmt::print(stderr, "newton: slow progress after {} steps\n", steps);
            break;
        }
        const auto terms = termsOf(p, model);
        const auto rattler = findRattlers<D>(terms.nNodes, terms.pairs);
        const DofMap map = DofMap::build<D>(terms.nNodes, {});
        HessianAssembler<D> asmb(map, strains, p.cell.volume());
        PairDerivatives<D> d;
        for (const auto& c : terms.pairs) {
            const bool exact = !rattler[c.i] && !rattler[c.j];
            Spring{c.stiffness, c.restLength}.evaluate<D>(c.r, exact, d);
            asmb.addPair(c.i, c.j, c.r, d.gradient, d.hessian, d.energy);
        }
        const auto blk = asmb.finish();
        SparseMat K = blk.Kpp;
        VecX rhs(n + nc);
        rhs.head(n) = flat<D>(f);  // -g_u
        if (po) {
            const double V = p.cell.volume();
            const Mat<D>& s = st.stress;
            MatX Hee = blk.Kee;
            // F = (1 + eps_p) 1 is linear in eps_p: only the work term p_t V adds curvature
            Hee(0, 0) += D * (D - 1) * po->target * V;
            rhs[n] = -D * V * (po->target - st.pressure());
            if (!volumeOnly) {
                Hee(0, 1) += V * (s(0, 0) - s(1, 1)) - 2.0 * D * po->shearTarget * V;
                Hee(1, 0) = Hee(0, 1);
                Hee(1, 1) += 2.0 * V * s(1, 1) + 2.0 * po->shearTarget * V;
                rhs[n + 1] = -2.0 * V * (0.5 * (s(0, 0) - s(1, 1)) - po->shearTarget);
            }
            std::vector<Eigen::Triplet<double, int>> tr;
            tr.reserve(K.nonZeros() + nc * n + 3);
            for (int c = 0; c < K.outerSize(); ++c)
                for (SparseMat::InnerIterator it(K, c); it; ++it) tr.emplace_back(it.row(), it.col(), it.value());
            for (Index a = 0; a < nc; ++a) {
                for (Index r = 0; r < n; ++r)
                    if (blk.Kpe(r, a) != 0.0) tr.emplace_back(r, n + a, blk.Kpe(r, a));
                for (Index b = 0; b <= a; ++b) tr.emplace_back(n + b, n + a, Hee(b, a));
            }
            K.resize(n + nc, n + nc);
            K.setFromTriplets(tr.begin(), tr.end());
        }
        // Levenberg shifts on the diagonal: tiny on the backbone (removes the translations),
        // larger on rattlers, whose Gauss-Newton block has free directions (e.g. two nearly
        // opposite contacts) in which even a tiny force would otherwise throw them far.
        // Away from a minimum K may be indefinite: the backbone shift then grows tenfold
        // until K + shift is positive definite (Levenberg-Marquardt).
        const double fmax = f.cwiseAbs().maxCoeff();
        double shift = std::max(1e-12, std::min(1e-8, 1e-2 * fmax));
        const VecX diag = K.diagonal();
        // The symbolic analysis (orderings) is reused while the contact network, and hence
        // the sparsity pattern, stays the same.
        const bool samePattern = static_cast<std::size_t>(K.nonZeros()) == patternInner.size() &&
                                 std::equal(K.innerIndexPtr(), K.innerIndexPtr() + K.nonZeros(), patternInner.begin()) &&
                                 std::equal(K.outerIndexPtr(), K.outerIndexPtr() + K.outerSize() + 1, patternOuter.begin(),
                                            patternOuter.end());
        if (!samePattern) {
            // AMD on the node graph: cheap, and the fill of a packing Hessian hardly matters
            // here next to the ordering's own cost (METIS is slower than the factorization)
            if (nc == 0) chol.analyze(K, SparseCholesky::Ordering::Amd, D);
            else chol.analyze(K, SparseCholesky::Ordering::Amd);
            patternInner.assign(K.innerIndexPtr(), K.innerIndexPtr() + K.nonZeros());
            patternOuter.assign(K.outerIndexPtr(), K.outerIndexPtr() + K.outerSize() + 1);
        }
        // At fixed cell, a Hessian that needs more than a small shift to be positive
        // definite means a configuration outside the quadratic basin of a settled contact
        // network: the attempt ends there (docs/bench-fire.md, sixth session: such attempts
        // climbed through six factorizations per step and never converged), and FIRE goes on.
        const double maxShift = !po ? kMaxShiftFixedCell : kMaxShiftStressControl;
        bool factored = false;
        for (; shift <= maxShift; shift *= 10.0) {
            for (Index i = 0; i < p.size(); ++i)
                for (int a = 0; a < D; ++a)
                    K.coeffRef(D * i + a, D * i + a) =
                        diag[D * i + a] + (rattler[i] ? std::max(kRattlerShift, shift) : shift);
            if ((factored = chol.factorize(K))) break;  // shift: the one that factored
        }
        if (!factored) {
            if (debugNewton()) fmt::print(stderr, "newton: factorization failed at step {}\n", steps);
            break;
        }
        const VecX dx = chol.solve(rhs);
        // Line search: accept when the energy (enthalpy) decreases by the Armijo rule —
        // the right merit while contacts still open and close — or, near convergence where
        // energy differences drown in rounding, when the residual decreases.
        const double slope = rhs.dot(dx);  // -dH/dt at t = 0 (> 0 for a descent direction)
        const Points<D> x0 = p.positions;
        const Cell<D> c0 = p.cell;
        const double h0 = st.energy + (po ? po->target * c0.volume() : 0.0);
        double step = 1.0;
        bool accepted = false;
        for (int ls = 0; ls < 12; ++ls, step *= 0.5) {
            p.positions = x0 + step * Eigen::Map<const Points<D>>(dx.data(), D, p.size());
            p.cell = c0;
            double work = 0.0;
            if (po) {
                const double ep = step * dx[n], eq = volumeOnly ? 0.0 : step * dx[n + 1];
                Mat<D> F = Mat<D>::Identity() * (1.0 + ep);
                F(0, 0) *= (1.0 + eq);
                F(1, 1) /= (1.0 + eq);
                p.affineDeform(F);
                work = po->target * p.cell.volume() - 2.0 * po->shearTarget * p.cell.volume() * std::log1p(eq);
            }
            Points<D> f1;
            const auto st1 = model.compute(p, &f1);
            const double res1 = residual(f1, st1);
            const double h1 = st1.energy + work;
            if (h1 <= h0 - 1e-4 * step * slope || res1 < res) {
                f = f1;
                st = st1;
                res = res1;
                accepted = true;
                break;
            }
        }
        if (!accepted) {
            if (debugNewton()) fmt::print(stderr, "newton: no decrease at step {} (residual {})\n", steps, res);
            p.positions = x0;
            p.cell = c0;
            break;
        }
        // Near a minimum with a settled contact network the full step is accepted and the
        // residual falls quadratically; a run of damped steps means contacts are still
        // changing, which FIRE handles more cheaply than repeated factorizations.
        damped = step < 1.0 ? damped + 1 : 0;
        if (debugNewton())
            fmt::print(stderr, "  newton step {} t {} residual {:.3e} shift {:.0e} [{:.1f} s]\n", steps, step, res,
                       shift, debugClock());
        if (damped >= kMaxDampedSteps) {
            if (debugNewton()) fmt::print(stderr, "newton: {} damped steps in a row at step {}\n", damped, steps);
            ++steps;
            break;
        }
    }
    return steps;
}

}  // namespace

template <int D>
int newtonPolish(Packing<D>& p, PackingModel<D>& model, double tol, int maxSteps) {
    return newtonSteps(p, model, tol, maxSteps, nullptr);
}

namespace {

template <int D>
RelaxReport relaxFixedCellImpl(Packing<D>& p, const RelaxOptions& opt) {
    MARGINAL_CHECK(opt.forceTol > 0.0, "--tol must be positive (got {})", opt.forceTol);
    RelaxReport rep;
    PackingModel<D> model(opt.skin);
    std::string stages = "fire";
    // Stages: FIRE down to a switch tolerance relative to the pressure (max |force| <
    // newtonSwitch p), then Newton; if Newton cannot finish (contacts still changing),
    // FIRE goes 100x further down and Newton tries again; the last stage is FIRE to the
    // absolute tolerance. A switch below the tolerance is the last stage itself.
    std::vector<double> switches;
    if (opt.newton)
        for (double sw = opt.newtonSwitch; sw >= 1e-8; sw *= 1e-2) switches.push_back(sw);
    switches.push_back(0.0);
    for (double rel : switches) {
        FixedCellObjective<D> obj(p, model, opt.forceTol, rel);
        VecX x = flat<D>(p.positions);
        const auto fr = fire(obj, x, opt.fire, {}, opt.progress);
        p.positions = Eigen::Map<const Points<D>>(x.data(), D, p.size());
        rep.iterations += fr.iterations;
        if (debugNewton())
            fmt::print(stderr, "relax: FIRE stage {:.0e} p: {} iterations, max |force| {:.3e}, pressure {} [{:.1f} s]\n", rel,
                       fr.iterations, fr.maxGradient,
                       rel > 0.0 ? fmt::format("{:.4e}", obj.state().pressure()) : std::string("not computed"),
                       debugClock());
        if (rel == 0.0 || !opt.newton || fr.maxGradient < opt.forceTol) break;
        // Newton either finishes or leaves no trace: FIRE goes on from where it stopped, so
        // that a failed attempt cannot carry the packing into another basin.
        const Points<D> before = p.positions;
        const int ns = newtonPolish(p, model, opt.forceTol, opt.newtonMaxSteps);
        if (debugNewton()) fmt::print(stderr, "relax: {} Newton steps\n", ns);
        rep.newtonSteps += ns;
        Points<D> f;
        model.compute(p, &f);
        if (f.cwiseAbs().maxCoeff() < opt.forceTol) {
            if (ns > 0) stages += "+newton";
            break;
        }
        p.positions = before;
    }
    fillReport(rep, p, model);
    rep.stages = stages;
    return rep;
}

template <int D>
RelaxReport relaxToPressureImpl(Packing<D>& p, const PressureOptions& po, const RelaxOptions& opt) {
    MARGINAL_CHECK(po.target > 0.0 && std::isfinite(po.target), "--pressure must be positive (got {})", po.target);
    MARGINAL_CHECK(po.relTol > 0.0, "pressure tolerance must be positive (got {})", po.relTol);
    RelaxReport rep;
    if (po.route == PressureOptions::Route::Cell) {
        PackingModel<D> model(opt.skin);
        const double N = static_cast<double>(p.size());
        std::string stages = "enthalpy-fire";
        auto done = [&]() {
            Points<D> f;
            const auto st = model.compute(p, &f);
            const double q = 0.5 * (st.stress(0, 0) - st.stress(1, 1));
            return f.cwiseAbs().maxCoeff() < opt.forceTol &&
                   std::abs(st.pressure() - po.target) <= po.relTol * po.target &&
                   std::abs(q - po.shearTarget) <= po.relTol * po.target;
        };
        // Stages as at fixed cell: enthalpy FIRE (cell strains free, own FIRE state, mass
        // ~ N^2, velocity cap) to a switch tolerance with the stress near the target, then
        // Newton on positions and cell strains together; tighter FIRE if Newton fails.
        std::vector<double> switches;
        if (opt.newton)
            for (double sw = opt.newtonSwitch * po.target; sw > opt.forceTol; sw *= 1e-2) switches.push_back(sw);
        switches.push_back(opt.forceTol);
        for (double tol : switches) {
            const bool last = tol <= opt.forceTol || !opt.newton;
            EnthalpyObjective<D> obj(p, model, tol, po, last ? 0.5 * po.relTol : 1e-2);
            VecX x(D * p.size() + 2);
            x.head(D * p.size()) = flat<D>(p.positions);
            x.tail(2).setZero();
            std::vector<FireBlock> blocks = {{0, D * p.size(), 1.0},
                                             {D * p.size(), 2, po.cellMassFactor * N * N, po.cellVmax}};
            const auto fr = fire(obj, x, opt.fire, blocks, opt.progress);
            obj.rebase(x);
            p.positions = Eigen::Map<const Points<D>>(x.data(), D, p.size());
            rep.iterations += fr.iterations;
            if (last) break;
            const int ns = newtonSteps(p, model, opt.forceTol, opt.newtonMaxSteps, &po);
            rep.newtonSteps += ns;
            if (ns > 0 && stages.find("newton") == std::string::npos) stages += "+newton";
            if (done()) break;
        }
        if (!done()) {
            Points<D> f;
            const auto st = model.compute(p, &f);
            throw ConvergenceError(fmt::format(
                "stress control did not reach the target: pressure {:.6e} (target {:.6e}), max |force| {:.3e}",
                st.pressure(), po.target, f.cwiseAbs().maxCoeff()));
        }
        fillReport(rep, p, model);
        rep.stages = stages;
        return rep;
    }

    // Route Steps: secant on p(phi) with bracketing; each step an affine volume change
    // followed by fixed-cell re-minimization. Once the pressure is within kNewtonWindow of
    // the target, Newton on the positions and eps_p (cell shape fixed) lands on it exactly;
    // if the contact network still changes there, the volume steps go on.
    MARGINAL_CHECK(po.shearTarget == 0.0, "a shear-stress target needs the cell route (--route cell)");
    constexpr double kNewtonWindow = 0.3;
    // A fixed-cell minimization that fails says which pressure target it was working for.
    auto relaxAt = [&](double phiNow) {
        try {
            return relaxFixedCellImpl(p, opt);
        } catch (const ConvergenceError& e) {
            throw ConvergenceError(fmt::format("while reaching pressure {:.6e} at phi {:.6f}: {}", po.target, phiNow, e.what()));
        }
    };
    PackingModel<D> model(opt.skin);
    auto r0 = relaxAt(p.packingFraction());
    rep.iterations += r0.iterations;
    rep.newtonSteps += r0.newtonSteps;
    double phi = p.packingFraction(), pr = r0.pressure;
    double loPhi = -1, loP = 0, hiPhi = -1, hiP = 0;
    double prevPhi = -1, prevP = 0;
    int side = 0;  // Illinois: which bracket end was kept last time
    bool landed = false;
    for (int step = 0;; ++step) {
        if (std::abs(pr - po.target) <= po.relTol * po.target) break;
        if (opt.newton && pr > 0.0 && std::abs(pr - po.target) <= kNewtonWindow * po.target) {
            const Points<D> x0 = p.positions;
            const Cell<D> c0 = p.cell;
            rep.newtonSteps += newtonSteps(p, model, opt.forceTol, opt.newtonMaxSteps, &po, true);
            Points<D> f;
            const auto st = model.compute(p, &f);
            if (f.cwiseAbs().maxCoeff() < opt.forceTol &&
                std::abs(st.pressure() - po.target) <= po.relTol * po.target) {
                landed = true;
                phi = p.packingFraction();
                break;
            }
            p.positions = x0;  // keep the last minimum; go on with volume steps
            p.cell = c0;
        }
        if (step >= po.maxSteps)
            throw ConvergenceError(fmt::format(
                "volume steps did not reach the target pressure in {} steps: pressure {:.6e} (target {:.6e}) at phi {:.6f}",
                po.maxSteps, pr, po.target, phi));
        if (pr < po.target) {
            if (side == -1) hiP = po.target + 0.5 * (hiP - po.target);  // Illinois: halve the stale end
            loPhi = phi; loP = pr; side = -1;
        } else {
            if (side == 1 && loPhi > 0) loP = po.target - 0.5 * (po.target - loP);
            hiPhi = phi; hiP = pr; side = 1;
        }
        // p(phi) is history dependent near jamming: a decompression that unjams the packing
        // and the recompression that follows can leave it with a much lower pressure at the
        // bracket's upper end than it had there before. The Illinois steps then crowd into
        // that stale end without ever reaching the target; once the bracket has collapsed,
        // the stale end is dropped and the secant compression goes on from the current state.
        if (loPhi > 0 && hiPhi > 0 && hiPhi - loPhi < 1e-7 * hiPhi) {
            if (debugNewton()) fmt::print(stderr, "relax: bracket collapsed at phi {:.8f}: dropping its upper end\n", hiPhi);
            hiPhi = -1;
            side = 0;
        }
        double next;
        if (loPhi > 0 && hiPhi > 0) {
            // secant inside the bracket (Illinois regula falsi), kept away from the ends
            next = loPhi + (po.target - loP) * (hiPhi - loPhi) / (hiP - loP);
            const double w = hiPhi - loPhi;
            next = std::clamp(next, loPhi + 0.02 * w, hiPhi - 0.02 * w);
        } else {
            // p ~ c (phi - phi_J): the slope from the last two jammed states, else the
            // mixture's c ~ 0.5; an unjammed state is compressed gently
            double slope = 0.5;
            if (prevPhi > 0 && prevP > 0 && pr > 0 && prevPhi != phi) {
                const double sec = (pr - prevP) / (phi - prevPhi);
                if (sec > 0.05 && sec < 50.0) slope = sec;
            }
            next = pr > 0.0 ? phi + (po.target - pr) / slope : phi * 1.005;
            next = std::clamp(next, phi * 0.98, phi * 1.02);
        }
        prevPhi = phi;
        prevP = pr;
        p.setPackingFraction(next);
        phi = next;
        auto r = relaxAt(phi);
        rep.iterations += r.iterations;
        rep.newtonSteps += r.newtonSteps;
        pr = r.pressure;
        ++rep.volumeSteps;
        if (debugNewton())
            fmt::print(stderr, "relax: volume step {}: phi {:.8f} -> pressure {:.6e} (bracket {:.8f} .. {:.8f})\n", step,
                       phi, pr, loPhi, hiPhi);
    }
    fillReport(rep, p, model);
    rep.stages = landed ? "fire+volume-steps+newton" : "fire+volume-steps";
    return rep;
}

// While a protocol runs, the particles are stored in the spatial order of the neighbour
// list's bins (SpatialOrder): neighbours then sit close in memory, and the force loop's
// position reads and force writes mostly hit the innermost cache (N = 16384: 6.6 -> 5.8 ns
// per listed pair). The caller's order is restored on the way out (also after an error),
// and the report is recomputed in it, so that it equals a recomputation from the result.
template <int D>
class SpatialOrder {
public:
    static constexpr Index kMinParticles = 2048;  // below, everything fits the cache anyway

    SpatialOrder(Packing<D>& p, double skin) : m_p(p) {
        if (p.size() < kMinParticles) return;
        NeighbourList<D> list(skin);
        list.build(p.cell, p.positions, p.radii);
        m_order.assign(list.order().begin(), list.order().end());
        permute(false);
    }
    ~SpatialOrder() { permute(true); }
    SpatialOrder(const SpatialOrder&) = delete;
    SpatialOrder& operator=(const SpatialOrder&) = delete;

private:
    // forward: new particle k = old particle order[k]; back: the inverse
    void permute(bool back) {
        if (m_order.empty()) return;
        const Points<D> x = m_p.positions;
        const VecX r = m_p.radii;
        for (Index k = 0; k < m_p.size(); ++k) {
            const Index o = m_order[k];
            if (back) {
                m_p.positions.col(o) = x.col(k);
                m_p.radii[o] = r[k];
            } else {
                m_p.positions.col(k) = x.col(o);
                m_p.radii[k] = r[o];
            }
        }
    }
    Packing<D>& m_p;
    std::vector<Index> m_order;
};

}  // namespace

template <int D>
RelaxReport relaxFixedCell(Packing<D>& p, const RelaxOptions& opt) {
    RelaxReport rep;
    {
        SpatialOrder<D> order(p, opt.skin);
        rep = relaxFixedCellImpl(p, opt);
    }
    PackingModel<D> model(opt.skin);
    fillReport(rep, p, model);
    return rep;
}

template <int D>
RelaxReport relaxToPressure(Packing<D>& p, const PressureOptions& po, const RelaxOptions& opt) {
    RelaxReport rep;
    {
        SpatialOrder<D> order(p, opt.skin);
        rep = relaxToPressureImpl(p, po, opt);
    }
    PackingModel<D> model(opt.skin);
    fillReport(rep, p, model);
    return rep;
}

template RelaxReport relaxFixedCell<2>(Packing<2>&, const RelaxOptions&);
template RelaxReport relaxToPressure<2>(Packing<2>&, const PressureOptions&, const RelaxOptions&);
template double maxForce<2>(const Packing<2>&, PackingState<2>*);
template int newtonPolish<2>(Packing<2>&, PackingModel<2>&, double, int);
template RelaxReport relaxFixedCell<3>(Packing<3>&, const RelaxOptions&);
template double maxForce<3>(const Packing<3>&, PackingState<3>*);

}  // namespace marginal
