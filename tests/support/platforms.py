"""The FMUs' binaries for the platforms other than this machine's (tests/test_windows.py,
tests/test_aarch64.py): finding or cross-building FMUs that carry them, the FMI 2.0
functions each must export, and tests/c/run_tutorial.c, the one program both tests run on
the foreign binary (under Wine, under qemu-user).

The FMU under test is $INVERTED_PENDULUM_FMU or target/fmu/InvertedPendulum.fmu when it
carries the platform's binary and binaries/linux64; otherwise both FMUs are built once per
session into a temporary directory with

    cargo run --release -q -p build-fmu -- --target x86_64-unknown-linux-gnu \\
        --target <the platform's target> --out <tmp>

Missing binaries or tools skip with a loud reason; the platform's FMU_REQUIRE_* flag turns
those skips into failures (for a machine that is meant to have the toolchain).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pendulum_fmu import paths
from support import tools

LINUX_TARGET = "x86_64-unknown-linux-gnu"
RUN_TUTORIAL_C = paths.REPO / "tests" / "c" / "run_tutorial.c"
#: the FMUs build-fmu writes side by side, by model identifier
IDENTIFIERS = ("InvertedPendulum", "StateFeedback")

COMMON = """GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment
EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean
GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate
SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative""".split()
MODEL_EXCHANGE = """EnterEventMode NewDiscreteStates EnterContinuousTimeMode CompletedIntegratorStep
SetTime SetContinuousStates GetDerivatives GetEventIndicators GetContinuousStates
GetNominalsOfContinuousStates""".split()
CO_SIMULATION = """SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus
GetRealStatus GetIntegerStatus GetBooleanStatus GetStringStatus""".split()
#: the 44 functions of FMI 2.0 (25 common, 10 Model Exchange, 9 Co-Simulation)
FMI2_FUNCTIONS = ["fmi2" + n for n in COMMON + MODEL_EXCHANGE + CO_SIMULATION]
assert (len(COMMON), len(MODEL_EXCHANGE), len(CO_SIMULATION)) == (25, 10, 9)

#: run_tutorial.c's experiment: 10 s at 1 ms, t = 0 included
N_ROWS = 10001


@dataclass(frozen=True)
class Platform:
    """A platform whose binary build-fmu cross-builds into the FMUs."""

    name: str  # FMU_REQUIRE_<name>=1 turns a skip into a failure
    target: str  # the Rust target triple
    folder: str  # binaries/<folder>
    toolchain: str  # scripts/<toolchain>-toolchain.sh installs what the platform needs
    linker: str  # the cross C compiler (Debian's package `linker_package`)
    linker_package: str
    linker_env: str | None = None  # the variable naming cargo's linker, if it needs one
    timings: dict[str, float] = field(default_factory=dict, compare=False)

    @property
    def flag(self) -> str:
        return f"FMU_REQUIRE_{self.name}"

    @property
    def extension(self) -> str:
        """Of the shared library."""
        return "dll" if self.folder.startswith("win") else "so"

    def missing(self, reason: str):
        tools.missing(self.flag, f"{self.name} BINARY", reason)

    def library(self, identifier: str) -> str:
        """The library's path in the FMU."""
        return f"binaries/{self.folder}/{identifier}.{self.extension}"

    def has_binaries(self, fmu: Path, identifier: str = "InvertedPendulum") -> bool:
        """Does `fmu` carry this platform's library and the linux64 one?"""
        try:
            names = set(zipfile.ZipFile(fmu).namelist())
        except (OSError, zipfile.BadZipFile):
            return False
        return {self.library(identifier), f"binaries/linux64/{identifier}.so"} <= names

    def fmu(self, tmp_path_factory) -> Path:
        """An InvertedPendulum.fmu with both binaries (its siblings are the other FMUs): the
        one under test, or built once into a temporary directory."""
        given = paths.pendulum_fmu()
        if self.has_binaries(given):
            return given
        lacking = []
        if shutil.which("cargo") is None:
            lacking.append("cargo")
        if not tools.rust_target_installed(self.target):
            lacking.append(f"Rust target {self.target} (rustup target add {self.target})")
        if shutil.which(self.linker) is None:
            lacking.append(f"{self.linker} (apt-get install {self.linker_package})")
        if lacking:
            self.missing(
                f"{given} has no binaries/{self.folder} and it cannot be built here; missing: "
                + "; ".join(lacking)
                + f" (run scripts/{self.toolchain}-toolchain.sh)"
            )
        out = tmp_path_factory.mktemp(f"fmu-{self.folder}")
        env = dict(os.environ)
        if self.linker_env:
            env.setdefault(self.linker_env, self.linker)
        cmd = ["cargo", "run", "--release", "-q", "-p", "build-fmu", "--"]
        cmd += ["--target", LINUX_TARGET, "--target", self.target, "--out", str(out)]
        t0 = time.perf_counter()
        r = subprocess.run(
            cmd, cwd=paths.REPO, env=env, capture_output=True, text=True, timeout=1800
        )
        self.timings[f"build-fmu with {LINUX_TARGET} and {self.target}"] = time.perf_counter() - t0
        assert r.returncode == 0, f"build-fmu with {self.target} failed:\n{r.stdout}\n{r.stderr}"
        path = out / "InvertedPendulum.fmu"
        assert self.has_binaries(path), f"build-fmu wrote {path} without both binaries"
        return path

    def fmus(self, fmu: Path) -> list[tuple[Path, str]]:
        """(file, model identifier) of `fmu` and of each FMU beside it with both binaries."""
        found = [(fmu, IDENTIFIERS[0])]
        for ident in IDENTIFIERS[1:]:
            other = fmu.with_name(f"{ident}.fmu")
            if other.is_file() and self.has_binaries(other, ident):
                found.append((other, ident))
        return found


