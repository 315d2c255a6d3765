"""The drawing of an animation: the scene, the frames, the GIF, MP4 and strip writers (no
command line); see pendulum_fmu.animate."""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pendulum_fmu import paths

CART_W, CART_H = 0.24, 0.12  # m: the drawn box (the model has no cart size)
BOB_R = 0.025  # m: radius of the drawn centre of mass
BOB_COLOR = "#ff0000"  # pure red, used by nothing else (the tests find it in the PNG)
CART_COLOR = "#1f77b4"
ROD_COLOR = "0.2"


class ColumnsError(ValueError):
    pass


@dataclass
class Trajectory:
    time: np.ndarray
    x: np.ndarray
    theta: np.ndarray
    F: np.ndarray | None = None
    source: str = ""

    def row(self, i: int) -> dict:
        r = {"time": float(self.time[i]), "x": float(self.x[i]), "theta": float(self.theta[i])}
        if self.F is not None:
            r["F"] = float(self.F[i])
        return r


#: |x| the drawing takes (m): the track and its ticks are drawn over the cart's range
X_LIMIT = 1e6


def _header(path: Path) -> list[str]:
    try:
        with open(path, encoding="utf-8") as f:
            header = f.readline().strip()
    except UnicodeDecodeError:
        raise ColumnsError(
            f"{path}: not a text CSV; an animation needs the columns time, x and theta or phi"
        ) from None
    cols = [c.strip() for c in header.split(",")] if header else []
    missing = [c for c in ("time", "x") if c not in cols]
    if "theta" not in cols and "phi" not in cols:
        missing.append("theta (or phi)")
    if missing:
        raise ColumnsError(
            f"{path}: missing column(s) {', '.join(missing)}; an animation needs "
            f"time, x and theta or phi (found: {', '.join(cols) or 'no header'})"
        )
    return cols


