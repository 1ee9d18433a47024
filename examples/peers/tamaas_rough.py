#!/usr/bin/env python3
"""Side by side in one run: the frictionless contact of a rough sphere, the same surface
in Tamaas 2.9 (periodic FFT boundary elements, Polonsky-Keer) and in fretting (the
true half-space, a non-periodic patch, FFT operator, Newton).

Tamaas generates a self-affine roughness (Isopowerlaw: H = 0.8, wavelengths 50 to 150
um, rms height 0.2 um) on a periodic 1.2 x 1.2 mm grid of 12.5 um; the sphere R = 10
mm is subtracted. fretting reads the centre 0.6 x 0.6 mm window of the same heights
from a NumPy .npy file (kind = "height-map" on a sphere base) and is indented 2.5 um;
Tamaas gets fretting's normal force as its load. Printed: the real contact areas, their
ratio and both wall times. The sphere keeps the contact inside the window (its gap at
the window's edge, 4.5 um, is larger than the roughness); the period, twice the
window, keeps Tamaas's images far. Tolerance: the areas agree within 5 % (the codes
place the pressure differently: nodal trapezoidal weights against pixels).

Second, the same problem for both: the whole periodic surface (96 x 96, no sphere) on
fretting's periodic half-space (body.compliance = "periodic", the mean pressure 50 MPa
prescribed as normal-force) and in Tamaas at that mean pressure. The grids and the
load coincide; the areas must agree within 1 % (the two codes solve the same
discrete problem by different methods, Newton on the augmented Lagrangian against
Polonsky-Keer's conjugate gradients, each to its own tolerance: a pixel or two of the
465 in contact may differ; measured: none).

    python3 examples/peers/tamaas_rough.py    (installs tamaas into target/peers-venv)
"""
import csv, datetime, json, os, subprocess, sys, tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tamaas_hertz import ROOT, FRETTING, ensure_tamaas, timed  # noqa: E402

E, NU, R, D, H = 210e9, 0.3, 0.01, 2.5e-6, 12.5e-6
N_WIN, N_ALL = 49, 96

GENERATE = r'''
import sys, numpy as np, tamaas as tm
N, h, n_win, out = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
L = N * h
spectrum = tm.Isopowerlaw2D()
spectrum.q0, spectrum.q1, spectrum.q2, spectrum.hurst = int(L / 150e-6), int(L / 150e-6), int(L / 50e-6), 0.8
gen = tm.SurfaceGeneratorFilter2D([N, N])
gen.spectrum = spectrum
gen.random_seed = 7
rough = np.array(gen.buildSurface())
rough *= 2e-7 / np.sqrt(np.mean((rough - rough.mean()) ** 2))
np.save(out + "_all.npy", rough)
c = N // 2 - n_win // 2
np.save(out + "_window.npy", np.ascontiguousarray(rough[c:c + n_win, c:c + n_win]))
'''

SOLVE = r'''
import sys, time, json, numpy as np, tamaas as tm
rough, N, h, R, E, nu, P = np.load(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6]), float(sys.argv[7])
L = N * h
model = tm.ModelFactory.createModel(tm.model_type.basic_2d, [L, L], [N, N])
model.E, model.nu = E, nu
x = (np.arange(N) - N // 2) * h
X, Y = np.meshgrid(x, x, indexing="ij")
surface = rough - (X ** 2 + Y ** 2) / (2 * R) if R > 0 else rough
t = time.perf_counter()
solver = tm.PolonskyKeerRey(model, surface, 1e-12, tm.PolonskyKeerRey.pressure, tm.PolonskyKeerRey.pressure)
solver.solve(P / L ** 2)
tr = np.array(model.traction)
print(json.dumps({"solve_s": time.perf_counter() - t, "area": float(np.count_nonzero(tr > 0)) * h * h, "pmax": float(tr.max())}))
'''


def transposed(py, src, dst):
    """Tamaas's arrays are indexed [x][y]; a height map's rows run along y: transpose."""
    subprocess.run([py, "-c", "import numpy as np, sys; a = np.load(sys.argv[1]); np.save(sys.argv[2], np.ascontiguousarray(a.T))", src, dst], check=True)


