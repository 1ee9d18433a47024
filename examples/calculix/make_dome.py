#!/usr/bin/env python3
"""Writes a CalculiX deck of a dome: a square column of 20-node hexahedra (C3D20, or
8-node C3D8 with `--element C3D8`) whose top face is a spherical cap (radius `radius`, apex at z = 0), base z = -depth
fixed, the in-plane node positions jittered (seeded, mirror-symmetric about y = 0 so
that a slide along x has no sideways force), the top face the element surface
SCONTACT (ETOP, S2). Steel, E = 210 GPa, nu = 0.3, SI units. With `--contact D`
the deck is instead CalculiX's own contact problem on the same body: a rigid flat
(a C3D8 plate whose lower face is the master surface) moved down by D onto the
dome's top nodes, node-to-surface with linear penalty `--penalty` (Pa/m), the
plate's reference-node force printed (`*NODE PRINT, NSET=NREF`).

  python3 make_dome.py [--half 2e-3] [--depth 4e-3] [--radius 2e-2] [--elements 8]
                       [--layers 4] [--jitter 0.2] [--seed 1] [--element C3D20]
                       [--out dome.inp]
                       [--contact D --penalty K --increments N]

Numbers are written with 14 significant digits (CalculiX reads at most 20 characters a
number)."""
import argparse
import math
import random

# The midside nodes of a C3D20, after its 8 corners: the corner pairs of edges 9-20.
EDGES = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
         (0, 4), (1, 5), (2, 6), (3, 7)]


