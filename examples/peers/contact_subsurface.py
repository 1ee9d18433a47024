#!/usr/bin/env python3
"""Stresses below the surface side by side with CONTACT (Vollebregt & Kalker, Apache-2.0):
CONTACT's Cattaneo shift problem (its examples/cattaneo.inp: a ball R = 50 mm on a plane,
G = 200 MPa and nu = 0.42 both, Fn = 9.1954 N so Hertz's a = 1 mm, mu = 0.4, Fx = 7/8 mu
Fn, c/a = 0.5) on a grid of (2n+1)^2 elements of h = 1.2 mm / n, solved by both codes
(fretting: the half grid y >= 0, nodes on CONTACT's element centres, FFT half-space and
half-space counter-body, force control); the stresses in the plane (CONTACT's body 2,
z < 0; fretting's half-space) at every element centre on `layers` depths down to 1.5 a,
from each code's own tractions. Two things of CONTACT's are left out: its z = 0 is the
ball's surface (body 1), and it computes every second layer of body 2 with the
tangential traction reversed: `sstres_fft` (src/m_subsurf.f90) negates px in place for
each layer of body 2 (`if (ia.eq.2) call gf3_scal(AllElm, -1d0, ps, ikXDIR)`) and never
undoes it, so the layers it computes right are the first, third, ... from the deepest. Prints the largest difference of each component as a
share of p0 and where it is, and the two codes' largest von Mises stress.

    python3 examples/peers/contact_subsurface.py [--n 16] [--layers 16] [--contact EXE]

EXE: CONTACT's binary (default: built by examples/peers/contact/build.sh). No numpy.
"""
import argparse, os, re, subprocess, sys, tempfile

FN, MU, G, NU, C = 9.1954, 0.4, 200.0, 0.42, 0.01   # N, -, N/mm^2, -, 1/mm (= 1/(2R))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

def contact_inp(n, layers, depth):
    mx, h = 2 * n + 1, 1.2 / n
    xl = -(n + 0.5) * h
    dz = depth / (layers - 1)
    # P-B-T-N-F-S = 2 0 1 1 2 3: new sequence, elastic, shift, Fn and Fx prescribed,
    # subsurface stresses; A/O digits of the stresses 2 1, block ISUBS = 1: every
    # element of the grid at NZ depths from ZL by DZ (z < 0: body 2, the plane).
    return f"""% Cattaneo shift problem of CONTACT's examples/cattaneo.inp on {mx}x{mx}, h = {h:.6g} mm, subsurface stresses
 3  MODULE
  201123     P-B-T-N-F-S        PVTIME, BOUND , TANG  , NORM , FORCE, STRESS
  022020     L-D-C-M-Z-E        FRCLAW, DISCNS, INFLCF, MATER, RZNORM, EXRHS
 0001241   H-G-I-A-O-W-R  HEAT, GAUSEI, IESTIM, MATFIL, OUTPUT, FLOW, RETURN
   999   100    30     1   1e-6      MAXGS , MAXIN , MAXNR , MAXOUT, EPS
  {FN:.4f}     -0.875       0.000       0.000        FN, FX, FY, CPHI
  {MU:.3f}       {MU:.3f}                                 FSTAT, FKIN
  {NU:.3f}       {NU:.3f}          {G:g}        {G:g}        POISS 1,2,  GG 1,2
    1                                               IPOTCN
  {mx:4d} {mx:4d}  {xl:.10f}  {xl:.10f}   {h:.10f}   {h:.10f}  MX,MY,XL,YL,DX,DY
    1    1                                          IBASE, IPLAN
  {C:.4f}    0.000     {C:.4f}    0.000     0.000     0.000     B(I), I=1, 6
   2   1        MATFIL, OUTPUT
   1            ISUBS
  {layers}  {-depth:.10f}  {dz:.10f}   NZ, ZL, DZ
   0            ISUBS

 0  MODULE
"""

def fretting_toml(n, layers, depth):
    h = 1.2e-3 / n
    L, E = n * h, 2 * G * 1e6 * (1 + NU)
    return f"""title = "Cattaneo shift of CONTACT's examples/cattaneo.inp, half grid h = {h * 1e3:.6g} mm"
[body]
model = "half-space"
young = {E:.10g}
poisson = {NU}
symmetry = ["ymin"]
compliance = "fft"

[counter-body]
model = "half-space"
young = {E:.10g}
poisson = {NU}

[contact]
region = [[{-L:.12g}, {L:.12g}], [0.0, {L:.12g}]]
elements = [{2 * n}, {n}]
profile = {{ kind = "paraboloid", c = {C * 1e3:g} }}
mu = {MU}

[[program]]
kind = "ramp"
increments = 1
normal-force = {FN * 0.5:.10g}

[[program]]
kind = "ramp"
increments = 1
tangential-force = [{0.875 * MU * FN * 0.5:.10g}, 0.0]

[output.stresses]
depth = {depth * 1e-3:.12g}
layers = {layers}
"""

