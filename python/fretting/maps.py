"""Studies of many runs (fretting maps) on Dask: one task per run, each in its own
folder under `out` and resumed from its checkpoint when a task is retried (a worker
lost), the results gathered into one DataFrame, one row per run."""
import copy
import itertools
import os
import re
import tempfile

import pandas

# The last row's columns a sweep reports per run (history.csv's names, units included).
REPORTED = [
    "normal_force_N",
    "tangential_force_t_N",
    "max_pressure_Pa",
    "contact_area_m2",
    "stick_area_m2",
    "worn_volume_m3",
    "max_wear_m",
    "dissipation_total_J",
]


def set_key(scene, key, value):
    """Sets the dotted `key` of a scene dict (`contact.mu`, `program[1].repeat`)."""
    parts = key.split(".")
    node = scene
    for i, part in enumerate(parts):
        m = re.fullmatch(r"([^\[\]]+)((?:\[\d+\])*)", part)
        if not m:
            raise KeyError(f"sweep key {key!r}: {part!r} is not a name or name[index]")
        name, indices = m.group(1), [int(x) for x in re.findall(r"\[(\d+)\]", m.group(2))]
        last = i == len(parts) - 1
        if last and not indices:
            node[name] = value
            return
        if name not in node:
            if indices:
                raise KeyError(f"sweep key {key!r}: the scene has no {name!r}")
            node[name] = {}
        node = node[name]
        for j, k in enumerate(indices):
            if not isinstance(node, list) or k >= len(node):
                raise KeyError(f"sweep key {key!r}: {name} has no element {k}")
            if last and j == len(indices) - 1:
                node[k] = value
                return
            node = node[k]


def stroke(scene, value):
    """The derived sweep key `stroke`: scales the tangential waveform of every cycles
    program of `scene` (`tangential`, or `tangential-force` under force control) so that
    its largest magnitude is `value` (m, or N), its shape kept: a rig's ±10 um becomes
    ±`value`. Refused (KeyError) for a scene whose cycles move nothing tangentially."""
    ramps = [r for seg in scene.get("program", []) if seg.get("kind") == "cycles" for r in seg.get("ramps", [])]
    for name in ("tangential", "tangential-force"):
        entries = [r[name] for r in ramps if name in r]
        amplitude = max((abs(float(c)) for e in entries for c in e), default=0.0)
        if amplitude > 0.0:
            for r in ramps:
                if name in r:
                    r[name] = [float(c) * value / amplitude for c in r[name]]
            return
    raise KeyError("sweep key 'stroke': the scene's cycles have no tangential motion or force to scale")


def mindlin(scene, normal_force):
    """Hertz and Mindlin for a sphere scene (`contact.profile` a sphere, elastic half-space
    body and counter-body, or a rigid one) pressed by `normal_force` (N, on the whole
    contact; a half model carries half of it): returns (a, stroke_t), the contact radius
    (m) and the tangential amplitude at which gross slip starts (m), Johnson (1985) eqs.
    4.22 and 7.42: a = (3PR/4E*)^(1/3), stroke_t = 3 mu P/(16 a) [(2 - nu1)/G1 + (2 - nu2)/G2].
    Below stroke_t, Q*/(mu P) = 1 - (1 - stroke/stroke_t)^(3/2). Exact for bodies of one
    material; for dissimilar ones it neglects the normal-tangential coupling (Dundurs' beta)."""
    profile = scene.get("contact", {}).get("profile", {})
    if profile.get("kind") != "sphere":
        raise ValueError("mindlin: the scene's contact.profile is not a sphere")
    bodies = [b for b in (scene["body"], scene.get("counter-body", {})) if "young" in b]
    compliance = sum((1 - b["poisson"] ** 2) / b["young"] for b in bodies)
    shear = sum((2 - b["poisson"]) * 2 * (1 + b["poisson"]) / b["young"] for b in bodies)
    mu = scene["contact"]["mu"]
    a = (3 * normal_force * profile["radius"] * compliance / 4) ** (1 / 3)
    return a, 3 * mu * normal_force * shear / (16 * a)


# Sweep keys that are not one scene entry: name -> function(scene dict, value).
DERIVED = {"stroke": stroke}


def set_param(scene, key, value, setters):
    """Sets a sweep key: a derived one (`setters`, then `DERIVED`) or a dotted scene key."""
    setter = setters.get(key) or DERIVED.get(key)
    if setter is not None:
        setter(scene, value)
    else:
        set_key(scene, key, value)


def runs(grid):
    """The grid's runs: one dict of {key: value} per combination, in order."""
    keys = list(grid)
    return [dict(zip(keys, values)) for values in itertools.product(*(grid[k] for k in keys))]


def regime(cycles):
    """A run's fretting regime from its cycles' (`cycles.csv`): "partial slip" or "gross
    slip" when every loaded cycle has it, "mixed slip" when it changes over the run,
    "normal loading" without tangential cycles; None without cycles."""
    if cycles.empty:
        return None
    seen = {r.replace("_", " ") for r in cycles["regime"]} - {"normal loading"}
    if not seen:
        return "normal loading"
    return seen.pop() if len(seen) == 1 else "mixed slip"


