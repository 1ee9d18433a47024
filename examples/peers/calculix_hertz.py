#!/usr/bin/env python3
"""Side by side in one run: CalculiX 2.20 (Debian calculix-ccx: C3D8 hexahedra, its own
node-to-surface penalty contact with Coulomb friction and its own Newton, SPOOLES) and
fretting on the same Hertz punch as examples/peers/getfem_hertz.py (whose mesh, scene
and Hertz figures this script imports): the quarter of a 1 m steel block, bottom
clamped, symmetry planes x = 0 and y = 0, the 0.1 x 0.1 m patch of its top face pressed
by a rigid sphere R = 100 m (gap 5e-3 (x^2 + y^2)) to 0.07 mm in 40 equal increments
(CalculiX cuts them back where its Newton diverges); mu = 0 and 0.3.

In CalculiX the sphere is a layer of C3D8 elements whose lower face is the paraboloid,
every node of it moved down together (a rigid indenter); its face grid halves the
patch's element, so every contact node of the block lies under one of its nodes, where
the faceted paraboloid is exact. The contact's penalty (normal and tangential, Pa/m) is
100 E / h for the patch's element size h: the penetration under the largest pressure is
then 0.09-0.17 % of the indentation. Each code runs as a child process timed end to end
(wall seconds, setup included, both on every core: CalculiX with OMP_NUM_THREADS),
alternating, best of --repeat runs. Accuracy as in getfem_hertz.py: the full-body force
P and the largest nodal pressure p_max against Hertz, and P of the two codes against
each other.

The two codes must agree: P to 0.5 % and p_max to 1 % (the exit status says whether they
do; the test command runs n = 5). Both solve the same discrete problem but for
CalculiX's penalty: its penetration, at most 0.17 % of the indentation on n = 5 (the
largest pressure over the slope), makes its P smaller; measured, they differ by
0.11-0.12 % in P and 0.16-0.24 % in p_max on n = 5, half that on n = 10.

    python3 examples/peers/calculix_hertz.py [--n 5] [--repeat 2] [--mu 0.3] [--paper]

installs calculix-ccx with apt-get when missing and builds the fretting program.
--paper adds n = 10, the paper's mesh (CalculiX takes minutes).
"""
import datetime, os, subprocess, sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from getfem_hertz import D, E, NU, P0, P_HERTZ, ROOT, STEPS, alternate, axes, cases, command_line  # noqa: E402

# How closely the two codes must agree (see above): P, and the largest nodal pressure.
TOLERANCE_P, TOLERANCE_PMAX = 0.005, 0.01


