"""The closed-loop figure: the cart position of every master, each master's difference from
the monolithic reference (log scale: the masters agree to within their coupling, which a
plot of x alone cannot show), and the force F."""

from __future__ import annotations

import numpy as np

from pendulum_fmu.experiments import R_STEP, R_STEP_TIME

FLOOR = 1e-16  # drawn in place of an exact zero on the log scale


def _difference(res, ref, name):
    """|res.name - ref.name| on the points both have (the masters share the grid k h)."""
    k = np.rint(res.t / (ref.t[1] - ref.t[0])).astype(int)
    keep = (k >= 0) & (k < ref.t.size)
    d = np.abs(getattr(res, name)[keep] - getattr(ref, name)[k[keep]])
    return res.t[keep], np.maximum(d, FLOOR)


#: why a master differs from the reference, for the masters that ran (the caption names no
#: other)
WHY = {"libcosim": "F one step late", "ssp": "F one step late", "container": "r one step late"}


def _caption(labels) -> str:
    said = [f"{m}: {WHY[m]}" for m in WHY if any(label.split()[0] == m for label in labels)]
    head = (
        "difference from the monolithic reference (the same plant and control law, "
        "zero-order hold, one scipy integration)"
    )
    return head + (";\n" + ", ".join(said) + " (see pendulum-fmu bench coupling)" if said else "")


def _mark_ends(axes, results):
    """A vertical line and a word where a master's run ended early (the FMU discarded the
    step, the guard stopped it): the plot would otherwise just stop."""
    for name, res in results.items():
        if res.status == "ok" or not res.t.size:
            continue
        end = float(res.t[-1])
        for ax in axes:
            ax.axvline(end, color="tab:red", lw=0.8, ls=":")
        axes[0].annotate(
            f"{name}: {res.status} at t = {end:.4g} s",
            xy=(end, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(-4, -4),
            textcoords="offset points",
            ha="right",
            va="top",
            fontsize=8,
            color="tab:red",
        )


def plot(results: dict, path, reference=None, title_extra="", note=""):
    """results: {label: master.Result}; reference: the monolithic Result (None: no
    difference panels, and `note` says why on the figure)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = 5 if reference is not None else 3
    fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(9, 2.1 * rows + 0.9))
    a_x, a_phi, a_F = axes[0], axes[1], axes[-1]
    styles = ["-", "--", "-.", ":"]
    for i, (name, res) in enumerate(results.items()):
        ls = styles[i % len(styles)]
        lw = 2.6 - 0.5 * i  # the first drawn widest: a master hidden under another shows
        a_x.plot(res.t, res.x, ls, lw=lw, label=name)
        a_phi.plot(res.t, res.phi, ls, lw=lw, label=name)
        a_F.plot(res.t, res.F, ls, lw=lw, label=name)
        if reference is not None:
            for ax, var in ((axes[2], "x"), (axes[3], "phi")):
                t, d = _difference(res, reference, var)
                ax.semilogy(t, d, ls, lw=lw, label=name)
    a_x.axhline(R_STEP, color="grey", lw=0.5, ls="--")
    a_x.set_ylabel("cart position x [m]")
    a_x.legend(fontsize=8, ncol=2, loc="lower right")
    a_phi.set_ylabel("phi [rad]\n(0: upright)")
    if reference is not None:
        axes[2].set_ylabel("|x - x_ref| [m]")
        axes[3].set_ylabel("|phi - phi_ref| [rad]")
        for ax in axes[2:4]:
            ax.set_ylim(bottom=FLOOR)
            ax.grid(True, which="major", alpha=0.4)
        axes[2].set_title(_caption(results), fontsize=9)
        axes[2].legend(fontsize=8, ncol=4, loc="upper right")
    elif note:
        a_phi.set_title(f"no difference panels: {note}", fontsize=9, color="tab:red")
    a_F.set_ylabel("force F [N]\n(on [t, t + h])")
    a_F.set_xlabel("time [s]")
    a_x.set_title(
        f"Closed loop: LQR state feedback, r: 0 -> {R_STEP:g} m at t = {R_STEP_TIME:g} s, "
        "theta(0) = pi + 0.1" + title_extra,
        fontsize=10,
    )
    for ax in (a_x, a_phi, a_F):
        ax.grid(True, alpha=0.3)
    _mark_ends(axes, results)
    fig.align_ylabels()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