def one_run(scene, base, params, folder, setters):
    """A sweep's task: the scene with `params` set, run in `folder` (resumed from its
    checkpoint if an earlier attempt left one); returns its row."""
    from . import run

    s = copy.deepcopy(scene)
    for k, v in params.items():
        set_param(s, k, v, setters)
    resume = os.path.exists(os.path.join(folder, "checkpoint.bin"))
    r = run(s, out=folder, resume=resume, replace=not resume, base=base)
    last = r.history.iloc[-1]
    row = dict(params)
    row.update({c: float(last[c]) for c in REPORTED if c in last})
    row["regime"] = regime(r.cycles)
    if not r.cycles.empty:
        row["q_star_over_mu_p"] = float(r.cycles["q_star_over_mu_p"].iloc[-1])
        row["energy_per_cycle_J"] = float(r.cycles["energy_J"].iloc[-1])
    row.update(cracking(r.fatigue))
    row["increments"] = int(last["increment"])
    row["folder"] = folder
    return row


def cracking(fatigue):
    """The cracking axis of a run with `[output.fatigue]`: its last evaluated cycle's
    largest Smith-Watson-Topper parameter on the stresses' box (Pa) and where (x, y,
    depth in m), and its largest Ruiz fretting damage parameter on the surface (Pa² m)
    and where, from the run's `fatigue` table; empty without it."""
    if fatigue.empty:
        return {}
    last = fatigue.iloc[-1]
    columns = ("max_swt_Pa", "swt_x_m", "swt_y_m", "swt_depth_m", "max_ruiz_fdp_Pa2m", "ruiz_x_m", "ruiz_y_m")
    return {c: float(last[c]) for c in columns}


def sweep(scene, grid, client=None, out=None, setters=None):
    """Runs `scene` (a path or a dict) at every combination of `grid` ({key: values})
    as one Dask task each and returns a DataFrame, one row per run: the keys'
    values; the last increment's resultants, areas, wear and work; the run's fretting
    regime (`regime`) and its last cycle's Q*/(mu P) and energy, for cyclic programs;
    with `[output.fatigue]` in the scene, the cracking axis: the last evaluated cycle's
    largest SWT parameter and where (`max_swt_Pa`, `swt_x_m`, `swt_y_m`, `swt_depth_m`)
    and largest Ruiz parameter on the surface (`max_ruiz_fdp_Pa2m`, `ruiz_x_m`, `ruiz_y_m`)
    (`fretting.plot.fretting_map` draws the map).

    `client`: a `dask.distributed.Client` (a local cluster, dask-jobqueue's
    `SLURMCluster`, a remote scheduler); None starts a local cluster of one worker
    process per core for the sweep. `out`: the folder of the runs' folders (run_0,
    run_1, ...) and of `sweep.csv` and, with pyarrow installed, `sweep.parquet`; None
    a temporary one. A task retried after its
    worker was lost resumes its run from the checkpoint in its folder.

    A key is a dotted scene key (`contact.mu`, `program[0].normal-force`), a derived key
    (`stroke`: the cycles' tangential amplitude, `fretting.maps.stroke`), or a name of
    `setters` ({name: function(scene dict, value)}, functions Dask can ship: defined at
    a module's top level or lambdas) for anything else one value should change."""
    from . import _native, load_scene

    if isinstance(scene, dict):
        base = os.getcwd()
    else:
        base = os.path.dirname(os.path.abspath(os.fspath(scene)))
        scene = load_scene(scene)
    setters = dict(setters or {})
    combos = runs(grid)
    # A key or value the scene cannot take is refused here (FrettingError naming the
    # key, as the program would), before any worker starts.
    for k, values in grid.items():
        for v in values:
            s = copy.deepcopy(scene)
            set_param(s, k, v, setters)
            _native.check_scene(_native.scene_text(s), base)
    out = os.fspath(out) if out is not None else tempfile.mkdtemp(prefix="fretting-sweep-")
    os.makedirs(out, exist_ok=True)
    folders = [os.path.join(out, f"run_{i}") for i in range(len(combos))]
    own = client is None
    if own:
        from dask.distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1, processes=True)
        client = Client(cluster)
    try:
        futures = [
            client.submit(one_run, scene, base, params, folder, setters, key=f"fretting-run-{i}-{os.path.basename(out)}", pure=False)
            for i, (params, folder) in enumerate(zip(combos, folders))
        ]
        rows = client.gather(futures)
    finally:
        if own:
            client.close()
            cluster.close()
    table = pandas.DataFrame(rows)
    table.attrs["grid"] = list(grid)
    table.to_csv(os.path.join(out, "sweep.csv"), index=False)
    # Parquet keeps the columns' types (the CSV's text does not), for pandas, Dask and
    # Spark to read the study back; pyarrow writes it when installed.
    try:
        table.to_parquet(os.path.join(out, "sweep.parquet"), index=False)
    except ImportError:
        pass
    return table
