"""pendulum_fmu.animate (`pendulum-fmu animate`): the frames are drawn where the result says,
and a result without the needed columns is refused with a clear message.

Geometry checked (data coordinates): cart centre = pivot = (x, 0), bob (the pendulum's centre
of mass) = (x + l sin theta, -l cos theta), from the artists of rendered frames and from the
pixel positions of the bob and the cart in the strip PNG.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pendulum_fmu import animate as A
from pendulum_fmu.angles import phi_of
from support import command


def _write(path, cols, data):
    np.savetxt(
        path, np.column_stack(data), delimiter=",", header=",".join(cols), comments="", fmt="%.17g"
    )
    return path


def _swing(n=201, t_end=2.0):
    """A made-up trajectory that moves the cart and turns the pendulum through all angles."""
    t = np.linspace(0.0, t_end, n)
    x = 0.4 * np.sin(1.3 * t) + 0.1 * t
    theta = math.pi + 3.5 * t  # upright at t = 0, then more than a full turn
    F = 5 * np.cos(t)
    return t, x, theta, F


@pytest.fixture
def open_csv(tmp_path):
    t, x, theta, F = _swing()
    return _write(
        tmp_path / "open.csv",
        ("time", "F", "x", "v", "theta", "omega", "phi"),
        (t, F, x, np.gradient(x, t), theta, np.full_like(t, 3.5), theta - math.pi),
    )


@pytest.fixture
def closed_csv(tmp_path):
    t, x, theta, F = _swing()
    phi = phi_of(theta)  # wrapped, as the closed-loop master writes it
    return _write(tmp_path / "closed.csv", ("time", "x", "phi", "F"), (t, x, phi, F))


def _expected(row, l):
    th = row["theta"]
    return (row["x"], 0.0), (row["x"] + l * math.sin(th), -l * math.cos(th))


def test_frame_geometry_from_theta_and_from_phi():
    l = 0.37
    for th in (0.0, 0.3, math.pi, -2.0, 7.5):
        g = A.frame_geometry({"x": 1.25, "theta": th}, l)
        cart, bob = _expected({"x": 1.25, "theta": th}, l)
        assert g["cart"] == cart and g["pivot"] == cart
        assert g["bob"] == pytest.approx(bob, abs=1e-15)
        assert math.hypot(g["bob"][0] - 1.25, g["bob"][1]) == pytest.approx(l, abs=1e-15)
        gp = A.frame_geometry({"x": 1.25, "phi": th - math.pi}, l)
        assert gp["bob"] == pytest.approx(g["bob"], abs=1e-12)
    up = A.frame_geometry({"x": 0.0, "theta": math.pi}, 0.3)["bob"]
    assert up == pytest.approx((0.0, 0.3), abs=1e-15)  # upright: the bob above the pivot
    down = A.frame_geometry({"x": 0.0, "theta": 0.0}, 0.3)["bob"]
    assert down == pytest.approx((0.0, -0.3), abs=1e-15)


@pytest.mark.parametrize("which", ["open_csv", "closed_csv"])
@pytest.mark.parametrize("view", ["follow", "fixed"])
def test_rendered_frames_are_drawn_at_the_result_positions(request, which, view):
    tr = A.load(request.getfixturevalue(which))
    l = 0.3
    an = A.make_animation(tr, l=l, fps=25, view=view)
    try:
        assert len(an.idx) == 51  # 2 s at 25 fps, real time
        assert np.all(np.diff(tr.time[an.idx]) == pytest.approx(0.04, abs=1e-9))
        for k in (0, 7, 23, len(an.idx) - 1):
            an.update(k)
            an.fig.canvas.draw()
            row = tr.row(int(an.idx[k]))
            cart, bob = _expected(row, l)
            d = an.scene.artist_data()
            assert d["cart"] == pytest.approx(cart, abs=1e-12)
            assert d["pivot"] == pytest.approx(cart, abs=1e-12)
            assert d["bob"] == pytest.approx(bob, abs=1e-12)
            assert d["rod_end"] == pytest.approx(bob, abs=1e-12)
            assert f"t = {row['time']:6.3f} s" in d["label"]
            lo, hi = an.scene.ax.get_xlim()
            assert lo < cart[0] < hi and lo < bob[0] < hi  # in view
    finally:
        an.close()


def test_strip_png_pixels(open_csv, tmp_path):
    import matplotlib.image as mpimg

    tr = A.load(open_csv)
    png = tmp_path / "strip.png"
    frames = A.write_strip(tr, png, l=0.3, n=6)
    img = mpimg.imread(png)[:, :, :3]
    red = (img[:, :, 0] > 0.9) & (img[:, :, 1] < 0.2) & (img[:, :, 2] < 0.2)
    blue = np.all(np.abs(img - np.array([0x1F, 0x77, 0xB4]) / 255) < 0.04, axis=2)
    rows, cols = np.nonzero(red)
    claimed = np.zeros(rows.size, bool)
    assert len(frames) == 6
    for f in frames:
        cart, bob = _expected(f["row"], 0.3)
        assert f["artists"]["bob"] == pytest.approx(bob, abs=1e-12)
        assert f["artists"]["cart"] == pytest.approx(cart, abs=1e-12)
        u, v = f["pixels"]["bob"]
        near = (np.abs(cols - u) < 12) & (np.abs(rows - v) < 12)
        assert near.sum() > 10, f"no bob drawn near pixel {(u, v)} at t = {f['row']['time']}"
        assert cols[near].mean() == pytest.approx(u, abs=1.0)
        assert rows[near].mean() == pytest.approx(v, abs=1.0)
        claimed |= near
        cu, cv = f["pixels"]["cart"]
        br, bc = np.nonzero(blue[int(cv) - 15 : int(cv) + 16, int(cu) - 25 : int(cu) + 26])
        assert br.size > 50, "no cart box around its pixel position"
        assert bc.mean() + int(cu) - 25 == pytest.approx(cu, abs=3.0)  # the rod covers a little
        assert br.mean() + int(cv) - 15 == pytest.approx(cv, abs=3.0)
    assert claimed.all(), "red pixels where no bob should be"


def _cli(*args):
    return command("animate", *map(str, args), timeout=120)


def test_cli_writes_gif_and_strip(closed_csv, tmp_path):
    from PIL import Image

    out = tmp_path / "a.gif"
    p = _cli(closed_csv, "--out", out, "--fps", "10", "--dpi", "50")
    assert p.returncode == 0, p.stderr
    assert out.is_file() and (tmp_path / "a_strip.png").is_file()
    with Image.open(out) as im:
        assert im.n_frames == 21  # 2 s at 10 fps
    if "skipping MP4" in p.stdout:
        assert not out.with_suffix(".mp4").exists()
    else:
        assert out.with_suffix(".mp4").is_file()


def test_cli_on_what_open_loop_writes(fmu_file, open_loop_run, tmp_path):
    """`pendulum-fmu animate results/open_loop.csv --out results/open_loop.gif` on the
    output of `pendulum-fmu open-loop` (here in a temporary folder, fewer frames): the rod
    is the model's l = 0.3 m, read from the FMU."""
    from PIL import Image

    r, results = open_loop_run
    assert r.returncode == 0, r.stderr
    out = tmp_path / "open_loop.gif"
    p = _cli(
        results / "open_loop.csv", "--out", out, "--max-frames", "30", "--dpi", "40", "--no-mp4"
    )
    assert p.returncode == 0, p.stderr
    with Image.open(out) as im:
        assert im.n_frames == 30
    tr = A.load(results / "open_loop.csv")
    an = A.make_animation(tr, l=A.default_l(fmu_file), max_frames=30)
    an.update(29)
    row = tr.row(int(an.idx[29]))
    assert row["time"] == 10.0
    assert an.scene.artist_data()["bob"] == pytest.approx(_expected(row, 0.3)[1], abs=1e-12)
    an.close()


@pytest.mark.parametrize(
    "cols, missing",
    [
        (("time", "x", "v"), ["theta (or phi)"]),
        (("t", "x", "theta"), ["time"]),
        (("time", "pos", "phi", "F"), ["x"]),
        (("time", "F"), ["x", "theta (or phi)"]),
    ],
)
def test_cli_refuses_a_result_without_the_columns(tmp_path, cols, missing):
    f = _write(tmp_path / "bad.csv", cols, [np.linspace(0, 1, 5)] * len(cols))
    out = tmp_path / "bad.gif"
    p = _cli(f, "--out", out)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert "missing column(s) " + ", ".join(missing) in p.stderr, p.stderr
    assert not out.exists()
    with pytest.raises(A.ColumnsError):
        A.load(f)
