#!/usr/bin/env python3
"""Side by side in one run: GetFEM 5.4 (Debian python3-getfem: Q1 hexahedra, its own
integral Alart-Curnier contact-with-rigid-obstacle brick with Coulomb friction and its
own semi-smooth Newton with MUMPS) and fretting (the paper's augmented Lagrangian on
the condensed surface) on the same Hertz punch: the quarter of a 1 m steel block
(E = 210 GPa, nu = 0.3), bottom clamped, symmetry planes x = 0 and y = 0, the
0.1 x 0.1 m patch of its top face pressed by a rigid sphere R = 100 m (gap
5e-3 (x^2 + y^2)) to 0.07 mm in 40 increments; mu = 0 and 0.3.

The mesh is the same for both: n uniform elements on the patch, n graded ones (first
size 0.1/n) out to 1 m in x and y, 2n graded ones (last size 0.1/n) down the depth;
n = 10 is the paper's mesh. Each code runs as a child process timed end to end
(wall seconds, setup included), alternating, best of --repeat runs. Accuracy: the
full-body force P and the largest pressure p_max against Hertz (the finite 1 m block
and the mesh make both codes differ from Hertz by the same few per cent; what counts
is that they agree with each other).

    python3 examples/peers/getfem_hertz.py [--n 5] [--repeat 2] [--mu 0.3] [--paper]

installs python3-getfem with apt-get when missing (Debian's python3 runs GetFEM) and
builds nothing: run `cargo build --release` first. GetFEM on the paper's mesh takes
minutes; --paper adds it.
"""
import argparse, csv, datetime, json, math, os, subprocess, sys, tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# Where cargo puts the program: target/release, or $FRETTING_BUILD under .ci/portable.sh.
FRETTING = os.path.join(os.environ.get("FRETTING_BUILD", os.path.join(ROOT, "target", "release")), "fretting")
E, NU, R, D, STEPS = 210e9, 0.3, 100.0, 7e-5, 40
ES = E / (1 - NU * NU)
P_HERTZ = 4 / 3 * ES * math.sqrt(R) * D ** 1.5
P0 = 2 * ES * math.sqrt(R * D) / (math.pi * R)

# The GetFEM model, run by Debian's python3 in a child process: argv n, mu; prints JSON.
GETFEM = r'''
import sys, json, time, numpy as np, getfem as gf
n, mu = int(sys.argv[1]), float(sys.argv[2])
xs, zs = json.loads(sys.argv[3]), json.loads(sys.argv[4])
E, nu, D, STEPS = %r, %r, %r, %r
t0 = time.perf_counter()
gf.util_trace_level(0)
# Stresses in units of E: the residual GetFEM tests is an absolute l1 norm.
lam, mu_l = nu / ((1 + nu) * (1 - 2 * nu)), 1 / (2 * (1 + nu))
m = gf.Mesh("cartesian", np.array(xs), np.array(xs), np.array(zs) + 1.0)
eps = 1e-9
CONTACT, BOTTOM = 1, 2
m.set_region(CONTACT, m.outer_faces_in_box([-eps, -eps, 1 - eps], [0.1 + eps, 0.1 + eps, 1 + eps]))
m.set_region(BOTTOM, m.outer_faces_in_box([-eps, -eps, -eps], [1 + eps, 1 + eps, eps]))
mfu = gf.MeshFem(m, 3)
mfu.set_classical_fem(1)
mfobs = gf.MeshFem(m, 1)
mfobs.set_classical_fem(2)
mim = gf.MeshIm(m, gf.Integ("IM_GAUSS_PARALLELEPIPED(3,3)"))
mim_c = gf.MeshIm(m, gf.Integ("IM_GAUSS_PARALLELEPIPED(3,5)"))
md = gf.Model("real")
md.add_fem_variable("u", mfu)
md.add_initialized_data("lambda_l", [lam])
md.add_initialized_data("mu_l", [mu_l])
md.add_isotropic_linearized_elasticity_brick(mim, "u", "lambda_l", "mu_l")
md.add_Dirichlet_condition_with_simplification("u", BOTTOM)
# Symmetry planes: u_x = 0 on x = 0, u_y = 0 on y = 0, by multipliers.
nodes = mfu.basic_dof_nodes()
dofs = np.arange(mfu.nbdof())
above = nodes[2] > eps
sym = np.concatenate([dofs[(dofs %% 3 == 0) & (np.abs(nodes[0]) < eps) & above], dofs[(dofs %% 3 == 1) & (np.abs(nodes[1]) < eps) & above]])
B = gf.Spmat("empty", len(sym), mfu.nbdof())
for i, d in enumerate(sym):
    B[i, int(d)] = 1.0
md.add_variable("mult_sym", len(sym))
md.add_constraint_with_multipliers("u", "mult_sym", B, np.zeros(len(sym)))
P = mfobs.basic_dof_nodes()
obstacle = 1.0 + 5e-3 * (P[0] ** 2 + P[1] ** 2) - P[2]
md.add_initialized_fem_data("obstacle", mfobs, obstacle)
md.add_initialized_data("r", [10.0 * n])           # E / h in units of E
md.add_initialized_data("friction_coeff", [mu])
md.add_initialized_fem_data("u_prev", mfu, np.zeros(mfu.nbdof()))
ml0 = gf.MeshFem(m, 3 if mu > 0 else 1)
ml0.set_classical_fem(1)
ldof = np.sort(ml0.basic_dof_on_region(CONTACT))
if mu > 0:
    # The friction traction normal to a symmetry plane vanishes on it.
    ln = ml0.basic_dof_nodes(ldof)
    keep = ~(((ldof %% 3 == 0) & (np.abs(ln[0]) < eps)) | ((ldof %% 3 == 1) & (np.abs(ln[1]) < eps)))
    ldof = ldof[keep]
mfl = gf.MeshFem("partial", ml0, ldof)
md.add_fem_variable("lambda", mfl)
if mu > 0:
    md.add_initialized_data("alpha", [1.0])
    md.add_integral_contact_with_rigid_obstacle_brick(mim_c, "u", "lambda", "obstacle", "r", "friction_coeff", CONTACT, 1, "alpha", "u_prev")
else:
    md.add_integral_contact_with_rigid_obstacle_brick(mim_c, "u", "lambda", "obstacle", "r", CONTACT, 1)
setup = time.perf_counter() - t0
iterations = 0
for k in range(1, STEPS + 1):
    md.set_variable("obstacle", obstacle - D * k / STEPS)
    out = md.solve("max_res", 1e-6 * D * 0.01, "max_iter", 100, "lsearch", "default", "lsolver", "mumps")
    iterations += int(out[0]) if isinstance(out, (tuple, list)) else int(out)
    if mu > 0:
        md.set_variable("u_prev", md.variable("u"))
force = gf.asm_generic(mim_c, 0, "lambda(3)" if mu > 0 else "lambda", CONTACT, md)
lam_all = np.asarray(mfl.extension_matrix().mult(md.variable("lambda"))).ravel()
normal = lam_all[2::3] if mu > 0 else lam_all
print(json.dumps({"setup_s": setup, "solve_s": time.perf_counter() - t0 - setup, "iterations": iterations,
                  "P_full": -4 * float(force) * E, "p_max": float(-normal.min()) * E, "dofs": int(mfu.nbdof())}))
''' % (E, NU, D, STEPS)


