"""The FMUs' Linux aarch64 binary: its ELF tables, and the tutorial run under qemu-user
against the x86_64 binary, bit for bit.

The FMU under test is $INVERTED_PENDULUM_FMU or target/fmu/InvertedPendulum.fmu when it
carries binaries/aarch64-linux and binaries/linux64; otherwise both FMUs are built once per
session (support.platforms; scripts/aarch64-toolchain.sh installs what that
needs: the Rust target, Debian's gcc-aarch64-linux-gnu with libc6-dev-arm64-cross, and
qemu-user).

The folder is `aarch64-linux`: FMI 2.0.5 (section 2.3) standardizes linux64 for 64-bit
x86 only and names the FMI 3.0 platform tuples for every other platform
(build-fmu/src/fmi2.rs says which importers look where).

- test_aarch64_libraries: pyelftools reads both libraries: ELF64, little endian, machine
  AArch64; the dynamic symbol table defines all 44 FMI 2.0 functions; DT_NEEDED names only
  glibc's own libraries (libc, libm, libgcc_s, the loader).
- test_qemu_tutorial_matches_x86_64: tests/c/run_tutorial.c (the program
  tests/test_windows.py runs under Wine) is built twice, with aarch64-linux-gnu-gcc and
  with the host's cc.  The aarch64 build runs under qemu-aarch64 on
  binaries/aarch64-linux/InvertedPendulum.so, the x86_64 build natively on
  binaries/linux64/InvertedPendulum.so: same calls, same arguments, the tutorial's
  experiment (10 s at 1 ms, 10001 rows of x and theta).  The rows must be bit-identical.
  Both also match the scipy reference to 1e-8, issue 10's bound for the tutorial (an
  independent check of the run itself; measured about 7e-9).
- test_qemu_controller_matches_the_law: the same program on StateFeedback (input r
  pulsed, outputs F and the input x read back) on both platforms: bit-identical, and
  F = Nbar r computed here.

Missing binaries or tools skip with a loud reason; FMU_REQUIRE_AARCH64=1 turns those
skips into failures (for a CI machine that is meant to have the toolchain).
"""

from __future__ import annotations

import shutil
import subprocess
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from elftools.elf.dynamic import DynamicSection
from elftools.elf.elffile import ELFFile

from pendulum_fmu.fmu import Model
from support import importers, platforms, tools
from support.platforms import AARCH64, FMI2_FUNCTIONS, RUN_TUTORIAL_C

SYSROOT = Path("/usr/aarch64-linux-gnu")
# What the library may link against: glibc and the compiler's runtime, present on every
# glibc-based aarch64 Linux.
SYSTEM_LIBS = {
    "libc.so.6",
    "libm.so.6",
    "libgcc_s.so.1",
    "ld-linux-aarch64.so.1",
    "libdl.so.2",
    "libpthread.so.0",
    "librt.so.1",
}
PULSE = 1000.0  # run_tutorial.c's PULSE_FORCE on step 0
TIMINGS = AARCH64.timings


# --------------------------------------------------------------------------
# fixtures


@pytest.fixture(scope="session")
def a64_fmu(tmp_path_factory) -> Path:
    """An InvertedPendulum.fmu with both Linux binaries (its siblings are the other FMUs)."""
    return AARCH64.fmu(tmp_path_factory)


@pytest.fixture(scope="session")
def unpacked(a64_fmu, tmp_path_factory):
    """{identifier: Model} of every FMU with both binaries, unpacked once."""
    models = {}
    for fmu, ident in AARCH64.fmus(a64_fmu):
        d = tmp_path_factory.mktemp(f"{ident}-unzipped")
        with zipfile.ZipFile(fmu) as z:
            z.extractall(d)
        models[ident] = Model(None, unzipdir=d)
    return models


@pytest.fixture(scope="session")
def qemu():
    q = tools.qemu_aarch64()
    if not (SYSROOT / "lib" / "ld-linux-aarch64.so.1").exists():
        AARCH64.missing(
            f"no aarch64 C library in {SYSROOT} (apt-get install libc6-dev-arm64-cross)"
        )
    return q


@pytest.fixture(scope="session")
def programs(qemu, tmp_path_factory) -> dict[str, Path]:
    """run_tutorial.c built for aarch64 and for this machine."""
    host_cc = shutil.which("cc") or shutil.which("gcc")
    if shutil.which(AARCH64.linker) is None or host_cc is None:
        AARCH64.missing(f"need {AARCH64.linker} and a host C compiler to build {RUN_TUTORIAL_C}")
    d = tmp_path_factory.mktemp("run-tutorial")
    exe = {"aarch64": d / "run_tutorial.aarch64", "x86_64": d / "run_tutorial.x86_64"}
    flags = ["-O2", "-Wall", "-Wextra", "-Werror"]
    cc = {"aarch64": AARCH64.linker, "x86_64": host_cc}
    t0 = time.perf_counter()
    platforms.compile_all(
        {k: [cc[k], *flags, "-o", str(exe[k]), str(RUN_TUTORIAL_C), "-ldl"] for k in exe}
    )
    TIMINGS["compile run_tutorial.c (aarch64 + x86_64)"] = time.perf_counter() - t0
    return exe


# --------------------------------------------------------------------------
# (a) the ELF tables


