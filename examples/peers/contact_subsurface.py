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
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cattaneo as cat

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
    exe, fr = cat.contact_exe(a.contact), cat.fretting_exe(a.fretting)
    depth = 1.5
    work = tempfile.mkdtemp(prefix='contact_subsurface_')
    open(os.path.join(work, 'catt.inp'), 'w').write(cat.contact_inp(a.n, stresses=(a.layers, depth)))
    open(os.path.join(work, 'catt.toml'), 'w').write(cat.fretting_toml(a.n, stresses=(a.layers, depth)))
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