def deck(n, mu):
    """The CalculiX input deck of the punch on mesh n with friction mu."""
    x, z = axes(n)
    h = 0.1 / n
    nx, nz = len(x), len(z)
    node = lambda i, j, k: 1 + i + nx * (j + nx * k)
    lines = ["*HEADING", f"Hertz punch, n = {n}, mu = {mu} (examples/peers/calculix_hertz.py)", "*NODE, NSET=NBLOCK"]
    lines += [f"{node(i, j, k)}, {x[i]:.14g}, {x[j]:.14g}, {z[k]:.14g}" for k in range(nz) for j in range(nx) for i in range(nx)]
    # The indenter: nodes on the paraboloid over a grid of half the patch's element,
    # reaching one element beyond the patch, and a layer h above them.
    m = 2 * n + 2
    s = [0.5 * h * i for i in range(m + 1)]
    first = nx * nx * nz
    ind = lambda i, j, k: first + 1 + i + (m + 1) * (j + (m + 1) * k)
    lines.append("*NODE, NSET=NIND")
    lines += [f"{ind(i, j, k)}, {s[i]:.14g}, {s[j]:.14g}, {5e-3 * (s[i] ** 2 + s[j] ** 2) + k * h:.14g}" for k in range(2) for j in range(m + 1) for i in range(m + 1)]
    lines.append("*ELEMENT, TYPE=C3D8, ELSET=EBLOCK")
    eid, top = 0, []
    for k in range(nz - 1):
        for j in range(nx - 1):
            for i in range(nx - 1):
                eid += 1
                c = [node(i, j, k), node(i + 1, j, k), node(i + 1, j + 1, k), node(i, j + 1, k)]
                lines.append(f"{eid}, " + ", ".join(map(str, c + [v + nx * nx for v in c])))
                if k == nz - 2 and i < n and j < n:
                    top.append(eid)
    lines.append("*ELEMENT, TYPE=C3D8, ELSET=EIND")
    for j in range(m):
        for i in range(m):
            eid += 1
            c = [ind(i, j, 0), ind(i + 1, j, 0), ind(i + 1, j + 1, 0), ind(i, j + 1, 0)]
            lines.append(f"{eid}, " + ", ".join(map(str, c + [v + (m + 1) ** 2 for v in c])))

    def nset(name, ids):
        ids = list(ids)
        lines.append(f"*NSET, NSET={name}")
        lines.extend(", ".join(map(str, ids[a:a + 16])) for a in range(0, len(ids), 16))

    nset("NBASE", (node(i, j, 0) for j in range(nx) for i in range(nx)))
    nset("NXSYM", (node(0, j, k) for k in range(1, nz) for j in range(nx)))
    nset("NYSYM", (node(i, 0, k) for k in range(1, nz) for i in range(nx)))
    lines.append("*ELSET, ELSET=ECONTACT")
    lines.extend(", ".join(map(str, top[a:a + 16])) for a in range(0, len(top), 16))
    stiffness = 100 * E / h
    lines += [
        # The patch's top faces (S2: nodes 5-8): each node's share of them is its area.
        "*SURFACE, NAME=SCONTACT, TYPE=ELEMENT", "ECONTACT, S2",
        # S1 (nodes 1-4) is the indenter's lower face, its normal pointing down.
        "*SURFACE, NAME=SINDENTER, TYPE=ELEMENT", "EIND, S1",
        "*MATERIAL, NAME=STEEL", "*ELASTIC", f"{E:.6g}, {NU}",
        "*SOLID SECTION, ELSET=EBLOCK, MATERIAL=STEEL", "*SOLID SECTION, ELSET=EIND, MATERIAL=STEEL",
        "*SURFACE INTERACTION, NAME=SI", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR",
        # The tension at large clearances node-to-surface contact needs, 1 Pa (its
        # default, E / 70000, would pull on the nodes just outside the contact).
        f"{stiffness:.6g}, 1.0",
    ]
    if mu > 0:
        lines += ["*FRICTION", f"{mu}, {stiffness:.6g}"]
    lines += [
        "*CONTACT PAIR, INTERACTION=SI, TYPE=NODE TO SURFACE, SMALL SLIDING", "SCONTACT, SINDENTER",
        "*BOUNDARY", "NBASE, 1, 3", "NXSYM, 1, 1", "NYSYM, 2, 2",
        # Increments of 1/40 of the step, cut back where CalculiX's Newton diverges (with
        # fixed ones, it does at the 9th on the paper's mesh with friction).
        f"*STEP, INC={10 * STEPS}", "*STATIC, SOLVER=SPOOLES", f"{1 / STEPS:.14g}, 1.0, {1e-4 / STEPS:.14g}, {1 / STEPS:.14g}",
        "*BOUNDARY", "NIND, 1, 2, 0.0", f"NIND, 3, 3, {-D:.14g}",
        "*NODE PRINT, NSET=NIND, TOTALS=ONLY", "RF",
        "*CONTACT PRINT", "CSTR",
        "*END STEP",
    ]
    return "\n".join(lines) + "\n"


def last_results(dat):
    """The indenter's total reaction force z and the largest contact pressure, of the
    last increment printed in a .dat file."""
    force, pressures, block = None, [], None
    with open(dat) as f:
        for line in f:
            words = line.split()
            if line.lstrip().startswith("total force"):
                block = "force"
            elif line.lstrip().startswith("contact stress"):
                block, pressures = "stress", []
            elif not words:
                continue
            elif block == "force" and len(words) == 3:
                force, block = float(words[2]), None
            elif block == "stress" and len(words) == 4:
                try:
                    pressures.append(float(words[1]))
                except ValueError:
                    block = None
    return force, max(pressures, default=float("nan"))