def geometric(first, count, length):
    """count sizes first * q^k summing to length (q by bisection)."""
    lo, hi = (1 + 1e-12, 10.0) if first * count < length else (1e-6, 1 - 1e-12)
    total = lambda q: first * (q ** count - 1) / (q - 1)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if total(mid) < length else (lo, mid)
    q = 0.5 * (lo + hi)
    return [first * q ** k for k in range(count)]


def axes(n):
    """The in-plane axis [0, 1] and the depth axis [-1, 0] of both models."""
    h = 0.1 / n
    x = [0.1 * k / n for k in range(n + 1)]
    for s in geometric(h, n, 0.9):
        x.append(x[-1] + s)
    x[-1] = 1.0
    z = [0.0]
    for s in geometric(h, 2 * n, 1.0):
        z.append(z[-1] - s)
    z[-1] = -1.0
    return x, sorted(z)


def scene(n, mu):
    h = 0.1 / n
    return f'''title = "Hertz punch, n = {n}, mu = {mu} (GetFEM comparison)"
[body]
young = {E}
poisson = {NU}
mesh.x = {{ from = 0.0, segments = [{{ to = 0.1, elements = {n} }}, {{ to = 1.0, elements = {n}, first = {h} }}] }}
mesh.y = {{ from = 0.0, segments = [{{ to = 0.1, elements = {n} }}, {{ to = 1.0, elements = {n}, first = {h} }}] }}
mesh.z = {{ from = -1.0, segments = [{{ to = 0.0, elements = {2 * n}, last = {h} }}] }}
supports = [{{ face = "zmin", kind = "fixed" }}, {{ face = "xmin", kind = "symmetry" }}, {{ face = "ymin", kind = "symmetry" }}]
[contact]
face = "zmax"
region = [[0.0, 0.1], [0.0, 0.1]]
profile = {{ kind = "paraboloid", c = 5e-3 }}
mu = {mu}
[[program]]
kind = "ramp"
increments = {STEPS}
indentation = {D}
'''


