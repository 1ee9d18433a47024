"""fretting: three-dimensional quasi-static fretting (Signorini contact, Coulomb friction,
Archard wear) from Python.

    import fretting
    r = fretting.run("examples/scenes/halfspace_hertz.toml")
    r.history            # pandas DataFrame: one row per increment, units in the names
    r.fields             # pandas DataFrame: the contact nodes at the end
    r.fields["pressure_Pa"].to_numpy()
    maps = fretting.sweep("ball_on_flat.toml", {"contact.mu": [0.3, 0.6]})
    s = fretting.Solver.from_stiffness(K, contact_dofs, frames, gaps, weights, mu=0.3)

Scenes are TOML files (docs/scenes.md) or dicts of the same keys; the library checks
them with the program's messages and raises `FrettingError` (with `kind` and `key`).
Runs write the program's outputs (history.csv, VTU series, checkpoints) into `out`.
"""
import io
import os
import pathlib
import shutil
import sys
import tempfile

import pandas

from . import _native
from ._native import FrettingError
from .maps import sweep
from .host import Solver, export_model, surface_facets
from . import plot

__all__ = ["FrettingError", "Result", "Solver", "export_model", "load_scene", "plot", "run", "surface_facets", "sweep"]
__version__ = _native.__version__

try:
    import tomllib as _toml
except ImportError:  # Python < 3.11
    import tomli as _toml


def _spawnable_stdin_main():
    """Worker processes started by `spawn` (dask.distributed's default, multiprocessing's
    on macOS and Windows) run the main script's file again: a script read from stdin
    (`python - <<EOF`, `ssh host python -`) names the file `<stdin>`, which does not
    exist, and every worker dies ("Nanny failed to start"). Such a main module gets no
    `__file__`, as `python -c` has none, so that workers start as they do for `-c`
    (functions defined in that script were never importable by workers anyway)."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if path is not None and path.startswith("<") and not os.path.exists(path):
        del main.__file__


_spawnable_stdin_main()


class Result:
    """A finished run: `history` (one row per recorded increment), `fields` (the contact
    nodes at the end: coordinates, forces, tractions, slip, wear gap, status), `cycles`
    (one row per load cycle: regime, Q*, delta*, energy; empty without cycles),
    `fatigue` (with `[output.fatigue]`, one row per evaluated cycle: the largest
    Smith-Watson-Topper, Fatemi-Socie and Ruiz parameters and where, fatigue.csv;
    empty without), `stresses` (with `[output.stresses]`, the stresses below the
    surface at the end (the last snapshot's), one row per point of the box: x_m, y_m,
    depth_m, sxx_Pa ... sxy_Pa, von_mises_Pa, max_shear_Pa, max_principal_Pa; empty
    without),
    `summary` (the program's summary text) and `out` (the run folder, or None when it
    was a temporary one)."""

    def __init__(self, history, fields, cycles, fatigue, stresses, summary, out):
        self.history = history
        self.fields = fields
        self.cycles = cycles
        self.fatigue = fatigue
        self.stresses = stresses
        self.summary = summary
        self.out = out

    def __repr__(self):
        return f"<fretting.Result: {len(self.history)} increments, {len(self.fields)} contact nodes, out={self.out}>"


def load_scene(path):
    """A scene file as a dict (to change keys before `run`)."""
    with open(path, "rb") as f:
        return _toml.load(f)


def _scene(scene, base):
    """(TOML text, folder its file names are relative to) of a path or a dict."""
    if isinstance(scene, dict):
        return _native.scene_text(scene), os.path.abspath(base or os.getcwd())
    path = os.fspath(scene)
    with open(path, encoding="utf-8") as f:
        return f.read(), os.path.dirname(os.path.abspath(path))


def run(scene, out=None, resume=False, replace=False, jump=None, quick=False, base=None, stop_after=None):
    """Runs a scene (a path or a dict) and returns its `Result`.

    `out`: the run folder (the program's outputs and checkpoints); None runs in a
    temporary folder, removed afterwards. `resume` continues the run in `out` from its
    checkpoint; `replace` starts afresh in a folder that holds another run. `jump`: the
    cycle-jump tolerance (0 for every cycle; None: the scene's). `quick`: the scene's
    quick variant. `base`: the folder a dict scene's file names are relative to (default:
    the current one). `stop_after`: stop (with a checkpoint) after this many increments
    of the program; `resume=True` goes on from there. The solve releases the GIL; Ctrl-C stops it after the increment
    under way, with a checkpoint in `out` (KeyboardInterrupt)."""
    text, folder = _scene(scene, base)
    temporary = out is None
    folder_out = tempfile.mkdtemp(prefix="fretting-") if temporary else os.fspath(out)
    try:
        summary, surface, stresses = _native.run_scene(
            text, folder, folder_out, resume, (replace or temporary) and not resume, jump, quick, stop_after
        )
        history = pandas.read_csv(os.path.join(folder_out, "history.csv"))
        fields = pandas.read_csv(io.StringIO(surface))
        cycles, fatigue = (_table(folder_out, name) for name in ("cycles.csv", "fatigue.csv"))
        stresses = pandas.read_csv(io.StringIO(stresses)) if stresses else pandas.DataFrame()
    finally:
        if temporary:
            shutil.rmtree(folder_out, ignore_errors=True)
    return Result(history, fields, cycles, fatigue, stresses, summary, None if temporary else pathlib.Path(folder_out))


def _table(folder, name):
    """The CSV file `name` of a run folder as a DataFrame (empty when the run wrote none)."""
    path = os.path.join(folder, name)
    return pandas.read_csv(path) if os.path.exists(path) else pandas.DataFrame()
