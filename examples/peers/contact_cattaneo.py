#!/usr/bin/env python3
"""Frictional contact side by side with CONTACT (Vollebregt & Kalker, Apache-2.0): its
Cattaneo shift problem (examples/peers/cattaneo.py) on (2n+1)^2 elements, solved by CONTACT
(EPS 1e-6, one thread) and by fretting on the full grid and on the half grid y >= 0, the
three runs interleaved for `--rounds` rounds. Prints, per grid, each code's answers
(p_max, contact and stick elements, approach, shift; against Hertz and Cattaneo-Mindlin),
their differences on y = 0, and the whole-process CPU (user + system, both cores for
fretting) of each run with the ratios CONTACT / fretting, with the date.

    python3 examples/peers/contact_cattaneo.py [--n 32,64,128] [--rounds 3] [--quick]
        [--contact EXE | --contact-git DIR] [--fretting EXE]

--quick: n = 16 and 32, one round (seconds after the builds). EXE: CONTACT's binary
(default: built into target/peers/contact by examples/peers/contact/build.sh, about 3
minutes the first time, from DIR, a clone of eve70a/CONTACT, or one it clones from
GitHub) and fretting's (default: this checkout's release build). Not in the test
command (the CONTACT build needs gfortran and oneMKL's wheel). No numpy.
"""
import argparse, datetime, os, platform, resource, subprocess, sys, tempfile
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cattaneo as cat


def timed(cmd, cwd, env=None):
    """Runs `cmd`; its CPU seconds (user + system over the whole process) and wall seconds."""
    before, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), datetime.datetime.now()
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f'{cmd[0]} failed in {cwd}:\n{done.stdout[-2000:]}{done.stderr[-2000:]}')
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, (datetime.datetime.now() - t0).total_seconds()


def one_grid(n, rounds, contact, fretting, work):
    """The three codes' runs on grid n, interleaved; their answers and CPU times."""
    d = os.path.join(work, f'n{n}')
    os.makedirs(d)
    open(os.path.join(d, 'catt.inp'), 'w').write(cat.contact_inp(n))
    for full in (True, False):
        open(os.path.join(d, f'catt_{"full" if full else "half"}.toml'), 'w').write(cat.fretting_toml(n, full))
    runs = {
        'CONTACT': ([contact, '2', 'catt'], dict(os.environ, OMP_NUM_THREADS='1')),
        'fretting full': ([fretting, 'run', 'catt_full.toml', '--out', 'full', '--force', '--quiet'], None),
        'fretting half': ([fretting, 'run', 'catt_half.toml', '--out', 'half', '--force', '--quiet'], None),
    }
    cpu = {k: [] for k in runs}
    for _ in range(rounds):
        for k, (cmd, env) in runs.items():
            cpu[k].append(timed(cmd, d, env))
    mat = sorted(f for f in os.listdir(d) if f.endswith('.mat'))[-1]
    answers = {'CONTACT': cat.metrics(cat.read_contact(os.path.join(d, mat))),
               'fretting full': cat.metrics(cat.read_fretting(os.path.join(d, 'full'))),
               'fretting half': cat.metrics(cat.read_fretting(os.path.join(d, 'half')))}
    return answers, cpu


def report(n, answers, cpu):
    mx, h = 2 * n + 1, 1.2 / n
    print(f'\n## {mx}^2 elements (h = {h:.5g} mm)')
    print('| code | p_max N/mm^2 (vs Hertz) | contact, stick elements | approach mm (vs Hertz) | shift mm (vs Cattaneo) | CPU s (rounds) | wall s |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    for k, m in answers.items():
        t = sorted(c for c, _ in cpu[k])
        print(f"| {k} | {m['pmax']:.6f} ({m['pmax_vs_hertz']:+.2e}) | {m['contact']}, {m['stick']} | "
              f"{m['approach']:.6e} ({m['approach_vs_hertz']:+.2e}) | {m['shift']:.6e} ({m['shift_vs_cattaneo']:+.2e}) | "
              f"{t[len(t) // 2]:.2f} ({', '.join(f'{c:.2f}' for c in t)}) | {min(w for _, w in cpu[k]):.2f} |")
    c = answers['CONTACT']
    for k in ('fretting full', 'fretting half'):
        f = answers[k]
        dp, dq, ds = cat.line_difference(c, f, h)
        rel = lambda key: abs(f[key] / c[key] - 1)
        print(f"{k} against CONTACT: p_max {rel('pmax'):.1e}, approach {rel('approach'):.1e}, shift {rel('shift'):.1e}, "
              f"on y = 0 p {dp:.1e} p0 and q {dq:.1e} mu p0, {ds} statuses differ; "
              f"elements {f['contact'] - c['contact']:+d} contact, {f['stick'] - c['stick']:+d} stick")
    med = {k: sorted(x for x, _ in v)[len(v) // 2] for k, v in cpu.items()}
    print(f"CPU ratio CONTACT / fretting: full grid {med['CONTACT'] / med['fretting full']:.2f}, "
          f"half grid {med['CONTACT'] / med['fretting half']:.2f} (medians of {len(cpu['CONTACT'])} rounds)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--n', default='32,64,128')
    ap.add_argument('--rounds', type=int, default=3)
    ap.add_argument('--quick', action='store_true')
    ap.add_argument('--contact')
    ap.add_argument('--contact-git')
    ap.add_argument('--fretting')
    a = ap.parse_args()
    grids, rounds = ([16, 32], 1) if a.quick else ([int(v) for v in a.n.split(',')], a.rounds)
    contact, fretting = cat.contact_exe(a.contact, a.contact_git), cat.fretting_exe(a.fretting)
    work = tempfile.mkdtemp(prefix='contact_cattaneo_')
    c_cf, d_cf = cat.cattaneo()
    print(f'# fretting and CONTACT on the Cattaneo shift problem, {datetime.date.today()}, '
          f'{platform.node()} ({os.cpu_count()} cores)')
    print(f'command: python3 examples/peers/contact_cattaneo.py {" ".join(sys.argv[1:])}')
    print(f'CONTACT {contact}\nfretting {fretting}\nclosed forms: a = {cat.A:.6f} mm, p0 = {cat.P0:.5f} N/mm^2, '
          f'c/a = {c_cf / cat.A:.4f}, shift {d_cf:.6e} mm, approach {cat.APPROACH:.6e} mm')
    for n in grids:
        report(n, *one_grid(n, rounds, contact, fretting, work))
    print(f'\n(files in {work})')


if __name__ == '__main__':
    main()