def timed(cmd, cwd=None):
    """Runs cmd under /usr/bin/time; returns (wall s, peak MB, stdout)."""
    with tempfile.NamedTemporaryFile("r", suffix=".time") as f:
        out = subprocess.run(["/usr/bin/time", "-f", "%e %M", "-o", f.name] + cmd, check=True, capture_output=True, text=True, cwd=cwd)
        wall, kb = f.read().split()[-2:]
    return float(wall), int(kb) / 1024, out.stdout


def ensure_getfem():
    if subprocess.run(["/usr/bin/python3", "-c", "import getfem"], capture_output=True).returncode != 0:
        subprocess.run(["apt-get", "install", "-y", "-q", "python3-getfem"], check=True, capture_output=True)


def compare(n, mu, repeat, tmp):
    x, z = axes(n)
    script = os.path.join(tmp, "getfem_model.py")
    with open(script, "w") as f:
        f.write(GETFEM)
    g_best, (fw, fmb, f_p, f_pmax) = alternate(n, mu, repeat, tmp, ["/usr/bin/python3", script, str(n), str(mu), json.dumps(x), json.dumps(z)])
    gj = json.loads(g_best[2])
    return {
        "n": n, "mu": mu, "dofs": gj["dofs"],
        "getfem_s": g_best[0], "getfem_mb": g_best[1], "getfem_newton": gj["iterations"], "getfem_P_err": gj["P_full"] / P_HERTZ - 1, "getfem_pmax_err": gj["p_max"] / P0 - 1,
        "fretting_s": fw, "fretting_mb": fmb, "fretting_P_err": f_p / P_HERTZ - 1, "fretting_pmax_err": f_pmax / P0 - 1,
        "P_difference": f_p / gj["P_full"] - 1, "ratio": g_best[0] / fw,
    }


def alternate(n, mu, repeat, tmp, peer, cwd=None):
    """The peer's command `peer` (run in `cwd`) and fretting on the punch of mesh n and
    friction mu, alternating, `repeat` times: the peer's best (wall s, MB, its output) and
    fretting's (wall s, MB, full-body force P, largest pressure; the scene models a
    quarter)."""
    path = os.path.join(tmp, f"hertz_{n}_{mu}.toml")
    with open(path, "w") as f:
        f.write(scene(n, mu))
    p_best = f_best = None
    for k in range(repeat):
        p = timed(peer, cwd=cwd)
        out = os.path.join(tmp, f"out_{n}_{mu}_{k}")
        f = timed([FRETTING, "run", path, "--out", out, "--quiet"])
        p_best = p if p_best is None or p[0] < p_best[0] else p_best
        f_best = (f, out) if f_best is None or f[0] < f_best[0][0] else f_best
    (fw, fmb, _), out = f_best
    last = list(csv.DictReader(open(os.path.join(out, "history.csv"))))[-1]
    return p_best, (fw, fmb, 4 * float(last["normal_force_N"]), float(last["max_pressure_Pa"]))


def command_line(doc, peer):
    """The options of the punch's side-by-side scripts; `peer` names the other code."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=5, help="elements per side of the patch (10: the paper's mesh)")
    ap.add_argument("--mu", type=float, action="append", help="friction coefficients (default 0 and 0.3)")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--paper", action="store_true", help=f"also n = 10, the paper's mesh ({peer} takes minutes)")
    return ap.parse_args()


def cases(a, compare):
    """(n, mu, compare(n, mu, repeat, tmp)) for each mesh and friction of the command line
    `a`, in one temporary directory."""
    with tempfile.TemporaryDirectory() as tmp:
        for n in [a.n] + ([10] if a.paper and a.n != 10 else []):
            for mu in a.mu or [0.0, 0.3]:
                yield n, mu, compare(n, mu, a.repeat, tmp)


def main():
    a = command_line(__doc__, "GetFEM")
    if not os.path.exists(FRETTING):
        sys.exit("build fretting first: cargo build --release")
    ensure_getfem()
    print(f"# {datetime.date.today()}, python3 examples/peers/getfem_hertz.py {' '.join(sys.argv[1:])}")
    print("| mesh n | DOFs | mu | GetFEM s (MB, Newton it.) | fretting s (MB) | ratio | P / P_Hertz - 1: GetFEM, fretting | p_max / p0 - 1: GetFEM, fretting | P fretting / P GetFEM - 1 |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n, mu, r in cases(a, compare):
        print(f"| {n} | {r['dofs']} | {mu} | {r['getfem_s']:.2f} ({r['getfem_mb']:.0f}, {r['getfem_newton']}) | {r['fretting_s']:.3f} ({r['fretting_mb']:.0f}) | {r['ratio']:.0f} | "
              f"{r['getfem_P_err']:+.2%}, {r['fretting_P_err']:+.2%} | {r['getfem_pmax_err']:+.1%}, {r['fretting_pmax_err']:+.1%} | {r['P_difference']:+.2%} |", flush=True)


if __name__ == "__main__":
    main()