def contact_stresses(path):
    """CONTACT's .subs rows: (x, y, z) mm -> (xx, yy, zz, xy, yz, xz) N/mm^2."""
    out = {}
    for line in open(path):
        if line.startswith('%'):
            continue
        v = [float(t) for t in line.split()]
        if len(v) != 14 or (v[3] == 0.0 and v[0] == int(v[0]) and line.strip().endswith('0.000')):
            continue
        x, y, z = v[0], v[1], v[2]
        sxx, sxy, sxz, syy, syz, szz = v[8:14]
        out[(round(x, 6), round(y, 6), round(z, 6))] = (sxx, syy, szz, sxy, syz, sxz)
    return out

def fretting_stresses(path):
    """fretting's stresses VTU: (x, y, z) mm -> (xx, yy, zz, xy, yz, xz) N/mm^2."""
    text = open(path).read()
    def arr(name):
        m = re.search(r'Name="%s" NumberOfComponents="(\d+)"[^>]*>(.*?)</DataArray>' % name, text, re.S)
        c, v = int(m.group(1)), [float(t) for t in m.group(2).split()]
        return [v[i:i + c] for i in range(0, len(v), c)]
    pts, st = arr('coordinates_m'), arr('stress_Pa')
    return {tuple(round(c * 1e3, 6) for c in p): tuple(s * 1e-6 for s in q) for p, q in zip(pts, st)}

def von_mises(s):
    xx, yy, zz, xy, yz, xz = s
    return (0.5 * ((xx - yy) ** 2 + (yy - zz) ** 2 + (zz - xx) ** 2) + 3 * (xy * xy + yz * yz + xz * xz)) ** 0.5

def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--n', type=int, default=16)
    ap.add_argument('--layers', type=int, default=16)
    ap.add_argument('--contact', default=None)
    ap.add_argument('--fretting', default=None)
    a = ap.parse_args()
    exe = a.contact or subprocess.run(['bash', os.path.join(ROOT, 'examples/peers/contact/build.sh')],
                                      check=True, capture_output=True, text=True).stdout.split()[-1]
    fr = a.fretting or os.path.join(ROOT, 'target/x86_64-unknown-linux-gnu/release/fretting')
    if not os.path.exists(fr):
        fr = os.path.join(ROOT, 'target/release/fretting')
    depth = 1.5
    work = tempfile.mkdtemp(prefix='contact_subsurface_')
    with open(os.path.join(work, 'catt.inp'), 'w') as f:
        f.write(contact_inp(a.n, a.layers, depth))
    with open(os.path.join(work, 'catt.toml'), 'w') as f:
        f.write(fretting_toml(a.n, a.layers, depth))
    env = dict(os.environ, OMP_NUM_THREADS='1')
    subprocess.run([exe, '2', 'catt'], cwd=work, env=env, check=True, capture_output=True)
    subprocess.run([fr, 'run', 'catt.toml', '--out', 'fr', '--quiet'], cwd=work, check=True)
    subs = [f for f in os.listdir(work) if f.endswith('.subs')]
    c = contact_stresses(os.path.join(work, sorted(subs)[-1]))
    vtus = sorted(f for f in os.listdir(os.path.join(work, 'fr')) if f.startswith('stresses_'))
    r = fretting_stresses(os.path.join(work, 'fr', vtus[-1]))
    # CONTACT takes a point at z = 0 as body 1's (the ball's surface), and reverses the
    # tangential traction on every second layer of body 2 (see above).
    layers = sorted({k[2] for k in c if k[2] < 0.0})
    right = set(layers[0::2])
    common = sorted(k for k in set(c) & set(r) if k[2] in right)
    if len(common) != len([k for k in c if k[2] in right]):
        sys.exit(f'the point sets differ: CONTACT {len(c)}, fretting {len(r)}, common {len(common)} (in {work})')
    p0 = max(-s[2] for k, s in r.items() if k[2] == 0.0)
    names = ['xx', 'yy', 'zz', 'xy', 'yz', 'xz']
    print(f'CONTACT {exe}\nfretting {fr}\n{len(common)} points ({2 * a.n + 1}^2 element centres x {len(right)} depths of {depth} a .. {-max(right):.3g} a), p0 = {p0:.4f} N/mm^2 (fretting, at z = 0)')
    print('component | largest |fretting - CONTACT| / p0 | at (x, y, z) mm')
    for i, nm in enumerate(names):
        d, k = max((abs(r[k][i] - c[k][i]), k) for k in common)
        print(f'sigma_{nm} | {d / p0:.2e} | {k}')
    for who, s in (('CONTACT', c), ('fretting', r)):
        vm, k = max((von_mises(s[k]), k) for k in common)
        print(f'{who}: largest von Mises {vm / p0:.4f} p0 at {k}')
    print(f'(files in {work})')

if __name__ == '__main__':
    main()