def increments(sta):
    """The increments CalculiX converged, from its .sta file (a failed attempt's row says
    so with a U)."""
    with open(sta) as f:
        rows = [line.split() for line in f if line.split()[:1] == ["1"]]
    return sum(1 for r in rows if len(r) == 7 and not r[2].endswith("U"))


def ensure_calculix():
    if subprocess.run(["sh", "-c", "command -v ccx"], capture_output=True).returncode != 0:
        subprocess.run(["apt-get", "install", "-y", "-q", "calculix-ccx"], check=True, capture_output=True)


def compare(n, mu, repeat, tmp):
    job = os.path.join(tmp, f"hertz_{n}_{mu}")
    text = deck(n, mu)
    with open(job + ".inp", "w") as f:
        f.write(text)
    try:
        c_best, (fw, fmb, f_p, f_pmax) = alternate(n, mu, repeat, tmp, ["env", f"OMP_NUM_THREADS={os.cpu_count() or 1}", "ccx", os.path.basename(job)], cwd=tmp)
    except subprocess.CalledProcessError as e:
        sys.exit(f"n = {n}, mu = {mu}: {' '.join(e.cmd[5:])} failed (exit status {e.returncode}); the end of its output:\n{(e.stdout or '')[-2000:]}{e.stderr or ''}")
    c_force, c_pmax = last_results(job + ".dat")
    if c_force is None:
        sys.exit(f"CalculiX wrote no forces for n = {n}, mu = {mu}: see {job}.dat and its output:\n{c_best[2][-2000:]}")
    c_p = -4 * c_force
    return {
        "n": n, "mu": mu,
        "ccx_s": c_best[0], "ccx_mb": c_best[1], "ccx_increments": increments(job + ".sta"), "ccx_P_err": c_p / P_HERTZ - 1, "ccx_pmax_err": c_pmax / P0 - 1,
        "fretting_s": fw, "fretting_mb": fmb, "fretting_P_err": f_p / P_HERTZ - 1, "fretting_pmax_err": f_pmax / P0 - 1,
        "P_difference": f_p / c_p - 1, "pmax_difference": f_pmax / c_pmax - 1, "ratio": c_best[0] / fw,
    }


def main():
    a = command_line(__doc__, "CalculiX")
    ensure_calculix()
    subprocess.run(["cargo", "build", "--release", "-q", "--bin", "fretting"], cwd=ROOT, check=True)
    print(f"# {datetime.date.today()}, python3 examples/peers/calculix_hertz.py {' '.join(sys.argv[1:])}")
    print("| mesh n | mu | CalculiX s (MB, increments) | fretting s (MB) | ratio | P / P_Hertz - 1: CalculiX, fretting | p_max / p0 - 1: CalculiX, fretting | fretting / CalculiX - 1: P, p_max |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    outside = []
    for n, mu, r in cases(a, compare):
        print(f"| {n} | {mu} | {r['ccx_s']:.2f} ({r['ccx_mb']:.0f}, {r['ccx_increments']}) | {r['fretting_s']:.3f} ({r['fretting_mb']:.0f}) | {r['ratio']:.0f} | "
              f"{r['ccx_P_err']:+.2%}, {r['fretting_P_err']:+.2%} | {r['ccx_pmax_err']:+.1%}, {r['fretting_pmax_err']:+.1%} | {r['P_difference']:+.2%}, {r['pmax_difference']:+.2%} |", flush=True)
        if abs(r["P_difference"]) > TOLERANCE_P or abs(r["pmax_difference"]) > TOLERANCE_PMAX:
            outside.append(f"n = {n}, mu = {mu}")
    print(f"fretting against CalculiX (P within {TOLERANCE_P:.1%}, p_max within {TOLERANCE_PMAX:.0%}): " + (f"OUTSIDE for {', '.join(outside)}" if outside else "ok"))
    sys.exit(1 if outside else 0)


if __name__ == "__main__":
    main()