def lattice(a):
    """The dome's nodes on the (2n+1)^2 (2m+1) lattice of corners and midsides: (i, j, k)
    -> (x, y, z), corners jittered in-plane, midsides halfway, the top on the cap."""
    n, m, half = a.elements, a.layers, a.half
    rng = random.Random(a.seed)
    h = 2 * half / n
    jit = {}
    for j in range(n + 1):
        for i in range(n + 1):
            if 0 < i < n and 0 < j < n and 2 * j <= n:
                jit[i, j] = (a.jitter * h * (2 * rng.random() - 1), a.jitter * h * (2 * rng.random() - 1))
    for (i, j), (dx, dy) in list(jit.items()):
        jit[i, n - j] = (dx, -dy) if 2 * j != n else (dx, 0.0)
    corner = lambda i, j: (-half + h * i + jit.get((i, j), (0, 0))[0], -half + h * j + jit.get((i, j), (0, 0))[1])

    def plane(I, J):
        """In-plane position of lattice point (I, J) of the (2n+1)^2 lattice."""
        pts = [corner(i, j) for i in {I // 2, (I + 1) // 2} for j in {J // 2, (J + 1) // 2}]
        return (sum(p[0] for p in pts) / len(pts), sum(p[1] for p in pts) / len(pts))

    top = lambda x, y: math.sqrt(a.radius ** 2 - x * x - y * y) - a.radius
    nodes = {}
    for K in range(2 * m + 1):
        for J in range(2 * n + 1):
            for I in range(2 * n + 1):
                odd = (I % 2) + (J % 2) + (K % 2)
                if odd > 1 or (odd and a.element == "C3D8"):
                    continue
                x, y = plane(I, J)
                f = K / (2 * m)
                nodes[I, J, K] = (x, y, -a.depth + f * (top(x, y) + a.depth))
    return nodes


def dome(a):
    """The deck's lines of the dome's body: nodes, elements, sets, surface, material,
    supports (no step)."""
    n, m = a.elements, a.layers
    nodes = lattice(a)
    ids = {key: k + 1 for k, key in enumerate(sorted(nodes, key=lambda t: (t[2], t[1], t[0])))}
    lines = ["*HEADING", f"Dome: {a.element}, {n} x {n} x {m}, cap radius {a.radius} m (make_dome.py)",
             "*NODE, NSET=NALL"]
    for key, nid in sorted(ids.items(), key=lambda t: t[1]):
        lines.append(f"{nid}, " + ", ".join(f"{c:.14g}" for c in nodes[key]))
    lines.append(f"*ELEMENT, TYPE={a.element}, ELSET=EALL")
    top, eid = [], 0
    for k in range(m):
        for j in range(n):
            for i in range(n):
                eid += 1
                c = [(2 * i, 2 * j, 2 * k), (2 * i + 2, 2 * j, 2 * k), (2 * i + 2, 2 * j + 2, 2 * k), (2 * i, 2 * j + 2, 2 * k)]
                c += [(p[0], p[1], p[2] + 2) for p in c]
                mid = [tuple((c[p][d] + c[q][d]) // 2 for d in range(3)) for p, q in EDGES]
                e = [ids[p] for p in c + (mid if a.element == "C3D20" else [])]
                lines.append(f"{eid}, " + ", ".join(map(str, e[:15])) + ("," if len(e) > 15 else ""))
                if len(e) > 15:
                    lines.append(", ".join(map(str, e[15:])))
                if k == m - 1:
                    top.append(eid)

    def group(kind, name, members):
        lines.append(f"*{kind}, {kind}={name}")
        members = list(members)
        for s in range(0, len(members), 16):
            lines.append(", ".join(map(str, members[s:s + 16])))

    group("NSET", "NBASE", sorted(v for key, v in ids.items() if key[2] == 0))
    group("NSET", "NTOP", sorted(v for key, v in ids.items() if key[2] == 2 * m))
    group("ELSET", "ETOP", top)
    lines += ["*SURFACE, NAME=SCONTACT, TYPE=ELEMENT", "ETOP, S2",
              "*MATERIAL, NAME=STEEL", "*ELASTIC", "210e9, 0.3", "*DENSITY", "7800",
              "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL",
              "*BOUNDARY", "NBASE, 1, 3"]
    return lines, len(ids)


def contact(a, lines, n_nodes):
    """CalculiX's own contact on the dome: a rigid C3D8 plate over the dome moved down by
    `a.contact` in `a.increments` increments."""
    w, t = 1.5 * a.half, a.half
    base = n_nodes + 1
    plate = [(-w, -w, 0.0), (w, -w, 0.0), (w, w, 0.0), (-w, w, 0.0), (-w, -w, t), (w, -w, t), (w, w, t), (-w, w, t)]
    lines.append("*NODE, NSET=NPLATE")
    lines += [f"{base + k}, " + ", ".join(f"{c:.14g}" for c in p) for k, p in enumerate(plate)]
    lines += ["*NODE, NSET=NREF", f"{base + 8}, 0, 0, {t:.14g}", "*NODE, NSET=NROT", f"{base + 9}, 0, 0, {t:.14g}",
              "*ELEMENT, TYPE=C3D8, ELSET=EPLATE", f"900001, " + ", ".join(str(base + k) for k in range(8)),
              "*SOLID SECTION, ELSET=EPLATE, MATERIAL=STEEL",
              f"*RIGID BODY, NSET=NPLATE, REF NODE={base + 8}, ROT NODE={base + 9}",
              "*SURFACE, NAME=SSLAVE, TYPE=NODE", "NTOP",
              "*SURFACE, NAME=SMASTER, TYPE=ELEMENT", "EPLATE, S1",
              "*CONTACT PAIR, INTERACTION=SI1, TYPE=NODE TO SURFACE", "SSLAVE, SMASTER",
              "*SURFACE INTERACTION, NAME=SI1",
              "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR", f"{a.penalty:.6g}",
              "*BOUNDARY", f"{base + 8}, 1, 2", f"{base + 9}, 1, 3",
              "*STEP, INC=1000", "*STATIC", f"{1.0 / a.increments:.6g}, 1.0, 1e-6, {1.0 / a.increments:.6g}",
              "*BOUNDARY", f"{base + 8}, 3, 3, {-a.contact:.14g}",
              "*NODE PRINT, NSET=NREF", "RF", "*END STEP"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--half", type=float, default=2e-3)
    ap.add_argument("--depth", type=float, default=4e-3)
    ap.add_argument("--radius", type=float, default=2e-2)
    ap.add_argument("--elements", type=int, default=8)
    ap.add_argument("--layers", type=int, default=4)
    ap.add_argument("--jitter", type=float, default=0.2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--element", choices=["C3D20", "C3D8"], default="C3D20")
    ap.add_argument("--contact", type=float, help="CalculiX's own contact: the flat's approach (m)")
    ap.add_argument("--penalty", type=float, default=1e17, help="Pa/m, with --contact")
    ap.add_argument("--increments", type=int, default=4, help="with --contact")
    ap.add_argument("--out", default="dome.inp")
    a = ap.parse_args()
    lines, n_nodes = dome(a)
    if a.contact is not None:
        contact(a, lines, n_nodes)
    with open(a.out, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
