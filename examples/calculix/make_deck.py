#!/usr/bin/env python3
"""Writes the CalculiX input deck of the Hertz-type quarter block (C3D8, base fixed,
symmetry planes x = 0 and y = 0, a refined 0.1 x 0.1 m contact patch at the corner of
the top face z = 0): the grid of the paper's punch body (Sect. 5.1, Fig. 1),
`patch` x `patch` uniform elements on the patch, `outer` elements grading out to
`size` along x and y, `depth` elements grading from the patch's element size at z = 0
down to z = -size. Steel, E = 210 GPa, nu = 0.3 (SI units).

  python3 make_deck.py [--size 1.0] [--patch 10] [--outer 6] [--depth 12] [--out hertz_block.inp]

The committed hertz_block.inp is `python3 make_deck.py` (the defaults). Numbers are
written with 14 significant digits: CalculiX reads at most 20 characters a number. The deck's one
step is *FREQUENCY, SOLVER=MATRIXSTORAGE: CalculiX 2.20 writes the stiffness K of the
free DOFs to job.sti and the DOF map to job.dof, and stops.
The sets the readers use: NCONTACT (the contact nodes), ECONTACT (the top-layer
elements over the patch, whose face S2 (nodes 5-8) is the contact surface)."""
import argparse


def geometric(a, b, n, first):
    """n intervals on [a, b] growing geometrically from `first` (ratio by bisection)."""
    length = b - a
    total = lambda q: first * n if abs(q - 1.0) < 1e-12 else first * (q ** n - 1.0) / (q - 1.0)
    lo, hi = 1e-6, 10.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if total(mid) < length:
            lo = mid
        else:
            hi = mid
    q = 0.5 * (lo + hi)
    out, x, h = [a], a, first
    for _ in range(n):
        x += h
        h *= q
        out.append(x)
    out[-1] = b
    return out


def axes(size, patch, outer, depth):
    lateral = [0.1 * i / patch for i in range(patch + 1)] + geometric(0.1, size, outer, 0.1 / patch)[1:]
    z = [0.0 - d for d in reversed(geometric(0.0, size, depth, 0.1 / patch))]
    return lateral, lateral, z


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=float, default=1.0)
    ap.add_argument("--patch", type=int, default=10)
    ap.add_argument("--outer", type=int, default=6)
    ap.add_argument("--depth", type=int, default=12)
    ap.add_argument("--out", default="hertz_block.inp")
    a = ap.parse_args()
    x, y, z = axes(a.size, a.patch, a.outer, a.depth)
    nx, ny, nz = len(x), len(y), len(z)
    node = lambda i, j, k: 1 + i + nx * (j + ny * k)
    lines = ["*HEADING", f"Hertz-type quarter block: {a.size} m, patch {a.patch}, outer {a.outer}, depth {a.depth} (make_deck.py)",
             "*NODE, NSET=NALL"]
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                lines.append(f"{node(i, j, k)}, {x[i]:.14g}, {y[j]:.14g}, {z[k]:.14g}")
    lines.append("*ELEMENT, TYPE=C3D8, ELSET=EALL")
    top = []
    eid = 0
    for k in range(nz - 1):
        for j in range(ny - 1):
            for i in range(nx - 1):
                eid += 1
                n = [node(i, j, k), node(i + 1, j, k), node(i + 1, j + 1, k), node(i, j + 1, k),
                     node(i, j, k + 1), node(i + 1, j, k + 1), node(i + 1, j + 1, k + 1), node(i, j + 1, k + 1)]
                lines.append(f"{eid}, " + ", ".join(map(str, n)))
                if k == nz - 2 and i < a.patch and j < a.patch:
                    top.append(eid)

    def nset(name, ids):
        lines.append(f"*NSET, NSET={name}")
        ids = list(ids)
        for s in range(0, len(ids), 16):
            lines.append(", ".join(map(str, ids[s:s + 16])))

    nset("NBASE", (node(i, j, 0) for j in range(ny) for i in range(nx)))
    nset("NXSYM", (node(0, j, k) for k in range(nz) for j in range(ny)))
    nset("NYSYM", (node(i, 0, k) for k in range(nz) for i in range(nx)))
    nset("NCONTACT", (node(i, j, nz - 1) for j in range(a.patch + 1) for i in range(a.patch + 1)))
    lines.append("*ELSET, ELSET=ECONTACT")
    for s in range(0, len(top), 16):
        lines.append(", ".join(map(str, top[s:s + 16])))
    lines += ["*SURFACE, NAME=SCONTACT, TYPE=ELEMENT", "ECONTACT, S2",
              "*MATERIAL, NAME=STEEL", "*ELASTIC", "210e9, 0.3", "*DENSITY", "7800",
              "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL",
              "*BOUNDARY", "NBASE, 1, 3", "NXSYM, 1, 1", "NYSYM, 2, 2",
              "*STEP", "*FREQUENCY, SOLVER=MATRIXSTORAGE", "*END STEP"]
    with open(a.out, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
