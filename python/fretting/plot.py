"""The fretting map of a sweep (matplotlib): each run a marker of its regime at its two
grid values, and the worn volume's contours (and the largest SWT parameter's, the
cracking axis, when the sweep has it) where the runs form a grid."""

MARKERS = {
    "partial slip": ("o", "#1f77b4"),
    "mixed slip": ("D", "#ff7f0e"),
    "gross slip": ("s", "#d62728"),
    "normal loading": ("^", "#7f7f7f"),
    None: ("x", "#000000"),
}


def fretting_map(table, x=None, y=None, volume="worn_volume_m3", cracking="max_swt_Pa", ax=None, path=None):
    """Draws the regime of each run of `table` (`fretting.sweep`'s) over the grid keys
    `x` and `y` (default: the sweep's first two) with the worn volume's contours (log
    scale, labelled in m^3) and, where the table has the column `cracking` (the
    sweep's largest SWT parameter, with `[output.fatigue]` in the scene), its contours
    too (dashed, labelled in Pa), when the runs fill a grid of at least 2 x 2; returns
    the figure, also saved to `path` (PNG) when given."""
    import matplotlib

    if ax is None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    import numpy as np

    grid = table.attrs.get("grid", [])
    x = x or grid[0]
    y = y or (grid[1] if len(grid) > 1 else None)
    if y is None:
        raise ValueError("a fretting map needs two grid keys: give y")
    fig = ax.figure if ax is not None else plt.figure(figsize=(6.4, 4.8))
    ax = ax or fig.add_subplot()
    for name, (marker, colour) in MARKERS.items():
        rows = table[table["regime"].isna()] if name is None else table[table["regime"] == name]
        if len(rows):
            ax.scatter(rows[x], rows[y], marker=marker, c=colour, s=60, label=name or "no cycles", zorder=3)
    xs, ys = sorted(set(table[x])), sorted(set(table[y]))
    for column, colour, style, unit in ((volume, "0.4", "solid", "m³"), (cracking, "#2ca02c", "dashed", "Pa")):
        grid = table.pivot_table(index=y, columns=x, values=column) if column in table else None
        if grid is not None and len(xs) >= 2 and len(ys) >= 2 and grid.notna().all().all() and (grid.values > 0).all():
            c = ax.contour(xs, ys, np.log10(grid.values), colors=colour, linewidths=0.8, linestyles=style, zorder=2)
            ax.clabel(c, fmt=lambda v, unit=unit: f"{10 ** v:.1e} {unit}", fontsize=7)
    for axis, values in ((ax.set_xlim, xs), (ax.set_ylim, ys)):
        pad = 0.08 * ((values[-1] - values[0]) or abs(values[0]) or 1.0)
        axis(values[0] - pad, values[-1] + pad)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title("fretting map: regime, worn volume" + (" and SWT" if cracking in table else "") + " contours")
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, alpha=0.3)
    if path is not None:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return fig


def contact_run(history, fields, facets, frames, path=None):
    """A run on a host's surface (`fretting.calculix.run`): the normal force against the
    approach, the fretting loop (tangential force against the tangential position, each
    cycle), and the contact pressure and the wear gap at the end on the surface's facets
    (seen along the first node's normal, in its t and o axes, mm); returns the figure,
    also saved to `path` (PNG) when given."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    import matplotlib.tri as mtri
    import numpy as np

    fig, ax = plt.subplots(2, 2, figsize=(10, 8))
    h = history
    ax[0, 0].plot(h["d_n_m"] * 1e6, h["normal_force_N"], ".-")
    ax[0, 0].set(xlabel="indentation d_n (µm)", ylabel="normal force (N)", title="normal loading")
    for cycle, rows in h[h["cycle"] > 0].groupby("cycle"):
        ax[0, 1].plot(rows["d_t_m"] * 1e6, rows["tangential_force_t_N"], lw=0.8, label=f"cycle {cycle}")
    ax[0, 1].set(xlabel="tangential position d_t (µm)", ylabel="tangential force on the counter-body (N)",
                 title="fretting loop")
    if (h["cycle"] > 0).any():
        ax[0, 1].legend(fontsize=7)
    xyz = fields[["x_m", "y_m", "z_m"]].to_numpy()
    t, o = frames[0, 1], frames[0, 2]
    tri = [f[:3] for f in facets] + [[f[0], f[2], f[3]] for f in facets if f[3] >= 0]
    mesh = mtri.Triangulation(xyz @ t * 1e3, xyz @ o * 1e3, tri)
    for a, column, scale, label in ((ax[1, 0], "pressure_Pa", 1e-6, "contact pressure (MPa)"),
                                    (ax[1, 1], "wear_m", 1e6, "wear gap (µm)")):
        c = a.tripcolor(mesh, fields[column].to_numpy() * scale, shading="gouraud", cmap="viridis")
        fig.colorbar(c, ax=a, label=label)
        a.set(xlabel="t (mm)", ylabel="o (mm)", aspect="equal", title=f"{label.split(' (')[0]} at the end")
    for a in ax[0]:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return fig
