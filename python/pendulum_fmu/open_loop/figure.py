"""The open-loop figure: the cart position, the pendulum's deviation from upright phi
(wrapped into [-180, 180] degrees) and its revolutions, each with a labelled grid."""

from __future__ import annotations

import numpy as np

from pendulum_fmu.angles import wrap
from pendulum_fmu.open_loop.compute import revolutions


def plot(path, res, title_extra=""):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator, MultipleLocator

    t = res["time"]
    fig, (ax1, ax2, ax3) = plt.subplots(
        3, 1, sharex=True, figsize=(9, 8), gridspec_kw={"height_ratios": [1, 1, 0.8]}
    )
    ax1.plot(t, res["x"], color="tab:blue")
    ax1.set_ylabel("cart position x [m]")
    ax1.set_title(
        "Inverted pendulum, open-loop response to a 1 N s impulse (1000 N for 1 ms)" + title_extra
    )
    phi = np.degrees(wrap(res["phi"]))
    # one line per sample, broken where the angle wraps (no vertical jump lines)
    jumps = np.abs(np.diff(phi)) > 180
    phi_plot = phi.copy()
    phi_plot[1:][jumps] = np.nan
    ax2.plot(t, phi_plot, color="tab:red", lw=0.9)
    ax2.set_ylim(-180, 180)
    ax2.yaxis.set_major_locator(MultipleLocator(90))
    ax2.set_ylabel("phi [deg], wrapped\n(deviation from upright:\n0 upright, ±180 hanging)")
    revs = revolutions(res)
    ax3.plot(t, revs, color="tab:purple")
    ax3.yaxis.set_major_locator(MaxNLocator(integer=True, nbins=8))
    ax3.set_ylabel("revolutions\n(theta - theta(0)) / 2 pi")
    ax3.set_xlabel("time [s]")
    for ax in (ax1, ax2, ax3):
        ax.grid(True, which="major", alpha=0.5)
    if t[-1] > t[0]:  # (a run the FMU ended at t = 0 has one point)
        ax3.set_xlim(t[0], t[-1])
    fig.align_ylabels()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
