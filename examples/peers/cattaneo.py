"""CONTACT's Cattaneo shift problem (Vollebregt & Kalker's CONTACT, Apache-2.0, its
examples/cattaneo.inp) for both codes: a ball R = 50 mm on a plane, G = 200 MPa and
nu = 0.42 both, Fn = 9.1954 N so Hertz's a = 1 mm, mu = 0.4, Fx = 7/8 mu Fn so Cattaneo's
c/a = 0.5, on a grid of (2n+1)^2 CONTACT elements of h = 1.2 mm / n; fretting's nodes sit
on CONTACT's element centres (FFT half-space, half-space counter-body, force control; the
half grid y >= 0 or the full one). Inputs, readers of both codes' results, the closed
forms, and the two programs. Shared by contact_cattaneo.py (speed and answers side by
side) and contact_subsurface.py (stresses below the surface). Units: mm, N, N/mm^2.
"""
import csv, glob, math, os, subprocess

FN, MU, G, NU, C = 9.1954, 0.4, 200.0, 0.42, 0.01   # N, -, N/mm^2, -, 1/mm (= 1/(2R))
QREL = 0.875                                        # Fx / (mu Fn)
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = 1 / (2 * C)
ESTAR = 2 * G * (1 + NU) / (2 * (1 - NU ** 2))      # two identical bodies
A = (3 * FN * R / (4 * ESTAR)) ** (1 / 3)
P0 = 3 * FN / (2 * math.pi * A ** 2)
APPROACH = A ** 2 / R


def cattaneo(qrel=QREL):
    """Cattaneo-Mindlin's stick radius and the bodies' relative shift under Q = qrel mu Fn."""
    c = A * (1 - qrel) ** (1 / 3)
    d = 3 * MU * FN / (16 * A) * (2 * (2 - NU) / G) * (1 - (1 - qrel) ** (2 / 3))
    return c, d


def contact_inp(n, eps=1e-6, stresses=None):
    """CONTACT's input: one case, new sequence, elastic, shift with Fn and Fx prescribed,
    the default solvers (NormCG, TangCG); a .mat file of the contact elements (A = 1).
    stresses = (layers, depth mm): also the stresses of body 2 (the plane, z < 0) at every
    element centre on `layers` depths down to `depth` (S = 3, block ISUBS = 1)."""
    mx, h = 2 * n + 1, 1.2 / n
    xl = -(n + 0.5) * h
    s = 3 if stresses else 0
    text = f"""% Cattaneo shift problem of CONTACT's examples/cattaneo.inp on {mx}x{mx}, h = {h:.6g} mm
 3  MODULE
  20112{s}     P-B-T-N-F-S        PVTIME, BOUND , TANG  , NORM , FORCE, STRESS
  022020     L-D-C-M-Z-E        FRCLAW, DISCNS, INFLCF, MATER, RZNORM, EXRHS
 0001241   H-G-I-A-O-W-R  HEAT, GAUSEI, IESTIM, MATFIL, OUTPUT, FLOW, RETURN
   999   100    30     1   {eps:g}      MAXGS , MAXIN , MAXNR , MAXOUT, EPS
  {FN:.4f}     {-QREL:.6f}       0.000       0.000        FN, FX, FY, CPHI
  {MU:.3f}       {MU:.3f}                                 FSTAT, FKIN
  {NU:.3f}       {NU:.3f}          {G:g}        {G:g}        POISS 1,2,  GG 1,2
    1                                               IPOTCN
  {mx:4d} {mx:4d}  {xl:.10f}  {xl:.10f}   {h:.10f}   {h:.10f}  MX,MY,XL,YL,DX,DY
    1    1                                          IBASE, IPLAN
  {C:.4f}    0.000     {C:.4f}    0.000     0.000     0.000     B(I), I=1, 6
"""
    if stresses:
        layers, depth = stresses
        # A/O digits of the stresses 2 1; every element at NZ depths from ZL by DZ.
        text += f"""   2   1        MATFIL, OUTPUT
   1            ISUBS
  {layers}  {-depth:.10f}  {depth / (layers - 1):.10f}   NZ, ZL, DZ
   0            ISUBS
"""
    return text + "\n 0  MODULE\n"


def fretting_toml(n, full=False, stresses=None):
    """fretting's scene of the same problem, each load in one backward-Euler step as
    CONTACT takes it (stresses = (layers, depth mm) as above)."""
    h = 1.2e-3 / n
    L, E = n * h, 2 * G * 1e6 * (1 + NU)
    frac = 1.0 if full else 0.5
    text = f"""title = "Cattaneo shift of CONTACT's examples/cattaneo.inp, {'full' if full else 'half'} grid h = {h * 1e3:.6g} mm"
[body]
model = "half-space"
young = {E:.10g}
poisson = {NU}
{'' if full else 'symmetry = ["ymin"]'}
compliance = "fft"

[counter-body]
model = "half-space"
young = {E:.10g}
poisson = {NU}

[contact]
region = [[{-L:.12g}, {L:.12g}], [{-L if full else 0.0:.12g}, {L:.12g}]]
elements = [{2 * n}, {2 * n if full else n}]
profile = {{ kind = "paraboloid", c = {C * 1e3:g} }}
mu = {MU}

[solver]
stepping = "fixed"   # CONTACT solves the shift as one step: the same discrete problem

[[program]]
kind = "ramp"
increments = 1
normal-force = {FN * frac:.10g}

[[program]]
kind = "ramp"
increments = 1
tangential-force = [{QREL * MU * FN * frac:.10g}, 0.0]
"""
    if stresses:
        layers, depth = stresses
        text += f"\n[output.stresses]\ndepth = {depth * 1e-3:.12g}\nlayers = {layers}\n"
    return text


