#!/usr/bin/python3
"""FIRE benchmark, marginal versus LAMMPS (issue 2, "Benchmark"; method in docs/bench-fire.md).

From one random start (marginal pack --no-minimize) both codes minimize a bidisperse
soft-disk packing at fixed cell to max |force component| < tol with classic FIRE and the
same parameters. This driver
  1. writes the start once, as marginal text and as a LAMMPS data file (marginal export);
  2. checks that LAMMPS's nm/cut stand-in gives marginal's energy and max force at the start;
  3. runs `marginal relax` (--no-newton: FIRE alone, the default; --newton: FIRE + Newton polish) and LAMMPS
     (gran/hooke, optionally nm/cut), each as a child process timed for wall and CPU seconds;
  4. re-reads LAMMPS's final configuration with `marginal info`, so both end states are judged
     by the same code (energy, max |force component| < tol);
  5. prints a table and writes results.json next to the runs.
Only the Python standard library is used; run it with /usr/bin/python3.
"""
import argparse
import json
import os
import re
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def run_timed(cmd, cwd, env=None, log=None):
    """Run cmd; return (stdout, wall seconds, CPU seconds of the child)."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if log:
        with open(os.path.join(cwd, log), "w") as f:
            f.write(p.stdout)
            f.write(p.stderr)
    if p.returncode != 0:
        sys.exit(f"fire_bench: command failed (exit {p.returncode}): {' '.join(cmd)}\n{p.stderr.strip()[-2000:]}")
    return p.stdout, wall, cpu


def marginal_json(marginal, args, cwd, env=None, log=None):
    out, wall, cpu = run_timed([marginal] + args + ["--json"], cwd, env, log)
    return json.loads(out.strip().splitlines()[-1]), wall, cpu


def fastest(repeat, run):
    """Call run() (returning (result, wall, cpu)) repeat times; the call with the least wall time.
    The runs are deterministic (same iterations, same result), only their timing scatters."""
    best = None
    for _ in range(max(1, repeat)):
        r = run()
        if best is None or r[1] < best[1]:
            best = r
    return best


def lammps_cmd(lmp, infile, log, variables):
    cmd = [lmp, "-nocite", "-screen", "none", "-log", log, "-in", os.path.join(HERE, infile)]
    for k, v in variables.items():
        cmd += ["-var", k, str(v)]
    return cmd


def parse_lammps_log(path):
    """Minimization statistics, loop time and the RESULT line of an in.fire / in.energy log."""
    text = open(path).read()
    res = {}
    m = re.search(r"^RESULT energy (\S+) max_fx (\S+) max_fy (\S+)", text, re.M)
    if not m:
        sys.exit(f"fire_bench: {path}: no RESULT line (LAMMPS run incomplete?)")
    res["energy"] = float(m.group(1))
    res["max_force"] = max(float(m.group(2)), float(m.group(3)))
    m = re.search(r"Stopping criterion = (.*)", text)
    if m:
        res["stopping"] = m.group(1).strip()
        m = re.search(r"Iterations, force evaluations = (\d+) (\d+)", text)
        res["iterations"], res["force_evaluations"] = int(m.group(1)), int(m.group(2))
        m = re.search(r"Loop time of (\S+) on (\d+) procs for (\d+) steps", text)
        res["loop_seconds"], res["procs"] = float(m.group(1)), int(m.group(2))
        m = re.search(r"Force max component initial, final = (\S+) (\S+)", text)
        res["max_force_lammps"] = float(m.group(2))
        for sec in ("Pair", "Neigh", "Comm", "Output", "Modify"):
            m = re.search(rf"^{sec}\s*\|\s*\S+\s*\|\s*(\S+)", text, re.M)
            res[f"t_{sec.lower()}"] = float(m.group(1))
        m = re.search(r"^Other\s*\|\s*\|\s*(\S+)", text, re.M)
        res["t_other"] = float(m.group(1))
        m = re.search(r"Neighbor list builds = (\d+)", text)
        res["neighbor_builds"] = int(m.group(1))
        m = re.search(r"Dangerous builds = (\d+)", text)
        res["dangerous_builds"] = int(m.group(1))
        m = re.search(r"Ave neighs/atom = (\S+)", text)
        res["neighbours_per_atom"] = float(m.group(1))
    return res


def read_forces(dump):
    """fx, fy of a custom dump (id fx fy, sorted by id), flattened."""
    lines = open(dump).read().splitlines()
    j = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    out = []
    for l in lines[j + 1:]:
        _, fx, fy = l.split()
        out += [float(fx), float(fy)]
    return out


def dump_to_marginal(dump, radii_from, out):
    """LAMMPS custom dump (id type x y radius, sorted by id) -> FORMATS.md packing text.
    The cell line is copied from the start file (the box does not change at fixed cell)."""
    cell = None
    with open(radii_from) as f:
        for line in f:
            if line.startswith("cell"):
                cell = line.strip()
                break
    lines = open(dump).read().splitlines()
    i = lines.index("ITEM: NUMBER OF ATOMS")
    n = int(lines[i + 1])
    j = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[j].split()[2:]
    ix, iy, ir, iid = cols.index("x"), cols.index("y"), cols.index("radius"), cols.index("id")
    rows = sorted((l.split() for l in lines[j + 1:j + 1 + n]), key=lambda r: int(r[iid]))
    with open(out, "w") as f:
        f.write(f"marginal-packing 1\n# final state of a LAMMPS FIRE run ({os.path.basename(dump)})\n")
        f.write(f"dimension 2\n{cell}\nparticles {n}\n")
        for r in rows:
            f.write(f"{r[ix]} {r[iy]} {r[ir]}\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--marginal", required=True, help="path of the marginal command")
    ap.add_argument("--lmp", default="lmp", help="LAMMPS executable (default lmp)")
    ap.add_argument("--n", type=int, required=True, help="number of disks N")
    ap.add_argument("--phi", type=float, default=0.86, help="packing fraction of the start (default 0.86)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the random start (default 1)")
    ap.add_argument("--tol", type=float, default=1e-10, help="force tolerance [k d] (default 1e-10)")
    ap.add_argument("--threads", default="1",
                    help="comma list of OMP_NUM_THREADS for marginal, a trailing p adding OMP_WAIT_POLICY=passive "
                         "(e.g. 1,2,2p; default 1)")
    ap.add_argument("--variants", default="newton,no-newton",
                    help="marginal variants: comma list of newton (--newton: FIRE + Newton polish), no-newton "
                         "(classic FIRE only, the default of relax), fire2 (--fire2 --no-newton)")
    ap.add_argument("--lammps-pairs", default="hooke", help="comma list of hooke, nm (default hooke)")
    ap.add_argument("--lammps-fire", default="classic",
                    help="comma list of LAMMPS FIRE flavours: classic (as marginal's default), fire2 "
                         "(as marginal --fire2) (default classic)")
    ap.add_argument("--repeat", type=int, default=3,
                    help="timed runs per configuration, the fastest kept (default 3: the machine's timings "
                         "scatter by 20-50 %% from run to run)")
    ap.add_argument("--workdir", required=True, help="folder for the runs and results.json")
    a = ap.parse_args()

    a.marginal = os.path.abspath(a.marginal) if os.sep in a.marginal else a.marginal
    wd = os.path.abspath(a.workdir)
    os.makedirs(wd, exist_ok=True)
    res = {"n": a.n, "phi": a.phi, "seed": a.seed, "tol": a.tol, "cores": os.cpu_count(),
           "load_average_start": os.getloadavg(), "marginal": {}, "lammps": {}}

    # 1. the common start
    start, _, _ = marginal_json(a.marginal, ["pack", "--n", str(a.n), "--phi", str(a.phi), "--seed", str(a.seed),
                                             "--no-minimize", "-o", "init.txt"], wd)
    run_timed([a.marginal, "export", "init.txt", "--format", "lammps", "-o", "init.data"], wd)
    res["start"] = {"energy_marginal": start["energy"], "max_force_marginal": start["max_force"]}

    # 2. nm/cut reproduces marginal's energy at the start
    run_timed(lammps_cmd(a.lmp, "in.energy", "lmp-energy.log", {"dir": HERE, "data": "init.data"}), wd)
    e = parse_lammps_log(os.path.join(wd, "lmp-energy.log"))
    res["start"].update({"energy_lammps_nm": e["energy"], "max_force_lammps_nm": e["max_force"]})
    rel = abs(e["energy"] - start["energy"]) / abs(start["energy"])
    res["start"]["energy_rel_diff"] = rel
    fn, fh = read_forces(os.path.join(wd, "forces-nm.dump")), read_forces(os.path.join(wd, "forces-hooke.dump"))
    res["start"]["max_force_diff_nm_hooke"] = max(abs(a - b) for a, b in zip(fn, fh))
    if len(fn) != 2 * a.n or res["start"]["max_force_diff_nm_hooke"] > 1e-12 * start["max_force"]:
        sys.exit(f"fire_bench: gran/hooke and nm/cut forces differ at the start by "
                 f"{res['start']['max_force_diff_nm_hooke']:.3e}")
    if rel > 1e-12 or abs(e["max_force"] - start["max_force"]) > 1e-12 * start["max_force"]:
        sys.exit(f"fire_bench: LAMMPS nm/cut disagrees with marginal at the start: energy {e['energy']!r} vs "
                 f"{start['energy']!r}, max force {e['max_force']!r} vs {start['max_force']!r}")

    # 3a. marginal
    for spec in filter(None, a.threads.split(",")):
        # "2p": 2 threads with OMP_WAIT_POLICY=passive (threads sleep at barriers instead of spinning)
        threads = spec.rstrip("p")
        env = dict(os.environ, OMP_NUM_THREADS=threads)
        if spec.endswith("p"):
            env["OMP_WAIT_POLICY"] = "passive"
        for variant in filter(None, a.variants.split(",")):
            tag = f"{variant}-t{spec}"
            extra = {"newton": ["--newton"], "no-newton": ["--no-newton"], "fire2": ["--fire2", "--no-newton"]}[variant]
            j, wall, cpu = fastest(a.repeat, lambda: marginal_json(
                a.marginal, ["relax", "init.txt", "-o", f"marginal-{tag}.h5", "--tol", str(a.tol)] + extra, wd, env,
                f"marginal-{tag}.log"))
            chk, _, _ = marginal_json(a.marginal, ["info", f"marginal-{tag}.h5"], wd)
            res["marginal"][tag] = {
                "threads": int(threads), "variant": variant, "iterations": j["iterations"],
                "newton_steps": j.get("newton_steps", 0), "seconds": j["seconds"], "wall": wall, "cpu": cpu,
                "energy": chk["energy"], "max_force": chk["max_force"], "z": chk["z"],
                "n_rattlers": chk["n_rattlers"], "stages": j.get("stages", "")}

    # 3b. LAMMPS, 4. its final state judged by marginal
    # tmax = dt_max / dt0: marginal's dt_max = 0.5 (docs/theory-minimization.md), dt0 = 0.1
    flavours = {"classic": {"hsb": "no", "idelay": "no", "tmin": 0.0, "vdfmax": 0, "delay": 6, "tmax": 5.0},
                "fire2": {"hsb": "yes", "idelay": "yes", "tmin": 0.02, "vdfmax": 2000, "delay": 5, "tmax": 5.0}}
    for flavour in filter(None, a.lammps_fire.split(",")):
        for pair in filter(None, a.lammps_pairs.split(",")):
            tag = pair if flavour == "classic" else f"{pair}-{flavour}"
            log = f"lmp-{tag}.log"
            _, wall, cpu = fastest(a.repeat, lambda: run_timed(lammps_cmd(a.lmp, "in.fire", log, dict({
                "dir": HERE, "data": "init.data", "pair": pair, "ftol": a.tol, "dump": f"lmp-{tag}.dump"},
                **flavours[flavour])), wd))
            r = parse_lammps_log(os.path.join(wd, log))
            dump_to_marginal(os.path.join(wd, f"lmp-{tag}.dump"), os.path.join(wd, "init.txt"),
                             os.path.join(wd, f"lmp-{tag}-final.txt"))
            chk, _, _ = marginal_json(a.marginal, ["info", f"lmp-{tag}-final.txt"], wd)
            r.update({"wall": wall, "cpu": cpu, "energy_marginal": chk["energy"],
                      "max_force_marginal": chk["max_force"], "z": chk["z"], "n_rattlers": chk["n_rattlers"],
                      "flavour": flavour, "pair": pair})
            res["lammps"][tag] = r

    res["repeat"] = a.repeat
    res["load_average_end"] = os.getloadavg()
    with open(os.path.join(wd, "results.json"), "w") as f:
        json.dump(res, f, indent=1)
    report([res], a.tol)


# Bytes that one FIRE step must move per particle (docs/bench-fire.md, "Bandwidth bound"):
#  lean:    a fused step that reads and writes x, v, f once (6 x 16 B), reads the radius (8 B) and
#           a half neighbour list of 4-byte indices (LAMMPS's neighbours per atom);
#  marginal: the passes of the current code counted from Fire.hpp / PackingModel.hpp (~33
#           passes over 2-vectors of doubles, with a full list of 8-byte indices).
LEAN_BYTES = 6 * 16 + 8
MARGINAL_BYTES = 524


def read_bandwidth(path):
    """bandwidth.cpp's table: [(working set bytes, GB/s)]."""
    rows = []
    for line in open(path):
        if line.strip() and not line.startswith("#"):
            b, g = line.split()
            rows.append((int(b), float(g)))
    return rows


