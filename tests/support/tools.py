"""The programs the tests drive besides fmpy and libcosim (qemu-user, fmi-sim, the FMU
Compliance Checker, fmusim, the Rust cross targets): where they are, and the loud skip when one is
missing.

scripts/windows-toolchain.sh, scripts/aarch64-toolchain.sh and scripts/importers-toolchain.sh
install them; the slow builds are cached under ${XDG_CACHE_HOME:-~/.cache}/inverted-pendulum-fmu/.
scripts/test exports where they are and a FMU_REQUIRE_<TOOL>=1 flag for each one that was
installed: with the flag set, a missing tool fails the test instead of skipping it, so CI
never skips silently.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
from pathlib import Path
from typing import NoReturn

import pytest

from pendulum_fmu.paths import REPO

#: the FMU Compliance Checker's vendored sources (on no registry)
THIRDPARTY = REPO / "tests" / "importers" / "thirdparty"
#: as pinned in scripts/importers-toolchain.sh
FMI_SIM_VERSION = "0.7.0"
FMUSIM_VERSION = "0.8.0"


def shared_thirdparty() -> Path:
    """The project's shared/thirdparty/ beside the clone (fmusim's sources), or
    $SHARED_THIRDPARTY: where scripts/importers-toolchain.sh builds fmusim from."""
    return Path(os.environ.get("SHARED_THIRDPARTY") or REPO.parent / "shared" / "thirdparty")


def missing(flag: str, what: str, reason: str) -> NoReturn:
    """Skip with a loud reason, or fail when the environment variable `flag` is 1."""
    text = f"!!! {what} NOT TESTED: {reason}"
    if os.environ.get(flag) == "1":
        pytest.fail(f"{text} ({flag}=1)", pytrace=False)
    pytest.skip(text)


def cache_dir() -> Path:
    """Where the toolchain scripts cache their builds, outside the clone."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "inverted-pendulum-fmu"


def executable(*candidates) -> str | None:
    """The first candidate (None and empty ones passed over) that is an executable file."""
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return str(c)
    return None


def found(path: str | None, flag: str, what: str, looked: str) -> str:
    """path, or the loud skip (a failure with `flag` set) naming where it was looked for."""
    if path is None:
        missing(flag, what, f"not found: {looked}")
    return path


def fmi_sim() -> str:
    """$FMI_SIM, the cached build of scripts/importers-toolchain.sh, or fmi-sim on PATH."""
    cached = cache_dir() / f"fmi-sim-{FMI_SIM_VERSION}-O0" / "bin" / "fmi-sim"
    exe = executable(os.environ.get("FMI_SIM"), cached, shutil.which("fmi-sim"))
    looked = f"$FMI_SIM, {cached}, PATH; run scripts/importers-toolchain.sh"
    return found(exe, "FMU_REQUIRE_FMI_SIM", f"FMI-SIM {FMI_SIM_VERSION}", looked)


def fmucheck_key() -> str:
    """The cache key of the checker's build: the hash scripts/importers-toolchain.sh uses."""
    h = hashlib.sha256()
    for name in ("FMUComplianceChecker.tar.gz", "fmi-library-2.0.3.bundle", "build-fmucheck.sh"):
        h.update((THIRDPARTY / name).read_bytes())
    return h.hexdigest()[:16]


def fmucheck() -> str:
    """$FMUCHECK, the cached build of scripts/importers-toolchain.sh, or fmuCheck.linux64 on
    PATH."""
    cached = cache_dir() / f"fmucheck-{fmucheck_key()}" / "fmuCheck.linux64"
    exe = executable(os.environ.get("FMUCHECK"), cached, shutil.which("fmuCheck.linux64"))
    looked = f"$FMUCHECK, {cached}, PATH; run scripts/importers-toolchain.sh"
    return found(exe, "FMU_REQUIRE_FMUCHECK", "FMU COMPLIANCE CHECKER", looked)


def fmusim_key() -> str | None:
    """The cache key of fmusim's build, as scripts/importers-toolchain.sh computes it (the
    hash of build-fmusim.sh and the source tarballs); None without the sources."""
    src = shared_thirdparty()
    files = [src / "build-fmusim.sh", src / f"fmusim-{FMUSIM_VERSION}-src.tar.gz"]
    files += sorted(src.glob("sundials-*.tar.gz")) + sorted(src.glob("libxml2-*.tar.gz"))
    if not all(f.is_file() for f in files) or len(files) < 4:
        return None
    h = hashlib.sha256()
    for f in files:
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def fmusim() -> str:
    """$FMUSIM, the cached build of scripts/importers-toolchain.sh, or fmusim on PATH."""
    key = fmusim_key()
    cached = cache_dir() / f"fmusim-{FMUSIM_VERSION}-{key}" / "fmusim" if key else None
    exe = executable(os.environ.get("FMUSIM"), cached, shutil.which("fmusim"))
    looked = f"$FMUSIM, {cached or 'no sources in ' + str(shared_thirdparty())}, PATH; run "
    looked += "scripts/importers-toolchain.sh"
    return found(exe, "FMU_REQUIRE_FMUSIM", f"FMUSIM {FMUSIM_VERSION}", looked)


def qemu_aarch64() -> str:
    """$QEMU_AARCH64, or qemu-aarch64(-static) on PATH."""
    names = ("qemu-aarch64", "qemu-aarch64-static")
    exe = executable(os.environ.get("QEMU_AARCH64"), *map(shutil.which, names))
    looked = "qemu-aarch64 ($QEMU_AARCH64, PATH; run scripts/aarch64-toolchain.sh)"
    return found(exe, "FMU_REQUIRE_AARCH64", "AARCH64 BINARY", looked)


def rust_target_installed(target: str) -> bool:
    """Is the Rust standard library of `target` installed (rustup)?"""
    try:
        out = subprocess.run(
            ["rustup", "target", "list", "--installed"], capture_output=True, text=True, timeout=60
        ).stdout
    except (OSError, subprocess.TimeoutExpired):
        return False
    return target in out.split()
