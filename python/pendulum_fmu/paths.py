"""Where things are: the repository, the built FMUs, the results folder.

The one place for file locations.  The FMUs are those `cargo run --release -p build-fmu`
writes into target/fmu/ of the repository; the environment overrides them:

  PENDULUM_FMU_DIR        the folder of the built FMUs (default: REPO/target/fmu in a
                          checkout, ./target/fmu of the current folder otherwise)
  INVERTED_PENDULUM_FMU   the pendulum FMU itself (default: PENDULUM_FMU_DIR/InvertedPendulum.fmu)

The FMI 3.0 FMUs are in PENDULUM_FMU_DIR/fmi3/.

"A checkout": the package runs from the repository (`pip install -e .`, as
scripts/python-env.sh installs it).  Installed with `pip install .`, the package has no
repository: the FMUs are looked for in ./target/fmu of the current folder (the checkout the
package was installed from, or a folder holding a copy) unless PENDULUM_FMU_DIR says where,
and the commands write into ./results of the current folder.  The FMUs are not shipped
inside the package (they are built from the Rust sources, per platform).

Every file is written through `replacing`: whole or not there, with the mode a new file gets
under the user's umask.

The functions read the environment when called, so a test or a worker can set it first.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

#: The repository, when the package runs from one: REPO/python/pendulum_fmu (installed
#: editable).  Installed into site-packages, this is a folder of the Python installation.
REPO = Path(__file__).resolve().parents[2]

BUILD_HINT = (
    "build it with `cargo run --release -p build-fmu` in the repository, "
    "or set PENDULUM_FMU_DIR to the folder of the FMUs"
)


def in_checkout() -> bool:
    """Whether the package runs from the repository (an editable install)."""
    return (REPO / "Cargo.toml").is_file() and (REPO / "python" / "pendulum_fmu").is_dir()


def base() -> Path:
    """The folder the defaults are relative to: the repository in a checkout, else the
    current folder."""
    return REPO if in_checkout() else Path.cwd()


def fmu_dir() -> Path:
    """The folder of the built FMUs: $PENDULUM_FMU_DIR, else base()/target/fmu."""
    given = os.environ.get("PENDULUM_FMU_DIR")
    return Path(given if given else base() / "target" / "fmu").resolve()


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
    """Where the commands write by default: base()/results (the repository's results/ in a
    checkout, ./results of the current folder otherwise)."""
    return base() / "results"


def where() -> str:
    """The lines of --help that say where the FMUs are looked for and the outputs go."""
    return (
        f"FMUs: {fmu_dir()} ($PENDULUM_FMU_DIR, else target/fmu of "
        + ("the repository" if in_checkout() else "the current folder")
        + f").\nOutputs: {results_dir()} unless --out says where ("
        + ("the repository's results/" if in_checkout() else "results/ of the current folder")
        + ")."
    )


def umask() -> int:
    """The process's umask (read without changing it where /proc says it)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    old = os.umask(0o022)  # (elsewhere: set and restore)
    os.umask(old)
    return old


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
    raises (Ctrl-C included).  So a file is either whole or not there: never half-written.
    It gets the mode of a file made by open() under the user's umask (mkstemp's is 0600)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~umask())
    finally:
        os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
