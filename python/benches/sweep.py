"""The sweep's cost: wall time of N runs of one scene done serially in this process
(`fretting.run`), and as a sweep on a local dask.distributed cluster of 1 and 2 worker
processes (`fretting.sweep`, the cluster started before the clock), with the overhead
per task (1 worker against serial) and the speed-up of 2 workers. Prints a table.

    python/.venv/bin/python python/benches/sweep.py [--quick] [--scene PATH] [--runs N]

(`bash python/run-tests.sh` makes python/.venv with the package installed.)
"""
import argparse
import os
import tempfile
import time

import fretting

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=os.path.join(ROOT, "examples", "scenes", "halfspace_hertz.toml"))
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--quick", action="store_true", help="4 runs")
    a = ap.parse_args()
    n = 4 if a.quick else a.runs
    grid = {"contact.mu": [0.1 + 0.4 * i / max(n - 1, 1) for i in range(n)]}
    scene = fretting.load_scene(a.scene)
    base = os.path.dirname(os.path.abspath(a.scene))
    t0 = time.perf_counter()
    for mu in grid["contact.mu"]:
        fretting.run(scene | {"contact": scene["contact"] | {"mu": mu}}, base=base)
    serial = time.perf_counter() - t0
    from dask.distributed import Client, LocalCluster

    rows = [("serial, in this process", serial)]
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True) as cluster, Client(cluster) as client:
            with tempfile.TemporaryDirectory() as out:
                t0 = time.perf_counter()
                fretting.sweep(a.scene, grid, client=client, out=out)
                rows.append((f"sweep, {workers} worker{'s' * (workers > 1)}", time.perf_counter() - t0))
    print(f"{n} runs of {os.path.relpath(a.scene, ROOT)} ({os.cpu_count()} cores; {time.strftime('%Y-%m-%d')})")
    print("| how | wall time | per run |")
    print("| --- | --- | --- |")
    for how, t in rows:
        print(f"| {how} | {t:.2f} s | {t / n:.3f} s |")
    print(f"overhead per task (1 worker against serial): {(rows[1][1] - serial) / n * 1e3:.0f} ms; "
          f"2 workers against 1: {rows[1][1] / rows[2][1]:.2f} times faster")


if __name__ == "__main__":
    main()
