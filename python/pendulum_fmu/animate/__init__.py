"""Animate a cart-pendulum result CSV: the cart as a box on a track, the pendulum as a rod.

Reads any result table with a header row and the columns `time`, `x` and `theta` (angle from
the downward vertical, as `pendulum-fmu open-loop` writes results/open_loop.csv) or `phi`
(the deviation from upright, as `pendulum-fmu closed-loop` and the run traces of
`pendulum-fmu sweep --traces` write: theta = phi + pi).  An `F` column, when present, is
shown.

Geometry (data coordinates, metres, equal axes, y up, the track at y = 0):
  cart centre = pivot = (x, 0); the cart box is drawn around it (CART_W x CART_H: the model
  gives the cart no size, the box is only a marker);
  the rod goes from the pivot to the pendulum's centre of mass, drawn as the bob, at distance
  l, as the model defines l ("length from the pin to the pendulum's centre of mass"):
  bob = (x + l sin theta, -l cos theta).  l is not in the result files: give it with --l
  (default: the start value of l in the pendulum FMU's modelDescription.xml).
  frame_geometry(row, l) computes these points and the drawing uses nothing else;
  Scene.artist_data() reads them back from the drawn artists.

Writes an animated GIF (matplotlib's PillowWriter; played in real time at --fps, frames
decimated to that rate), an MP4 beside it where ffmpeg is present (skipped with a message
otherwise), and a still "strip" PNG of --strip-frames frames side by side.  A file without
the needed columns fails with exit code 2 and names the missing ones.

usage:
  pendulum-fmu animate results/open_loop.csv --out results/open_loop.gif
  pendulum-fmu animate results/closed_loop_own.csv --out results/closed_loop.gif --l 0.3
  options: --l L  --fps 25  --speed 1.0  --dpi 80  --view auto|follow|fixed  --width 2.4
           --strip PATH (default OUT with _strip.png)  --strip-frames 8  --mp4 PATH | --no-mp4
           --no-gif  --max-frames 600
  (--l, --fps, --speed, --width: finite and > 0; --dpi, --max-frames, --strip-frames:
  integers in [10, 600], [2, 10000] and [1, 40]; --mp4 or --no-mp4, not both; the CSV's
  cells numbers, finite, time increasing, |x| <= 1e6 m; a refused argument or file: one line
  on stderr, exit 2, nothing written)

A run longer than --max-frames frames at --fps is spread over that many frames (each row
shown once: it no longer plays in real time).

Modules: drawing (the scene, the frames and the writers), cli (the command).
"""

from pendulum_fmu.animate.drawing import (
    BOB_COLOR,
    BOB_R,
    CART_COLOR,
    CART_H,
    CART_W,
    ROD_COLOR,
    Animation,
    ColumnsError,
    Scene,
    Trajectory,
    choose_view,
    default_l,
    frame_geometry,
    frame_indices,
    load,
    make_animation,
    strip_indices,
    write_gif,
    write_mp4,
    write_strip,
)

__all__ = [
    "BOB_COLOR",
    "BOB_R",
    "CART_COLOR",
    "CART_H",
    "CART_W",
    "ROD_COLOR",
    "Animation",
    "ColumnsError",
    "Scene",
    "Trajectory",
    "choose_view",
    "default_l",
    "frame_geometry",
    "frame_indices",
    "load",
    "make_animation",
    "strip_indices",
    "write_gif",
    "write_mp4",
    "write_strip",
]