def bound_us(bytes_per_step, bw):
    """Time to stream bytes_per_step at the bandwidth of the smallest probed working set holding it."""
    fit = [g for b, g in bw if b >= bytes_per_step] or [bw[-1][1]]
    return bytes_per_step / (fit[0] * 1e9) * 1e6


def report(results, tol, bw=None):
    """The table: one block per N; ratios against the fastest LAMMPS pair style."""
    for res in results:
        n = res["n"]
        print(f"\nN = {n}, phi = {res['phi']}, seed {res['seed']}, tol {res['tol']:g}; machine {res['cores']} cores, "
              f"load average {res['load_average_start'][0]:.1f} -> {res['load_average_end'][0]:.1f}; "
              f"times: the fastest of {res.get('repeat', 1)} runs each")
        s = res["start"]
        print(f"  start energy: marginal {s['energy_marginal']:.15g}, LAMMPS nm/cut {s['energy_lammps_nm']:.15g} "
              f"(rel. diff {s['energy_rel_diff']:.1e}); max |F| {s['max_force_marginal']:.15g} vs "
              f"{s['max_force_lammps_nm']:.15g}" + (f"; forces nm/cut vs gran/hooke differ by at most "
                                                   f"{s['max_force_diff_nm_hooke']:.1e}"
                                                   if "max_force_diff_nm_hooke" in s else ""))
        hdr = (f"  {'run':<24}{'cores':>6}{'iter':>8}{'f-evals':>8}{'loop s':>9}{'wall s':>9}{'cpu s':>9}"
               f"{'cpu us/it':>10}{'energy':>17}{'max|F|':>12}  ok")
        print(hdr)
        print("  " + "-" * (len(hdr) - 2))
        rows = []
        for tag, m in res["marginal"].items():
            steps = m["iterations"] + m["newton_steps"]
            rows.append((f"marginal {tag}", m["threads"], m["iterations"], steps, m["seconds"], m["wall"], m["cpu"],
                         m["cpu"] / max(1, steps) * 1e6, m["energy"], m["max_force"]))
        for pair, r in res["lammps"].items():
            rows.append((f"LAMMPS fire {pair}", r["procs"], r["iterations"], r["force_evaluations"], r["loop_seconds"],
                         r["wall"], r["cpu"], r["cpu"] / max(1, r["iterations"]) * 1e6, r["energy_marginal"],
                         r["max_force_marginal"]))
        for row in rows:
            ok = "yes" if row[9] < tol else "NO"
            print(f"  {row[0]:<24}{row[1]:>6}{row[2]:>8}{row[3]:>8}{row[4]:>9.2f}{row[5]:>9.2f}{row[6]:>9.2f}"
                  f"{row[7]:>10.1f}{row[8]:>17.11g}{row[9]:>12.4e}  {ok}")
        print("  (loop s: the minimization's own wall clock; wall/cpu s: the whole process; f-evals: LAMMPS "
              "evaluates forces once more after every velocity reset)")
        if bw:
            hooke = res["lammps"].get("hooke")
            nb = 4 * (hooke["neighbours_per_atom"] if hooke and "neighbours_per_atom" in hooke else 2.8)
            lean, cur = (LEAN_BYTES + nb) * n, MARGINAL_BYTES * n
            print(f"  bandwidth bound per FIRE step: lean step {lean / 1e6:.2f} MB -> {bound_us(lean, bw):.1f} us; "
                  f"marginal's current passes {cur / 1e6:.2f} MB -> {bound_us(cur, bw):.1f} us "
                  f"(bandwidths of bandwidth.cpp: " + ", ".join(f"{b >> 10} KiB {g:.0f} GB/s" for b, g in bw) + ")")
        for tag, m in res["marginal"].items():
            flavour = "fire2" if m.get("variant") == "fire2" else "classic"
            same = {k: r for k, r in res["lammps"].items() if r.get("flavour", "classic") == flavour}
            if not same:
                continue
            bk, b = min(same.items(), key=lambda kv: kv[1]["cpu"])  # the faster pair style
            print(f"  speed-up marginal {tag} ({m['threads']} core(s)) vs LAMMPS {bk} ({b['procs']} core): "
                  f"wall {b['wall'] / m['wall']:.2f}x, cpu {b['cpu'] / m['cpu']:.2f}x; "
                  f"cpu per iteration {b['cpu'] / b['iterations'] * 1e6:.0f} vs "
                  f"{m['cpu'] / max(1, m['iterations']) * 1e6:.0f} us; "
                  f"iterations {b['iterations']} vs {m['iterations']}")

