#!/usr/bin/env python3
"""Side by side in one run: Tamaas 2.9 (periodic FFT boundary elements, Polonsky-Keer
constrained conjugate gradient, frictionless) and fretting (true half-space on the
symmetric quarter, FFT operator, Newton-Krylov) on the same frictionless Hertz problem:
a rigid sphere R = 100 m pressed 0.07 mm into steel (E = 210 GPa, nu = 0.3), in one
increment. Accuracy is the error of the largest pressure against Hertz; each run is a
child process timed with /usr/bin/time (wall seconds, peak resident memory).

Tamaas is periodic: the images of the contact raise its pressure, so it gets periods
L = 0.5, 1, 2 m (a = 84 mm) on grids up to 1024^2; fretting gets quarter grids of a
0.1 m patch. At equal (or better) accuracy the script reports the time and memory
ratios.

    python3 examples/peers/tamaas_hertz.py [--quick]    (installs tamaas into target/peers-venv)
"""
import csv, json, math, os, subprocess, sys, tempfile, datetime

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
VENV = os.path.join(ROOT, "target", "peers-venv")
# Where cargo puts the program: target/release, or $FRETTING_BUILD under .ci/portable.sh.
FRETTING = os.path.join(os.environ.get("FRETTING_BUILD", os.path.join(ROOT, "target", "release")), "fretting")
E, NU, R, D = 210e9, 0.3, 100.0, 7e-5
ES = E / (1 - NU * NU)
P_HERTZ = 4 / 3 * ES * math.sqrt(R) * D ** 1.5
P0 = 2 * ES * math.sqrt(R * D) / (math.pi * R)

TAMAAS = r'''
import sys, time, json, numpy as np, tamaas as tm
L, N = float(sys.argv[1]), int(sys.argv[2])
E, nu, R, P, p0 = %r, %r, %r, %r, %r
model = tm.ModelFactory.createModel(tm.model_type.basic_2d, [L, L], [N, N])
model.E, model.nu = E, nu
x = np.arange(N) * L / N - L / 2
X, Y = np.meshgrid(x, x, indexing="ij")
surface = -(X ** 2 + Y ** 2) / (2 * R)
t = time.perf_counter()
solver = tm.PolonskyKeerRey(model, surface, 1e-12, tm.PolonskyKeerRey.pressure, tm.PolonskyKeerRey.pressure)
solver.solve(P / L ** 2)
print(json.dumps({"solve_s": time.perf_counter() - t, "pmax_error": float(np.max(model.traction)) / p0 - 1}))
''' % (E, NU, R, P_HERTZ, P0)


def timed(cmd):
    """Runs cmd under /usr/bin/time; returns (wall s, peak MB, stdout)."""
    with tempfile.NamedTemporaryFile("r", suffix=".time") as f:
        out = subprocess.run(["/usr/bin/time", "-f", "%e %M", "-o", f.name] + cmd, check=True, capture_output=True, text=True)
        wall, kb = f.read().split()[-2:]
    return float(wall), int(kb) / 1024, out.stdout


def ensure_tamaas():
    py = os.path.join(VENV, "bin", "python")
    ok = os.path.exists(py) and subprocess.run([py, "-c", "import tamaas; assert tamaas.__version__ == '2.9.0'"], capture_output=True).returncode == 0
    if not ok:
        subprocess.run([sys.executable, "-m", "venv", VENV], check=True)
        subprocess.run([os.path.join(VENV, "bin", "pip"), "install", "-q", "tamaas==2.9.0", "numpy"], check=True)
    return py


def fretting(n, tmp):
    scene = os.path.join(tmp, f"hertz_{n}.toml")
    with open(scene, "w") as f:
        f.write(f'''title = "Hertz, quarter {n} x {n}"
[body]
model = "half-space"
young = {E}
poisson = {NU}
symmetry = ["xmin", "ymin"]
[contact]
region = [[0.0, 0.1], [0.0, 0.1]]
elements = [{n}, {n}]
profile = {{ kind = "sphere", radius = {R} }}
mu = 0.0
[[program]]
kind = "ramp"
increments = 1
indentation = {D}
''')
    out = os.path.join(tmp, f"out_{n}")
    wall, mb, _ = timed([FRETTING, "run", scene, "--out", out, "--quiet"])
    rows = list(csv.DictReader(open(os.path.join(out, "history.csv"))))
    return wall, mb, float(rows[-1]["max_pressure_Pa"]) / P0 - 1


def main():
    quick = "--quick" in sys.argv
    subprocess.run(["cargo", "build", "--release", "-q", "--bin", "fretting"], cwd=ROOT, check=True)
    py = ensure_tamaas()
    grids = [32, 64] if quick else [32, 64, 128, 256]
    periods = [(0.5, 128), (1.0, 256)] if quick else [(0.5, 128), (0.5, 256), (1.0, 256), (1.0, 512), (2.0, 512), (2.0, 1024)]
    ours, theirs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for n in grids:
            wall, mb, err = fretting(n, tmp)
            ours.append({"grid": f"{n}x{n} quarter", "h_mm": 100 / n, "wall_s": wall, "peak_mb": mb, "pmax_error": err})
            print(f"fretting {n}x{n} quarter (h = {100 / n:.2f} mm): {wall:.2f} s, {mb:.0f} MB, p_max error {err:+.2e}", flush=True)
        for L, N in periods:
            wall, mb, out = timed([py, "-c", TAMAAS, str(L), str(N)])
            r = json.loads(out.strip().splitlines()[-1])
            theirs.append({"grid": f"{N}x{N} period {L} m", "h_mm": 1000 * L / N, "wall_s": wall, "solve_s": r["solve_s"], "peak_mb": mb, "pmax_error": r["pmax_error"]})
            print(f"tamaas {N}x{N}, period {L} m (h = {1000 * L / N:.2f} mm): {wall:.2f} s ({r['solve_s']:.2f} s solving), {mb:.0f} MB, p_max error {r['pmax_error']:+.2e}", flush=True)
    print(f"\nat equal or better accuracy ({datetime.date.today()}, this machine; command: python3 examples/peers/tamaas_hertz.py):")
    for t in theirs:
        match = [o for o in ours if abs(o["pmax_error"]) <= abs(t["pmax_error"])]
        if not match:
            print(f"  Tamaas {t['grid']} ({t['pmax_error']:+.1e}): no fretting run as accurate")
            continue
        o = min(match, key=lambda o: o["wall_s"])
        print(f"  Tamaas {t['grid']} ({t['pmax_error']:+.1e}, {t['wall_s']:.2f} s, {t['peak_mb']:.0f} MB) against fretting {o['grid']} ({o['pmax_error']:+.1e}, {o['wall_s']:.2f} s, {o['peak_mb']:.0f} MB): Tamaas/fretting time {t['wall_s'] / o['wall_s']:.1f}, memory {t['peak_mb'] / o['peak_mb']:.1f}")


if __name__ == "__main__":
    main()