# Platform(name, target, folder, toolchain, linker, linker_package[, linker_env])
WIN64 = Platform(
    "WIN64", "x86_64-pc-windows-gnu", "win64", "windows", "x86_64-w64-mingw32-gcc",
    "gcc-mingw-w64-x86-64",
)  # fmt: skip

#: FMI 2.0.5 (section 2.3) standardizes linux64 for 64-bit x86 only and names the FMI 3.0
#: platform tuples for every other platform (build-fmu/src/fmi2.rs says which importers
#: look where).  The linker is named in the environment (scripts/aarch64-toolchain.sh).
AARCH64 = Platform(
    "AARCH64", "aarch64-unknown-linux-gnu", "aarch64-linux", "aarch64", "aarch64-linux-gnu-gcc",
    "gcc-aarch64-linux-gnu libc6-dev-arm64-cross", "CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER",
)  # fmt: skip


def compile_all(jobs: dict[str, list[str]], timeout: float = 120):
    """Run the compiler command lines of `jobs` concurrently; each must succeed."""
    procs = {
        k: subprocess.Popen(j, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        for k, j in jobs.items()
    }
    for k, p in procs.items():
        out, _ = p.communicate(timeout=timeout)
        assert p.returncode == 0, f"{' '.join(jobs[k])} failed:\n{out}"


def run_tutorial_output(stdout: str) -> tuple[np.ndarray, list[str]]:
    """run_tutorial's rows (t, a, b), N_ROWS of them, and its '#' notes, which must say that
    all 44 functions resolved and that the replay from the serialized state matched."""
    lines = [ln.strip() for ln in stdout.splitlines() if ln.strip()]
    notes = [ln for ln in lines if ln.startswith("#")]
    data = [ln for ln in lines if not ln.startswith("#")]
    assert data and data[0] == "t,x,theta", f"unexpected header {data[:1]!r}"
    assert any("resolved 44 of 44" in n for n in notes), notes
    assert any("fmi2GetVersion=2.0 fmi2GetTypesPlatform=default" in n for n in notes), notes
    assert any("0 mismatching rows" in n for n in notes), notes
    rows = np.array([[float(v) for v in ln.split(",")] for ln in data[1:]])
    assert rows.shape == (N_ROWS, 3), f"{rows.shape[0]} rows, expected {N_ROWS}"
    return rows, notes