def _numbers(path: Path, cols: list[str]) -> np.ndarray:
    """The rows as floats; ColumnsError naming the line (as an editor numbers it, the
    header is line 1) of the first cell that is not a number."""
    rows = []
    with open(path, encoding="utf-8") as f:
        next(f)
        for line_no, line in enumerate(f, start=2):
            if not line.strip():
                continue
            cells = line.rstrip("\r\n").split(",")
            if len(cells) != len(cols):
                raise ColumnsError(
                    f"{path}: line {line_no} has {len(cells)} cells, the header {len(cols)}"
                )
            try:
                rows.append([float(c) for c in cells])
            except ValueError:
                bad = next(c for c in cells if not _is_float(c))
                raise ColumnsError(
                    f"{path}: line {line_no}: {bad.strip()!r} is not a number"
                ) from None
    if not rows:
        raise ColumnsError(f"{path}: no data rows (only the header)")
    return np.array(rows, dtype=float)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def load(path) -> Trajectory:
    """Read a result CSV; raises ColumnsError naming what is missing or wrong: a cell that is
    not a number (its line), a value that is not finite, time not increasing, |x| beyond
    X_LIMIT."""
    path = Path(path)
    cols = _header(path)
    data = _numbers(path, cols)
    col = {c: data[:, i] for i, c in enumerate(cols)}
    theta = col["theta"] if "theta" in col else col["phi"] + math.pi
    for name, values in (("time", col["time"]), ("x", col["x"]), ("theta or phi", theta)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ColumnsError(f"{path}: line {bad[0] + 2}: {name} is not finite")
    steps = np.flatnonzero(np.diff(col["time"]) <= 0)
    if steps.size:
        raise ColumnsError(f"{path}: line {steps[0] + 3}: time does not increase")
    far = np.flatnonzero(np.abs(col["x"]) > X_LIMIT)
    if far.size:
        raise ColumnsError(
            f"{path}: line {far[0] + 2}: |x| = {abs(col['x'][far[0]]):.3g} m, beyond the "
            f"{X_LIMIT:g} m the drawing takes (a run that ran away)"
        )
    return Trajectory(col["time"], col["x"], theta, col.get("F"), str(path))


def default_l(fmu=None) -> float:
    """The model's l: its start value in the pendulum FMU's modelDescription.xml."""
    from pendulum_fmu.fmu import Model

    return Model(fmu or paths.pendulum_fmu(), extract_archive=False).start("l")


def frame_geometry(row, l: float) -> dict:
    """The drawn points of one result row (a mapping with x and theta, or x and phi), in
    data coordinates: cart centre = pivot = (x, 0); bob (centre of mass) at distance l."""
    x = float(row["x"])
    theta = float(row["theta"]) if "theta" in row else float(row["phi"]) + math.pi
    bob = (x + l * math.sin(theta), -l * math.cos(theta))
    return {
        "cart": (x, 0.0),
        "pivot": (x, 0.0),
        "bob": bob,
        "box": (x - CART_W / 2, -CART_H / 2, CART_W, CART_H),
        "theta": theta,
    }


def frame_indices(t: np.ndarray, fps: float, speed: float = 1.0, max_frames: int | None = None):
    """Rows shown: the last sample at or before each frame time t0 + k speed / fps."""
    dt = speed / fps
    n = int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
    capped = bool(max_frames and n > max_frames)
    if capped:
        n, dt = max_frames, (t[-1] - t[0]) / (max_frames - 1)
    ft = t[0] + np.arange(n) * dt
    idx = np.clip(np.searchsorted(t, ft + 1e-9, side="right") - 1, 0, t.size - 1)
    if idx[-1] != t.size - 1 and (t[-1] - ft[-1]) > 0.5 * dt:
        idx = np.append(idx, t.size - 1)
    if capped:  # not real time anyway: a row is shown once, not in a run of equal frames
        idx = np.unique(idx)
    return idx


def track_step(length: float) -> float:
    """The spacing of the track's tick marks (m) over a long track: 2 m, or a power of ten
    so that there are at most MAX_TICKS of them (a run that went far draws no millions of
    marks)."""
    if length / 2.0 <= MAX_TICKS:
        return 2.0
    return 10.0 ** math.ceil(math.log10(length / MAX_TICKS))


MAX_TICKS = 5000


class Scene:
    """One axes with the track, the cart, the rod, the bob and the time label.  draw(row)
    places them from frame_geometry(row, l); artist_data() reads the positions back."""

    def __init__(
        self,
        ax,
        l: float,
        x_range: tuple[float, float],
        view: str = "fixed",
        width: float = 2.4,
        small: bool = False,
    ):
        from matplotlib.patches import Circle, Rectangle

        self.ax, self.l, self.view, self.width = ax, l, view, width
        lo, hi = x_range
        self.ylim = (-l - 2 * BOB_R - 0.05, l + 2 * BOB_R + (0.05 if small else 0.22))
        ax.set_aspect("equal")
        ax.set_ylim(*self.ylim)
        if view == "fixed":
            ax.set_xlim(lo - l - CART_W, hi + l + CART_W)
        span = (min(lo, hi) - l - 10 * width, max(lo, hi) + l + 10 * width)
        ax.plot(span, (-CART_H / 2, -CART_H / 2), color="0.4", lw=1.5, zorder=1)  # the track
        step = 0.5 if (hi - lo) + width < 20 else track_step(span[1] - span[0])
        ticks = np.arange(math.floor(span[0] / step) * step, span[1] + step, step)
        ax.vlines(ticks, -CART_H / 2 - 0.03, -CART_H / 2, color="0.5", lw=0.8, zorder=1)
        ax.set_yticks([])
        ax.set_xlabel("x [m]", fontsize=8 if small else 9)
        ax.tick_params(labelsize=8)
        if small:  # a strip's frames sit side by side: few ticks, so neighbours' do not meet
            from matplotlib.ticker import MaxNLocator

            ax.xaxis.set_major_locator(MaxNLocator(nbins=3))
        self.box = Rectangle(
            (0, 0), CART_W, CART_H, facecolor=CART_COLOR, edgecolor="k", lw=0.8, zorder=2
        )
        ax.add_patch(self.box)
        (self.rod,) = ax.plot(
            [0, 0],
            [0, 0],
            color=ROD_COLOR,
            lw=2.5 if not small else 1.8,
            solid_capstyle="round",
            zorder=3,
        )
        self.bob = Circle((0, 0), BOB_R, facecolor=BOB_COLOR, edgecolor="none", zorder=4)
        ax.add_patch(self.bob)
        self.small = small
        self.label = (
            ax.set_title("", fontsize=7, family="monospace")
            if small
            else ax.text(
                0.02, 0.96, "", transform=ax.transAxes, va="top", fontsize=9, family="monospace"
            )
        )

    def draw(self, row) -> dict:
        g = frame_geometry(row, self.l)
        bx, by, w, h = g["box"]
        self.box.set_xy((bx, by))
        self.box.set_width(w)
        self.box.set_height(h)
        (px, py), (qx, qy) = g["pivot"], g["bob"]
        self.rod.set_data([px, qx], [py, qy])
        self.bob.set_center((qx, qy))
        if self.view == "follow":
            self.ax.set_xlim(px - self.width / 2, px + self.width / 2)
        text = f"t = {row['time']:6.3f} s" if "time" in row else ""
        if "F" in row:  # (a strip's frame: on a line of its own, a fixed width)
            F = f"{(round(row['F'], 2) or 0.0):+7.2f}" if self.small else f"{row['F']:.4g}"
            text += "\n" + f"F = {F} N"
        self.label.set_text(text)
        return g

    def artist_data(self) -> dict:
        """Where the artists are now, in data coordinates."""
        bx, by = self.box.get_xy()
        xs, ys = self.rod.get_data()
        return {
            "cart": (bx + self.box.get_width() / 2, by + self.box.get_height() / 2),
            "pivot": (float(xs[0]), float(ys[0])),
            "rod_end": (float(xs[1]), float(ys[1])),
            "bob": tuple(map(float, self.bob.center)),
            "label": self.label.get_text(),
        }

    def artists(self):
        return self.box, self.rod, self.bob, self.label


def choose_view(tr: Trajectory, view: str, width: float, l: float) -> str:
    if view != "auto":
        return view
    return "fixed" if (tr.x.max() - tr.x.min()) + 2 * l < width else "follow"


@dataclass
class Animation:
    fig: object
    anim: object  # matplotlib FuncAnimation
    scene: Scene
    idx: np.ndarray  # the result row shown in each frame
    update: object  # update(k): draw frame k (what the writers call)

    def close(self):
        """Close the figure of an animation that was drawn frame by frame, not saved."""
        import matplotlib.pyplot as plt

        self.anim._draw_was_started = True  # no "deleted without rendering" warning
        plt.close(self.fig)


def make_animation(
    tr: Trajectory, l: float, fps=25.0, speed=1.0, dpi=80, view="auto", width=2.4, max_frames=600
) -> Animation:
    """The animation, not yet saved: .update(k) draws frame k, .scene.artist_data() reads the
    drawn positions back."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    view = choose_view(tr, view, width, l)
    idx = frame_indices(tr.time, fps, speed, max_frames)
    fig, ax = plt.subplots(figsize=(6.4, 2.9), dpi=dpi)
    scene = Scene(ax, l, (float(tr.x.min()), float(tr.x.max())), view, width)
    ax.set_title(f"{Path(tr.source).name}: rod pivot -> centre of mass, l = {l:g} m", fontsize=9)
    fig.subplots_adjust(left=0.03, right=0.98, bottom=0.17, top=0.9)

    def update(k):
        scene.draw(tr.row(int(idx[k])))
        return scene.artists()

    anim = FuncAnimation(fig, update, frames=len(idx), interval=1000.0 / fps, blit=False)
    return Animation(fig, anim, scene, idx, update)


def write_gif(tr, path, fps=25.0, **kw):
    import matplotlib.pyplot as plt
    from matplotlib.animation import PillowWriter

    a = make_animation(tr, fps=fps, **kw)
    a.anim.save(str(path), writer=PillowWriter(fps=fps))
    plt.close(a.fig)
    return len(a.idx)


def write_mp4(tr, path, fps=25.0, **kw):
    """Returns the frame count, or None when ffmpeg is missing."""
    import matplotlib.pyplot as plt
    from matplotlib import animation

    if not animation.writers.is_available("ffmpeg") and shutil.which("ffmpeg") is None:
        return None
    a = make_animation(tr, fps=fps, **kw)
    a.anim.save(str(path), writer=animation.FFMpegWriter(fps=fps, bitrate=800))
    plt.close(a.fig)
    return len(a.idx)


def strip_indices(tr: Trajectory, n: int):
    ft = np.linspace(tr.time[0], tr.time[-1], n)
    return np.clip(np.searchsorted(tr.time, ft + 1e-9, side="right") - 1, 0, tr.time.size - 1)


def write_strip(tr: Trajectory, path, l: float, n=8, dpi=100, width=1.2):
    """A row of n frames at evenly spaced times, each following the cart (the x axis is
    labelled in metres).  Returns, per frame, the row, the geometry, the artist data and the
    pixel positions (PNG coordinates: column, row from the top) of the cart centre and bob."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    idx = strip_indices(tr, n)
    fig, axes = plt.subplots(1, n, figsize=(1.7 * n, 2.3), dpi=dpi, squeeze=False)
    scenes = []
    for ax, i in zip(axes[0], idx):
        sc = Scene(ax, l, (float(tr.x.min()), float(tr.x.max())), "follow", width, small=True)
        row = tr.row(int(i))
        g = sc.draw(row)
        scenes.append((row, g, sc))
    fig.suptitle(
        f"{Path(tr.source).name}: l = {l:g} m, rod from the pivot to the centre of mass", fontsize=8
    )
    fig.tight_layout(w_pad=1.2)
    fig.canvas.draw()
    H = fig.canvas.get_width_height()[1]
    out = []
    for row, g, sc in scenes:
        px = {}
        for key in ("cart", "bob"):
            u, v = sc.ax.transData.transform(g[key])
            px[key] = (float(u), float(H - v))
        out.append({"row": row, "geometry": g, "artists": sc.artist_data(), "pixels": px})
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return out