def contact_exe(given=None, git_dir=None):
    """CONTACT's binary: `given`, or built by examples/peers/contact/build.sh (once, about
    3 minutes) from the clone `git_dir` of eve70a/CONTACT (default: cloned from GitHub)."""
    if given:
        return os.path.abspath(given)
    build = [os.path.join(ROOT, 'examples/peers/contact/build.sh'), 'target/peers/contact']
    return subprocess.run(['bash'] + build + ([git_dir] if git_dir else []), cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout.split()[-1]


def fretting_exe(given=None):
    """fretting's program: `given`, or the release build of this checkout (built if missing)."""
    if given:
        return os.path.abspath(given)
    for t in ('target/x86_64-unknown-linux-gnu/release/fretting', 'target/release/fretting'):
        if os.path.exists(os.path.join(ROOT, t)):
            return os.path.join(ROOT, t)
    subprocess.run(['cargo', 'build', '--release', '-q', '-p', 'fretting-cli'], cwd=ROOT, check=True)
    return fretting_exe()


def read_contact(path):
    """CONTACT's .mat file: the contact elements (x, y, weight, p, |q|, stick, u_x, the
    approach at the centre), the rigid shift (minus the mean u_x over the stick zone)."""
    lines = open(path).read().splitlines()
    mx, my, xl, yl, dx, dy = lines[7].split()[:6]
    mx, my, xl, yl, dx, dy = int(mx), int(my), float(xl), float(yl), float(dx), float(dy)
    start = next(k for k, ln in enumerate(lines) if 'IGS' in ln and 'PN' in ln) + 1
    pts = []
    for ln in lines[start:]:
        w = ln.split()
        if not w or ln.lstrip().startswith('%') or len(w) < 11 or '.' in w[0]:
            continue
        i, igs = int(w[0]), int(w[1])
        hh, pn, px, un, ux = float(w[2]), float(w[4]), float(w[5]), float(w[7]), float(w[8])
        if pn <= 0:
            continue
        # A centred odd grid: the element centres exactly.
        x, y = ((i - 1) % mx - (mx - 1) / 2) * dx, ((i - 1) // mx - (my - 1) / 2) * dy
        pts.append(dict(x=x, y=y, w=dx * dy, p=pn, q=abs(px), stick=(igs == 1), ux=ux, pen=un + hh))
    stick = [p for p in pts if p['stick']]
    centre = min(pts, key=lambda p: math.hypot(p['x'], p['y']))
    return dict(pts=pts, h=dx, shift=-sum(p['ux'] for p in stick) / len(stick),
                approach=centre['pen'], area_factor=1.0)


def read_fretting(d):
    """fretting's last surface snapshot and history row in the same terms."""
    last_surface = sorted(glob.glob(os.path.join(d, 'surface_*.csv')))[-1]
    pts = []
    for r in csv.DictReader(open(last_surface)):
        p = float(r['pressure_Pa']) * 1e-6
        if r['status'] == 'open' or p <= 0:
            continue
        q = math.hypot(float(r['traction_t_Pa']), float(r['traction_o_Pa'])) * 1e-6
        pts.append(dict(x=float(r['x_m']) * 1e3, y=float(r['y_m']) * 1e3,
                        w=float(r['weight_m2']) * 1e6, p=p, q=q, stick=(r['status'] == 'stick')))
    last = list(csv.DictReader(open(os.path.join(d, 'history.csv'))))[-1]
    xs = sorted({round(p['x'], 9) for p in pts})
    return dict(pts=pts, h=min(b - a for a, b in zip(xs, xs[1:])), shift=float(last['d_t_m']) * 1e3,
                approach=float(last['d_n_m']) * 1e3, area_factor=1 / float(last['modelled_fraction']))


def metrics(run):
    """A run's answers: p_max, the contact and stick elements (full body), approach and
    shift, each also against the closed forms."""
    pts, k = run['pts'], run['area_factor']
    _, d_cf = cattaneo()
    count = lambda pred: round(k * sum(p['w'] for p in pts if pred(p)) / run['h'] ** 2)
    pmax = max(p['p'] for p in pts)
    return dict(pmax=pmax, contact=count(lambda p: True), stick=count(lambda p: p['stick']),
                approach=run['approach'], shift=run['shift'], pmax_vs_hertz=pmax / P0 - 1,
                approach_vs_hertz=run['approach'] / APPROACH - 1, shift_vs_cattaneo=run['shift'] / d_cf - 1,
                line=sorted((p for p in pts if abs(p['y']) < 1e-9), key=lambda p: p['x']))


def line_difference(a, b, h):
    """The largest differences of p / p0 and |q| / (mu p0) on y = 0, and the number of
    points there whose status differs."""
    la, lb = ({round(p['x'] / h): p for p in m['line']} for m in (a, b))
    common = sorted(set(la) & set(lb))
    dp = max(abs(la[x]['p'] - lb[x]['p']) for x in common) / P0
    dq = max(abs(la[x]['q'] - lb[x]['q']) for x in common) / (MU * P0)
    return dp, dq, sum(la[x]['stick'] != lb[x]['stick'] for x in common)