def run_fretting(path, text, out):
    """Writes the scene `text` to `path`, runs fretting on it into `out`: (seconds, MB,
    the last row of history.csv)."""
    with open(path, "w") as f:
        f.write(text)
    seconds, mb, _ = timed([FRETTING, "run", path, "--out", out, "--quiet"])
    with open(os.path.join(out, "history.csv")) as f:
        return seconds, mb, list(csv.DictReader(f))[-1]


def main():
    py = ensure_tamaas()
    subprocess.run(["cargo", "build", "--release", "-q", "--bin", "fretting"], cwd=ROOT, check=True)
    with tempfile.TemporaryDirectory() as tmp:
        base = os.path.join(tmp, "rough")
        subprocess.run([py, "-c", GENERATE, str(N_ALL), str(H), str(N_WIN), base], check=True)
        transposed(py, base + "_window.npy", base + "_window.npy")
        half = (N_WIN - 1) / 2 * H
        tf, mf, row = run_fretting(os.path.join(tmp, "rough.toml"), f'''title = "Rough sphere, frictionless (Tamaas comparison)"
[body]
model = "half-space"
young = {E}
poisson = {NU}
[contact]
region = [[{-half}, {half}], [{-half}, {half}]]
elements = [{N_WIN - 1}, {N_WIN - 1}]
profile = {{ kind = "height-map", file = "rough_window.npy", spacing = [{H}, {H}], origin = [{-half}, {-half}], base = {{ kind = "sphere", radius = {R} }} }}
mu = 0.0
[[program]]
kind = "ramp"
increments = 1
indentation = {D}
''', os.path.join(tmp, "out"))
        force, area_f, pmax_f = float(row["normal_force_N"]), float(row["contact_area_m2"]), float(row["max_pressure_Pa"])
        tt, mt, out = timed([py, "-c", SOLVE, base + "_all.npy", str(N_ALL), str(H), str(R), str(E), str(NU), str(force)])
        t = json.loads(out)
        # The periodic case: the whole surface, one period, 50 MPa mean pressure.
        transposed(py, base + "_all.npy", base + "_period.npy")
        side, mean = N_ALL * H, 5e7
        tpf, mpf, row = run_fretting(os.path.join(tmp, "periodic.toml"), f'''title = "Rough periodic surface, frictionless (Tamaas comparison)"
[body]
model = "half-space"
young = {E}
poisson = {NU}
compliance = "periodic"
[contact]
region = [[0.0, {side}], [0.0, {side}]]
elements = [{N_ALL}, {N_ALL}]
profile = {{ kind = "height-map", file = "rough_period.npy", spacing = [{H}, {H}] }}
mu = 0.0
[[program]]
kind = "ramp"
increments = 1
normal-force = {mean * side * side}
''', os.path.join(tmp, "out_periodic"))
        area_p = float(row["contact_area_m2"])
        tpt, mpt, out = timed([py, "-c", SOLVE, base + "_all.npy", str(N_ALL), str(H), "0", str(E), str(NU), str(mean * side * side)])
        tp = json.loads(out)
    ratio = area_f / t["area"]
    ratio_p = area_p / tp["area"]
    print(f"{datetime.date.today()}, python3 examples/peers/tamaas_rough.py")
    print(f"rough sphere, fretting: force {force:.4f} N, real contact area {area_f:.4e} m^2, max pressure {pmax_f:.4e} Pa, {tf:.2f} s, {mf:.0f} MB")
    print(f"Tamaas 2.9 at that load: real contact area {t['area']:.4e} m^2, max pressure {t['pmax']:.4e} Pa, {tt:.2f} s ({t['solve_s']:.2f} s solve), {mt:.0f} MB")
    print(f"area fretting / Tamaas = {ratio:.4f} (tolerance 5 %): " + ("ok" if abs(ratio - 1) <= 0.05 else "OUTSIDE"))
    print(f"periodic rough surface at 50 MPa, fretting: real contact area {area_p:.4e} m^2 ({100 * area_p / side ** 2:.2f} %), {tpf:.2f} s, {mpf:.0f} MB; Tamaas: {tp['area']:.4e} m^2, {tpt:.2f} s ({tp['solve_s']:.2f} s solve)")
    print(f"area fretting / Tamaas (periodic) = {ratio_p:.4f} (tolerance 1 %): " + ("ok" if abs(ratio_p - 1) <= 0.01 else "OUTSIDE"))
    sys.exit(0 if abs(ratio - 1) <= 0.05 and abs(ratio_p - 1) <= 0.01 else 1)


if __name__ == "__main__":
    main()
