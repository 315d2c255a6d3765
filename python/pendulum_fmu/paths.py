"""Where things are: the repository, the built FMUs, the results folder.

The one place for file locations.  The FMUs are those `cargo run --release -p build-fmu`
writes into target/fmu/ of the repository; the environment overrides them:

  PENDULUM_FMU_DIR        the folder of the built FMUs (default: REPO/target/fmu)
  INVERTED_PENDULUM_FMU   the pendulum FMU itself (default: PENDULUM_FMU_DIR/InvertedPendulum.fmu)

The FMI 3.0 FMUs are in PENDULUM_FMU_DIR/fmi3/.

The functions read the environment when called, so a test or a worker can set it first.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

#: The repository: the package lives in REPO/python/pendulum_fmu (installed editable).
REPO = Path(__file__).resolve().parents[2]

BUILD_HINT = "build it with `cargo run --release -p build-fmu`"


def fmu_dir() -> Path:
    """The folder of the built FMUs: $PENDULUM_FMU_DIR or REPO/target/fmu."""
    return Path(os.environ.get("PENDULUM_FMU_DIR", REPO / "target" / "fmu")).resolve()


def pendulum_fmu() -> Path:
    """InvertedPendulum.fmu: $INVERTED_PENDULUM_FMU or fmu_dir()/InvertedPendulum.fmu."""
    given = os.environ.get("INVERTED_PENDULUM_FMU")
    return Path(given).resolve() if given else fmu_dir() / "InvertedPendulum.fmu"


def controller_fmu() -> Path:
    """StateFeedback.fmu, the LQR controller of the closed loop."""
    return fmu_dir() / "StateFeedback.fmu"


def fmi3_dir() -> Path:
    """The folder of the FMI 3.0 FMUs (the same binaries, FMI 3.0 model descriptions)."""
    return fmu_dir() / "fmi3"


def pendulum_fmu3() -> Path:
    """InvertedPendulum.fmu as FMI 3.0."""
    return fmi3_dir() / "InvertedPendulum.fmu"


def controller_fmu3() -> Path:
    """StateFeedback.fmu as FMI 3.0."""
    return fmi3_dir() / "StateFeedback.fmu"


def ssp_file() -> Path:
    """ClosedLoop.ssp: both FMUs and systems/ClosedLoop/SystemStructure.ssd."""
    return fmu_dir() / "ClosedLoop.ssp"


def results_dir() -> Path:
    """Where the commands write by default: REPO/results."""
    return REPO / "results"


def missing(*files: Path) -> str | None:
    """A message naming the first file that does not exist, or None when all do."""
    for f in files:
        if not Path(f).is_file():
            return f"FMU not found: {f} ({BUILD_HINT})"
    return None


@contextlib.contextmanager
def replacing(path):
    """A temporary file beside `path` (the same suffix, so that writers that go by it still
    do) to write into; it replaces `path` when the block ends, and is removed when the block
    raises.  So a file is either whole or not there: never half-written."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
