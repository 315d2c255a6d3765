"""What libcosim logs in every run that is no fault, hidden from the console and counted."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile

#: what libcosim logs in every run that is no fault: its FMI Library asks for a start value
#: on the independent variable `time`, which FMI 2.0 forbids (fmpy's validator agrees)
KNOWN_NOISE = "[FMI Library: FMI2XML] Start attribute is required"
NOISE_NOTE = (
    "libcosim's FMI Library logged '" + KNOWN_NOISE + "' {n} time(s), hidden: a false alarm "
    "about the variable time, on which FMI 2.0 forbids a start value"
)


@contextlib.contextmanager
def known_noise_hidden(info: dict):
    """Run a block with file descriptors 1 and 2 (where libcosim's C++ logs: its console
    sink writes to stdout) captured; afterwards every captured line goes back to its stream
    but KNOWN_NOISE, whose count goes to info["noise"]."""
    streams = ((1, sys.stdout), (2, sys.stderr))
    for _, stream in streams:
        stream.flush()
    saved = [(fd, stream, os.dup(fd), tempfile.TemporaryFile()) for fd, stream in streams]
    for fd, _, _, tmp in saved:
        os.dup2(tmp.fileno(), fd)
    try:
        yield
    finally:
        n = 0
        for fd, stream, copy, tmp in saved:
            os.dup2(copy, fd)
            os.close(copy)
            tmp.seek(0)
            for line in tmp.read().decode("utf-8", "replace").splitlines(keepends=True):
                if KNOWN_NOISE in line:
                    n += 1
                else:
                    stream.write(line)
            stream.flush()
            tmp.close()
        info["noise"] = info.get("noise", 0) + n
