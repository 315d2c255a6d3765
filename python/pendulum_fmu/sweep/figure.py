"""The heat maps of a sweep over a 2-D grid."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pendulum_fmu.sweep.cases import inputs

#: a metric's unit is that of this input (whose unit comes from the pendulum's variables)
METRIC_UNIT_OF = {
    **dict.fromkeys(("x_end", "max_abs_x"), "x0"),
    **dict.fromkeys(("phi_end", "max_abs_phi", "theta_end"), "phi0"),
    **dict.fromkeys(("F_end", "max_abs_F"), "pulse"),
    **dict.fromkeys(("t_reached", "settling_time"), "h"),
}


def grid_axes(rows, xkey, ykey):
    xs = sorted({float(r[xkey]) for r in rows})
    ys = sorted({float(r[ykey]) for r in rows})
    return np.array(xs), np.array(ys)


def grid_values(rows, xkey, ykey, metric, statuses=("ok", "discard", "diverged")):
    """(xs, ys, Z) with Z[j, i] = metric at (xs[i], ys[j]); NaN where missing or the run's
    status is not in `statuses`."""
    xs, ys = grid_axes(rows, xkey, ykey)
    Z = np.full((ys.size, xs.size), np.nan)
    for r in rows:
        v = r.get(metric, math.nan)
        if r.get("status") not in statuses:
            continue
        try:
            v = float(v)
        except (TypeError, ValueError):
            continue
        Z[np.searchsorted(ys, float(r[ykey])), np.searchsorted(xs, float(r[xkey]))] = v
    return xs, ys, Z


def _edges(c):
    """The cells' edges around the grid values c; an axis of positive values (a mass, a
    length) keeps its cells at or above 0 (two values 0.05 and 0.8 drew cells from -0.33)."""
    if c.size == 1:
        e = np.array([c[0] - 0.5, c[0] + 0.5])
    else:
        mid = (c[1:] + c[:-1]) / 2
        e = np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])
    if c[0] > 0 and e[0] < 0:
        e[0] = 0.0
    return e


def heatmap(rows, xkey, ykey, panels, path, title="", units=None):
    """2-D grid heat map: one panel per (metric, label, cmap, vmin, vmax[, statuses]) (cmap may
    be a list of colours: a discrete map); cells of runs whose status is not in statuses
    (default ok, discard and diverged) are grey; failed runs are crossed, runs ended by
    fmi2Discard dotted, runs ended by the divergence guard marked with a plus."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    units = inputs().units if units is None else units
    xs, ys = grid_axes(rows, xkey, ykey)
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.4), squeeze=False)
    from matplotlib.colors import ListedColormap, LogNorm

    for ax, (metric, label, cmap, vmin, vmax, *rest) in zip(axes[0], panels):
        unit = units.get(METRIC_UNIT_OF.get(metric, ""))
        if label == metric and unit:  # a bare metric name: its unit, from the FMU's
            label = f"{metric} [{unit}]"
        _, _, Z = grid_values(rows, xkey, ykey, metric, *rest)
        norm = None
        if vmin == "log":  # a metric over decades: a logarithmic colour scale
            norm, vmin, vmax = LogNorm(), None, None
        cm_ = ListedColormap(cmap) if isinstance(cmap, list) else plt.get_cmap(cmap)
        cm_ = cm_.with_extremes(bad="0.85")
        mesh = ax.pcolormesh(
            _edges(xs),
            _edges(ys),
            np.ma.masked_invalid(Z),
            cmap=cm_,
            vmin=vmin,
            vmax=vmax,
            norm=norm,
            shading="flat",
        )
        bar = fig.colorbar(mesh, ax=ax, label=label)
        if isinstance(cmap, list) and len(cmap) == 2:
            bar.set_ticks(
                [vmin + (vmax - vmin) / 4, vmax - (vmax - vmin) / 4], labels=["no", "yes"]
            )
        for r in rows:
            if r.get("status") == "failed":
                ax.plot(float(r[xkey]), float(r[ykey]), "kx", ms=5)
            elif r.get("status") == "discard":
                ax.plot(float(r[xkey]), float(r[ykey]), "k.", ms=3)
            elif r.get("status") == "diverged":
                ax.plot(float(r[xkey]), float(r[ykey]), "k+", ms=4, mew=0.6)
        ax.set_xlabel(f"{xkey} [{units[xkey]}]" if xkey in units else xkey)
        ax.set_ylabel(f"{ykey} [{units[ykey]}]" if ykey in units else ykey)
        ax.set_title(label, fontsize=10)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.text(
        0.01,
        0.01,
        "dot: the run ended by fmi2Discard (fell);  plus: diverged (the guard);  "
        "cross: failed run;  grey: no value",
        fontsize=7,
        color="0.3",
    )
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
