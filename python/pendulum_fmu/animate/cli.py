"""`pendulum-fmu animate CSV`: an animated GIF (an MP4 where ffmpeg is present) and a strip
PNG of a result CSV; see pendulum_fmu.animate."""

from __future__ import annotations

import argparse

from pendulum_fmu import argtypes, paths
from pendulum_fmu.animate.drawing import (
    ColumnsError,
    default_l,
    load,
    write_gif,
    write_mp4,
    write_strip,
)

COLUMNS = ("time", "x", "theta|phi")
MAX_STRIP_FRAMES = 40  # a strip is one row of frames, 170 px each
MAX_FRAMES = 10_000  # about 0.1 s of drawing each


def configure(ap):
    import pendulum_fmu.animate as package

    ap.description = package.__doc__
    ap.formatter_class = argparse.RawDescriptionHelpFormatter
    ap.add_argument("csv", type=argtypes.path, help="result CSV (time, x, theta or phi [, F])")
    ap.add_argument(
        "--out", type=argtypes.path, default=None, help="GIF to write (default: CSV with .gif)"
    )
    ap.add_argument(
        "--l",
        type=argtypes.positive,
        default=None,
        help="pivot to centre of mass (m), as the model's l (default: the FMU's)",
    )
    ap.add_argument(
        "--fmu",
        type=argtypes.pendulum_fmu_file,
        default=None,
        help="the pendulum FMU whose l is the default (default: the built one)",
    )
    ap.add_argument("--fps", type=argtypes.positive, default=25.0)
    ap.add_argument(
        "--speed", type=argtypes.positive, default=1.0, help="playback speed (1 = real time)"
    )
    ap.add_argument(
        "--dpi", type=argtypes.count(10, 600), default=80, help="10 to 600 (default 80)"
    )
    ap.add_argument(
        "--view",
        choices=("auto", "follow", "fixed"),
        default="auto",
        help="fixed axes over the whole run, or a window following the cart "
        "(auto: follow when the cart travels further than --width)",
    )
    ap.add_argument(
        "--width", type=argtypes.positive, default=2.4, help="width of the following window (m)"
    )
    ap.add_argument(
        "--max-frames",
        type=argtypes.count(2, MAX_FRAMES),
        default=600,
        help=f"at most this many frames, 2 to {MAX_FRAMES} (default 600; when the run is "
        "longer, the frames spread over it and it no longer plays in real time)",
    )
    ap.add_argument(
        "--strip", type=argtypes.path, default=None, help="strip PNG (default OUT_strip.png)"
    )
    ap.add_argument(
        "--strip-frames",
        type=argtypes.count(1, MAX_STRIP_FRAMES),
        default=8,
        help=f"frames of the strip, 1 to {MAX_STRIP_FRAMES} (default 8)",
    )
    ap.add_argument(
        "--mp4", type=argtypes.path, default=None, help="MP4 to write (default OUT with .mp4)"
    )
    ap.add_argument("--no-mp4", action="store_true")
    ap.add_argument("--no-gif", action="store_true")


def command(a) -> int:
    if a.no_mp4 and a.mp4 is not None:
        raise argtypes.UsageError("--mp4", a.mp4, "an MP4 to write, or --no-mp4: not both")
    argtypes.check_csv(a.csv, "csv", COLUMNS)
    try:
        tr = load(a.csv)
    except ColumnsError as e:
        raise argtypes.UsageError("csv", a.csv, f"a CSV of numbers; {e}") from None
    l = a.l
    if l is None:
        fmu = argtypes.check_pendulum_fmu(a.fmu or paths.pendulum_fmu(), "--fmu (or give --l)")
        l = default_l(fmu)
    out = a.out or a.csv.with_suffix(".gif")
    for flag, path, suffix in (
        ("--out", out, ".gif"),
        ("--strip", a.strip, ".png"),
        ("--mp4", a.mp4, ".mp4"),
    ):
        if path is not None:
            argtypes.output_file(path, suffix, flag)
    kw = dict(
        l=l,
        fps=a.fps,
        speed=a.speed,
        dpi=a.dpi,
        view=a.view,
        width=a.width,
        max_frames=a.max_frames,
    )
    if not a.no_gif:
        with paths.replacing(out) as tmp:
            n = write_gif(tr, tmp, **kw)
        print(f"wrote {out} ({n} frames at {a.fps:g} fps, {out.stat().st_size / 1e6:.2f} MB)")
    if not a.no_mp4:
        mp4 = a.mp4 or out.with_suffix(".mp4")
        with paths.replacing(mp4) as tmp:
            n = write_mp4(tr, tmp, **kw)
        if n is None:
            mp4.unlink(missing_ok=True)  # (the writer wrote nothing)
            print("skipping MP4: ffmpeg not found (install ffmpeg for an MP4)")
        else:
            print(f"wrote {mp4} ({n} frames)")
    strip = a.strip or out.with_name(out.stem + "_strip.png")
    with paths.replacing(strip) as tmp:
        write_strip(tr, tmp, l=l, n=a.strip_frames)
    print(f"wrote {strip}")
    return 0