def elf_tables(path: Path) -> tuple[str, list[str], list[str]]:
    """(e_machine, defined global/weak dynamic function symbols, DT_NEEDED) of an ELF64
    little-endian file."""
    with path.open("rb") as f:
        elf = ELFFile(f)
        assert elf.elfclass == 64 and elf.little_endian, f"{path}: not ELF64 little endian"
        exports = [
            sym.name
            for sym in elf.get_section_by_name(".dynsym").iter_symbols()
            if sym["st_shndx"] != "SHN_UNDEF"
            and sym["st_info"]["bind"] in ("STB_GLOBAL", "STB_WEAK")
            and sym["st_info"]["type"] == "STT_FUNC"
        ]
        needed = [
            tag.needed
            for sec in elf.iter_sections()
            if isinstance(sec, DynamicSection)
            for tag in sec.iter_tags("DT_NEEDED")
        ]
        return elf["e_machine"], exports, needed


def test_aarch64_libraries(a64_fmu, unpacked, figures):
    for ident, m in unpacked.items():
        so = m.unzipdir / AARCH64.library(ident)
        machine, exports, needed = elf_tables(so)
        assert machine == "EM_AARCH64", f"{ident}.so: e_machine {machine}, not AArch64"
        missing = [f for f in FMI2_FUNCTIONS if f not in exports]
        assert not missing, f"{ident}.so does not export: {missing}"
        foreign = [n for n in needed if n not in SYSTEM_LIBS]
        assert not foreign, f"{ident}.so needs non-system libraries: {foreign} (all: {needed})"
        # the x86_64 library beside it: the folders are not mixed up
        x86, _, _ = elf_tables(m.unzipdir / "binaries" / "linux64" / f"{ident}.so")
        assert x86 == "EM_X86_64", f"binaries/linux64/{ident}.so: e_machine {x86}"
        figures(
            f"aarch64 {ident}.so",
            f"{len(exports)} exported functions (44 FMI 2.0 present); needs {', '.join(needed)}",
        )


# --------------------------------------------------------------------------
# (b) the run under qemu-user against the x86_64 binary


def run(programs, qemu, platform: str, m: Model, ident: str, vrs) -> tuple[np.ndarray, list[str]]:
    """run_tutorial on one platform's library: the rows (t, a, b) and the '#' notes."""
    lib = AARCH64.library(ident) if platform == "aarch64" else f"binaries/linux64/{ident}.so"
    tol = m.default_tolerance if m.default_tolerance is not None else 1e-9
    cmd = [str(programs[platform]), str(m.unzipdir / lib), m.guid, "-", *map(str, vrs), repr(tol)]
    if platform == "aarch64":
        cmd = [qemu, "-L", str(SYSROOT), *cmd]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    TIMINGS[f"run_tutorial {ident} on {platform}"] = time.perf_counter() - t0
    assert r.returncode == 0, (
        f"run_tutorial on {platform} failed ({r.returncode}):\n"
        f"stderr:\n{r.stderr[-3000:]}\nstdout tail:\n{r.stdout[-1000:]}"
    )
    return platforms.run_tutorial_output(r.stdout)


def _compare(a64, x86, what, figures):
    """Bit for bit: the same IEEE operations in the same order on both machines; the
    only libm calls (sin, cos) are glibc's, whose results agree on both."""
    same = np.all(a64.view(np.uint64) == x86.view(np.uint64), axis=1)
    diff = np.abs(a64 - x86).max(axis=0)
    figures(f"aarch64 vs x86_64 [{what}]: bit-identical rows", f"{int(same.sum())} of {len(same)}")
    figures(
        f"aarch64 vs x86_64 [{what}]: max |diff| per column", np.array2string(diff, precision=3)
    )
    assert same.all(), (
        f"{what}: {int((~same).sum())} rows differ between aarch64 and x86_64; "
        f"first at t = {a64[np.argmin(same), 0]}, max |diff| {diff}"
    )


def test_qemu_tutorial_matches_x86_64(unpacked, programs, qemu, figures):
    m = unpacked["InvertedPendulum"]
    vrs = [m.vr("F"), m.vr("x"), m.vr("theta")]
    a64, notes_a = run(programs, qemu, "aarch64", m, "InvertedPendulum", vrs)
    x86, notes_x = run(programs, qemu, "x86_64", m, "InvertedPendulum", vrs)
    assert notes_a[-1] == notes_x[-1], f"serialized sizes differ: {notes_a[-1]} / {notes_x[-1]}"
    _compare(a64, x86, "InvertedPendulum", figures)
    # the run itself, against the independent reference (1 ms pulse of 1000 N, 10 s)
    err = importers.tutorial_run_error({"time": a64[:, 0], "x": a64[:, 1], "theta": a64[:, 2]})
    figures("aarch64 tutorial vs scipy reference: max |dx|, |dtheta|", err)
    assert err < 1e-8  # issue 10: the tutorial against the independent reference
    for name, secs in TIMINGS.items():
        figures(f"time: {name}", f"{secs:.2f} s")


def test_qemu_controller_matches_the_law(unpacked, programs, qemu, figures):
    if "StateFeedback" not in unpacked:
        AARCH64.missing(
            "StateFeedback.fmu with both Linux binaries is not beside InvertedPendulum.fmu"
        )
    m = unpacked["StateFeedback"]
    Nbar = m.start("Nbar")
    vrs = [m.vr("r"), m.vr("F"), m.vr("x")]  # pulse r; read F and the input x back
    a64, _ = run(programs, qemu, "aarch64", m, "StateFeedback", vrs)
    x86, _ = run(programs, qemu, "x86_64", m, "StateFeedback", vrs)
    _compare(a64, x86, "StateFeedback", figures)
    # F after each step is the law at that step's inputs: r = PULSE on step 0, then 0; y = 0
    expected = np.where(np.arange(platforms.N_ROWS) == 1, Nbar * PULSE, 0.0)
    assert np.array_equal(a64[:, 1], expected), a64[:3]
    assert np.all(a64[:, 2] == 0.0)