def stats(results):
    """Iteration counts and per-iteration CPU cost over an ensemble of starts (seeds): FIRE's
    iteration count from a random start scatters widely from seed to seed, so one seed cannot
    tell whether two FIRE implementations need different numbers of iterations."""
    runs = {}
    for res in results:
        for tag, m in res["marginal"].items():
            runs.setdefault(f"marginal {tag}", []).append((m["iterations"], m["cpu"] / max(1, m["iterations"])))
        for tag, r in res["lammps"].items():
            runs.setdefault(f"LAMMPS fire {tag}", []).append((r["iterations"], r["cpu"] / max(1, r["iterations"])))
    ns = sorted({res["n"] for res in results})
    print(f"\nensemble: N = {ns}, {len(results)} starts (seeds {sorted(res['seed'] for res in results)})")
    print(f"  {'run':<26}{'iter mean':>11}{'+- s.e.':>9}{'median':>9}{'min':>8}{'max':>8}{'cpu us/it':>11}")
    for tag, v in runs.items():
        it = [x[0] for x in v]
        mean = sum(it) / len(it)
        se = (sum((x - mean) ** 2 for x in it) / (len(it) - 1) / len(it)) ** 0.5 if len(it) > 1 else float("nan")
        med = sorted(it)[len(it) // 2] if len(it) % 2 else 0.5 * sum(sorted(it)[len(it) // 2 - 1:len(it) // 2 + 1])
        cost = sum(x[1] for x in v) / len(v) * 1e6
        print(f"  {tag:<26}{mean:>11.0f}{se:>9.0f}{med:>9.0f}{min(it):>8}{max(it):>8}{cost:>11.1f}")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "stats":
        stats([json.load(open(p)) for p in sys.argv[2:]])
    elif len(sys.argv) > 1 and sys.argv[1] == "report":
        args = sys.argv[2:]
        bw = None
        if len(args) >= 2 and args[0] == "--bandwidth":
            bw, args = read_bandwidth(args[1]), args[2:]
        rs = [json.load(open(p)) for p in args]
        report(rs, rs[0]["tol"] if rs else 1e-10, bw)
    else:
        main()
