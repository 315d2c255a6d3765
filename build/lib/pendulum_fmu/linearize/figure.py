"""The impulse-response figure of the linearisation: the nonlinear FMU against the linear
model."""

from __future__ import annotations

from pendulum_fmu.linearize.compute import OUTPUTS


def plot(path, t, nl, lin, J, op_name, agree):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    labels = ("cart position deviation x [m]", "pendulum angle deviation phi [rad]")
    for k, ax in enumerate(axes):
        ax.plot(t, nl[:, k], color="tab:blue", lw=2, label="nonlinear FMU (fmpy CS, 1 ms)")
        ax.plot(t, lin[:, k], "--", color="tab:orange", lw=1.5, label="linear model, impulse")
        ax.set_ylabel(labels[k])
        ax.grid(True)
        ax.legend(
            loc="best",
            fontsize=8,
            title=f"max |diff| = {100 * agree[f'max_rel_diff_{OUTPUTS[k]}']:.3f} % of peak",
            title_fontsize=8,
        )
    axes[0].set_title(f"Impulse response about the {op_name} equilibrium ({J:g} N s impulse)")
    axes[1].set_xlabel("time [s]")
    axes[1].set_xlim(t[0], t[-1])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
