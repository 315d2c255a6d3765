"""The FMU's win64 binary: exports, the tutorial run under Wine, the two-platform archive.

The FMU under test is $INVERTED_PENDULUM_FMU or target/fmu/InvertedPendulum.fmu when
it carries binaries/win64 and binaries/linux64; otherwise both FMUs are built once per
session (support.platforms; scripts/windows-toolchain.sh installs what that
needs).

- test_win64_exports: a small PE/COFF parser lists the DLL's export table: all 44
  FMI 2.0 functions (25 common, 10 ME, 9 CS), unprefixed; the import table names only
  Windows system DLLs (the DLL is statically linked: no libgcc/winpthread DLLs).
- test_wine_tutorial_matches_linux: tests/c/run_tutorial.c, cross-compiled with
  x86_64-w64-mingw32-gcc, loads binaries/win64/InvertedPendulum.dll under wine64 (one
  fresh WINEPREFIX per session) and runs the tutorial's open-loop experiment; the same
  call sequence with the same arguments runs on binaries/linux64 through ctypes; the
  trajectories (x, theta at 10001 points) agree to 1e-12.  The stand-in
  bcryptprimitives.dll (tests/windows/bcryptprimitives.c; Wine 8 lacks ProcessPrng,
  which Rust's std imports) is put beside the .exe, never into the FMU.
- test_two_platform_archive: fmpy.validation.validate_fmu finds nothing; zip entries use
  forward slashes, deflate or store, no Zip64, no symlinks, no encryption.

Missing binaries or tools skip with a loud reason; FMU_REQUIRE_WIN64=1 turns those
skips into failures (for a CI machine that is meant to have the toolchain).
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil
import struct
import subprocess
import time
import zipfile
from ctypes import POINTER, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

import pytest

from pendulum_fmu.fmu import Model
from support import platforms
from support.platforms import FMI2_FUNCTIONS, RUN_TUTORIAL_C, WIN64

HERE = Path(__file__).resolve().parent / "windows"
MINGW_GCC = WIN64.linker
TOLERANCE = 1e-12  # max |Windows - Linux| in x and theta

# What a statically linked Rust/mingw DLL may import: Windows itself.
SYSTEM_DLLS = {
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "ucrtbase.dll",
    "userenv.dll",
    "ws2_32.dll",
    "advapi32.dll",
    "bcrypt.dll",
    "bcryptprimitives.dll",
    "user32.dll",
    "shell32.dll",
    "ole32.dll",
    "synchronization.dll",
}

# The tutorial's experiment, as in run_tutorial.c.
STOP, STEP, N_STEPS, HALF, PULSE_WIDTH, PULSE_FORCE = 10.0, 1e-3, 10000, 5000, 1e-3, 1000.0

TIMINGS = WIN64.timings


# --------------------------------------------------------------------------
# tools


def find_wine64() -> str | None:
    """The wine64 loader: $WINE64, wine64 on PATH, or Debian's /usr/lib/wine/wine64."""
    for cand in (
        os.environ.get("WINE64"),
        shutil.which("wine64"),
        "/usr/lib/wine/wine64",
        "/usr/lib64/wine/wine64",
        "/opt/wine-stable/bin/wine64",
    ):
        if cand and os.access(cand, os.X_OK):
            return cand
    return None


def find_wineserver(wine64: str) -> str | None:
    for cand in (str(Path(wine64).with_name("wineserver")), shutil.which("wineserver")):
        if cand and os.access(cand, os.X_OK):
            return cand
    return None


# --------------------------------------------------------------------------
# fixtures (one build, one unpacked FMU, one Wine prefix per session)


@pytest.fixture(scope="session")
def win_fmu(tmp_path_factory) -> Path:
    """An InvertedPendulum.fmu with both binaries (its siblings are the other FMUs)."""
    return WIN64.fmu(tmp_path_factory)


@pytest.fixture(scope="session")
def unpacked(win_fmu, tmp_path_factory):
    d = tmp_path_factory.mktemp("ip-unzipped")
    with zipfile.ZipFile(win_fmu) as z:
        z.extractall(d)
    return Model(None, unzipdir=d)


@pytest.fixture(scope="session")
def win_tools():
    missing = []
    wine64 = find_wine64()
    if wine64 is None:
        missing.append("wine64 (apt-get install wine64)")
    if shutil.which(MINGW_GCC) is None:
        missing.append(f"{MINGW_GCC} (apt-get install gcc-mingw-w64-x86-64)")
    if missing:
        WIN64.missing(
            "cannot run the win64 DLL; missing: "
            + "; ".join(missing)
            + " (run scripts/windows-toolchain.sh)"
        )
    return wine64


@pytest.fixture(scope="session")
def win_programs(win_tools, tmp_path_factory) -> Path:
    """run_tutorial.exe and the stand-in bcryptprimitives.dll, side by side."""
    bindir = tmp_path_factory.mktemp("wine-bin")
    t0 = time.perf_counter()
    jobs = [
        [
            MINGW_GCC,
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-static",
            "-o",
            str(bindir / "run_tutorial.exe"),
            str(RUN_TUTORIAL_C),
        ],
        [
            MINGW_GCC,
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-shared",
            "-s",
            "-o",
            str(bindir / "bcryptprimitives.dll"),
            str(HERE / "bcryptprimitives.c"),
            "-ladvapi32",
        ],
    ]
    platforms.compile_all(dict(enumerate(jobs)))
    TIMINGS["mingw-w64 compile (exe + stand-in DLL)"] = time.perf_counter() - t0
    return bindir


@pytest.fixture(scope="session")
def wine_env(win_tools, tmp_path_factory):
    """A fresh 64-bit WINEPREFIX for the session; its wineserver is stopped at the end."""
    prefix = tmp_path_factory.mktemp("wineprefix")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(
        WINEPREFIX=str(prefix),
        WINEARCH="win64",
        WINEDEBUG="-all",
        WINEDLLOVERRIDES="mscoree,mshtml=",
    )  # no Mono/Gecko installers
    t0 = time.perf_counter()
    r = subprocess.run(
        [win_tools, "wineboot", "-i"], env=env, capture_output=True, text=True, timeout=300
    )
    TIMINGS["wineboot -i (fresh prefix)"] = time.perf_counter() - t0
    assert r.returncode == 0, f"wineboot -i failed ({r.returncode}):\n{r.stdout}\n{r.stderr}"
    yield env
    server = find_wineserver(win_tools)
    if server:
        subprocess.run([server, "-k"], env=env, capture_output=True, timeout=60)


# --------------------------------------------------------------------------
# (a) the export table, parsed from the PE file


def _pe_tables(path: Path) -> tuple[int, list[str], list[str]]:
    """(machine, exported names, imported DLL names) of a PE32+ file."""
    b = path.read_bytes()
    assert b[:2] == b"MZ", f"{path}: not an MZ executable"
    pe = struct.unpack_from("<I", b, 0x3C)[0]
    assert b[pe : pe + 4] == b"PE\0\0", f"{path}: no PE signature"
    machine, n_sections, _, _, _, opt_size, _ = struct.unpack_from("<HHIIIHH", b, pe + 4)
    opt = pe + 24
    assert struct.unpack_from("<H", b, opt)[0] == 0x20B, f"{path}: not PE32+"
    n_dirs = struct.unpack_from("<I", b, opt + 108)[0]
    dirs = [struct.unpack_from("<II", b, opt + 112 + 8 * i) for i in range(min(n_dirs, 16))]
    sections = []
    for i in range(n_sections):
        s = opt + opt_size + 40 * i
        vsize, va, raw_size, raw_ptr = struct.unpack_from("<IIII", b, s + 8)
        sections.append((va, max(vsize, raw_size), raw_ptr))

    def off(rva):
        for va, size, raw in sections:
            if va <= rva < va + size:
                return rva - va + raw
        raise ValueError(f"RVA {rva:#x} is in no section")

    def cstr(rva):
        o = off(rva)
        return b[o : b.index(b"\0", o)].decode("ascii")

    exports = []
    exp_rva, exp_size = dirs[0]
    if exp_rva:
        n_names, _, names_rva = struct.unpack_from("<III", b, off(exp_rva) + 24)
        exports = [
            cstr(struct.unpack_from("<I", b, off(names_rva) + 4 * i)[0]) for i in range(n_names)
        ]
    imports = []
    imp_rva = dirs[1][0] if len(dirs) > 1 else 0
    if imp_rva:
        o = off(imp_rva)
        while True:  # IMAGE_IMPORT_DESCRIPTOR, 20 bytes; Name at +12; all-zero terminates
            desc = struct.unpack_from("<IIIII", b, o)
            if not any(desc):
                break
            imports.append(cstr(desc[3]))
            o += 20
    return machine, exports, imports


def test_win64_exports(win_fmu, tmp_path, figures):
    for fmu, ident in WIN64.fmus(win_fmu):
        with zipfile.ZipFile(fmu) as z:
            dll = tmp_path / f"{ident}.dll"
            dll.write_bytes(z.read(f"binaries/win64/{ident}.dll"))
        machine, exports, imports = _pe_tables(dll)
        assert machine == 0x8664, f"{ident}.dll: machine {machine:#x}, not x86-64"
        missing = [f for f in FMI2_FUNCTIONS if f not in exports]
        assert not missing, f"{ident}.dll does not export: {missing}"
        prefixed = [e for e in exports if not e.startswith("fmi2") and "fmi2" in e]
        assert not prefixed, f"{ident}.dll exports prefixed FMI names: {prefixed}"
        foreign = [
            i
            for i in imports
            if i.lower() not in SYSTEM_DLLS
            and not i.lower().startswith(("api-ms-win-", "ext-ms-win-"))
        ]
        assert not foreign, f"{ident}.dll imports non-system DLLs: {foreign} (all: {imports})"
        figures(
            f"win64 {ident}.dll",
            f"{len(exports)} exports (44 FMI 2.0 functions present); imports {', '.join(imports)}",
        )
        # cross-check the parser with binutils when it is there
        objdump = shutil.which("x86_64-w64-mingw32-objdump")
        if objdump:
            text = subprocess.run(
                [objdump, "-p", str(dll)], capture_output=True, text=True, timeout=60
            ).stdout
            for f in FMI2_FUNCTIONS:
                assert f"] {f}\n" in text, f"objdump -p does not list {f} for {ident}.dll"


# --------------------------------------------------------------------------
# (b) the tutorial under Wine against the Linux binary


class _Callbacks(ctypes.Structure):
    _fields_ = [
        ("logger", c_void_p),
        ("allocateMemory", c_void_p),
        ("freeMemory", c_void_p),
        ("stepFinished", c_void_p),
        ("componentEnvironment", c_void_p),
    ]


# The logger is variadic in C; on x86-64 SysV a callee with the five fixed arguments
# reads them where a variadic call puts them.  Messages are kept unformatted.
_LOGGER_TYPE = ctypes.CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
LINUX_LOG: list[str] = []
_LOGGER = _LOGGER_TYPE(
    lambda env, inst, status, cat, msg: LINUX_LOG.append(f"{status} {cat!r}: {msg!r}")
)


def run_linux(so: Path, guid: str, vr_F: int, vr_x: int, vr_theta: int, tol: float):
    """run_tutorial.c's call sequence, call for call, on the Linux binary via ctypes."""
    lib = ctypes.CDLL(str(so))
    for f in FMI2_FUNCTIONS:
        getattr(lib, f)
    lib.fmi2GetVersion.restype = c_char_p
    lib.fmi2GetTypesPlatform.restype = c_char_p
    assert lib.fmi2GetVersion() == b"2.0" and lib.fmi2GetTypesPlatform() == b"default"
    libc = ctypes.CDLL(None)
    cb = _Callbacks(
        ctypes.cast(_LOGGER, c_void_p),
        ctypes.cast(libc.calloc, c_void_p),
        ctypes.cast(libc.free, c_void_p),
        None,
        None,
    )
    lib.fmi2Instantiate.restype = c_void_p
    lib.fmi2Instantiate.argtypes = [
        c_char_p,
        c_int,
        c_char_p,
        c_char_p,
        POINTER(_Callbacks),
        c_int,
        c_int,
    ]
    c = lib.fmi2Instantiate(b"tutorial", 1, guid.encode(), None, byref(cb), 0, 0)
    assert c, f"fmi2Instantiate returned NULL: {LINUX_LOG}"
    c = c_void_p(c)
    lib.fmi2SetupExperiment.argtypes = [c_void_p, c_int, c_double, c_double, c_int, c_double]
    lib.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
    lib.fmi2FreeInstance.argtypes = [c_void_p]

    def ok(status, call):
        assert status == 0, f"{call} returned {status}: {LINUX_LOG[-3:]}"

    ok(lib.fmi2SetupExperiment(c, 1, tol, 0.0, 1, STOP), "fmi2SetupExperiment")
    ok(lib.fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode")
    ok(lib.fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode")
    vr_out = (c_uint * 2)(vr_x, vr_theta)
    vr_in = (c_uint * 1)(vr_F)
    out = (c_double * 2)()
    F = (c_double * 1)()
    ok(lib.fmi2GetReal(c, vr_out, c_size_t(2), out), "fmi2GetReal")
    rows = [(0.0, out[0], out[1])]
    state, size = c_void_p(), c_size_t()
    blob = None
    for k in range(N_STEPS):
        t = k * STEP
        if k == HALF:
            ok(lib.fmi2GetFMUstate(c, byref(state)), "fmi2GetFMUstate")
            ok(lib.fmi2SerializedFMUstateSize(c, state, byref(size)), "fmi2SerializedFMUstateSize")
            blob = ctypes.create_string_buffer(size.value)
            ok(lib.fmi2SerializeFMUstate(c, state, blob, size), "fmi2SerializeFMUstate")
            ok(lib.fmi2FreeFMUstate(c, byref(state)), "fmi2FreeFMUstate")
            assert not state.value
        F[0] = PULSE_FORCE if t < PULSE_WIDTH else 0.0
        ok(lib.fmi2SetReal(c, vr_in, c_size_t(1), F), "fmi2SetReal")
        ok(lib.fmi2DoStep(c, t, STEP, 1), "fmi2DoStep")
        ok(lib.fmi2GetReal(c, vr_out, c_size_t(2), out), "fmi2GetReal")
        rows.append(((k + 1) * STEP, out[0], out[1]))
    restored = c_void_p()
    ok(lib.fmi2DeSerializeFMUstate(c, blob, size, byref(restored)), "fmi2DeSerializeFMUstate")
    ok(lib.fmi2SetFMUstate(c, restored), "fmi2SetFMUstate")
    mismatches = 0
    for k in range(HALF, N_STEPS):
        t = k * STEP
        F[0] = PULSE_FORCE if t < PULSE_WIDTH else 0.0
        ok(lib.fmi2SetReal(c, vr_in, c_size_t(1), F), "fmi2SetReal (replay)")
        ok(lib.fmi2DoStep(c, t, STEP, 1), "fmi2DoStep (replay)")
        ok(lib.fmi2GetReal(c, vr_out, c_size_t(2), out), "fmi2GetReal (replay)")
        mismatches += (out[0], out[1]) != rows[k + 1][1:]
    ok(lib.fmi2FreeFMUstate(c, byref(restored)), "fmi2FreeFMUstate")
    ok(lib.fmi2Terminate(c), "fmi2Terminate")
    lib.fmi2FreeInstance(c)
    return rows, size.value, mismatches


def _windows_path(p: Path) -> str:
    """Wine's default prefix maps Z: to /."""
    return "Z:" + str(p.resolve()).replace("/", "\\")


def test_wine_tutorial_matches_linux(win_fmu, unpacked, win_tools, win_programs, wine_env, figures):
    m = unpacked
    ident = m.identifier
    vrs = [m.vr("F"), m.vr("x"), m.vr("theta")]
    tol = m.default_tolerance
    assert tol is not None, "the model description has no DefaultExperiment tolerance"
    dll = m.unzipdir / "binaries" / "win64" / f"{ident}.dll"
    args = [
        win_tools,
        str(win_programs / "run_tutorial.exe"),
        _windows_path(dll),
        m.guid,
        "-",
        *map(str, vrs),
        repr(tol),
    ]
    t0 = time.perf_counter()
    r = subprocess.run(
        args, cwd=win_programs, env=wine_env, capture_output=True, text=True, timeout=300
    )
    TIMINGS["wine64 run_tutorial.exe (10 s at 1 ms)"] = time.perf_counter() - t0
    assert r.returncode == 0, (
        f"run_tutorial.exe under Wine failed ({r.returncode}):\n"
        f"stderr:\n{r.stderr[-3000:]}\nstdout tail:\n{r.stdout[-1000:]}"
    )
    # The stand-in stays beside the .exe: never inside the FMU.
    assert not any("bcryptprimitives" in n.lower() for n in zipfile.ZipFile(win_fmu).namelist())

    rows, notes = platforms.run_tutorial_output(r.stdout)
    win = [tuple(row) for row in rows.tolist()]

    so = m.unzipdir / "binaries" / "linux64" / f"{ident}.so"
    t0 = time.perf_counter()
    lin, blob_size, mismatches = run_linux(so, m.guid, *vrs, tol)
    TIMINGS["linux64 ctypes run (same calls)"] = time.perf_counter() - t0
    assert mismatches == 0, "Linux: the replay from the deserialized state differs"
    assert f"serialized state: {blob_size} bytes" in notes[-1], (
        f"serialized sizes differ: Linux {blob_size}, Windows {notes[-1]}"
    )

    for k, (w, l) in enumerate(zip(win, lin)):
        assert w[0] == pytest.approx(l[0], abs=1e-15), f"row {k}: time {w[0]} vs {l[0]}"
        assert all(math.isfinite(v) for v in w), f"row {k}: {w}"
    dx = max(abs(w[1] - l[1]) for w, l in zip(win, lin))
    dth = max(abs(w[2] - l[2]) for w, l in zip(win, lin))
    identical = sum(w[1:] == l[1:] for w, l in zip(win, lin))
    figures("win64 vs linux64: max |dx| (m)", dx)
    figures("win64 vs linux64: max |dtheta| (rad)", dth)
    figures("win64 vs linux64: bit-identical rows", f"{identical} of {len(win)}")
    figures("win64 final x, theta", f"{win[-1][1]:.12g} m, {win[-1][2]:.12g} rad")
    for name, secs in TIMINGS.items():
        figures(f"time: {name}", f"{secs:.2f} s")
    assert dx <= TOLERANCE and dth <= TOLERANCE, (
        f"Windows and Linux trajectories differ: max |dx| = {dx:.3e}, max |dtheta| = {dth:.3e}"
    )
    # the tutorial's qualitative result, as a sanity check of the run itself
    assert 7.0 < win[-1][1] < 8.5 and abs(win[-1][2] - math.pi) > 2 * math.pi * 8


# --------------------------------------------------------------------------
# (c) the two-platform archive


def _extra_ids(extra: bytes):
    i = 0
    while i + 4 <= len(extra):
        hid, size = struct.unpack_from("<HH", extra, i)
        yield hid
        i += 4 + size


def test_two_platform_archive(win_fmu, figures):
    from fmpy.validation import validate_fmu

    for fmu, ident in WIN64.fmus(win_fmu):
        problems = validate_fmu(str(fmu))
        assert problems == [], f"{fmu.name}: validate_fmu: {problems}"
        raw = fmu.read_bytes()
        assert b"PK\x06\x06" not in raw and b"PK\x06\x07" not in raw, (
            f"{fmu.name}: Zip64 end-of-central-directory records"
        )
        with zipfile.ZipFile(fmu) as z:
            infos = z.infolist()
            names = [i.filename for i in infos]
            assert "modelDescription.xml" in names
            assert {f"binaries/win64/{ident}.dll", f"binaries/linux64/{ident}.so"} <= set(names)
            for i in infos:
                assert "\\" not in i.filename, f"{fmu.name}: backslash in {i.filename!r}"
                assert not i.filename.startswith("/"), f"{fmu.name}: absolute {i.filename!r}"
                assert i.compress_type in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED), i
                assert not i.flag_bits & 0x1, f"{fmu.name}: {i.filename} is encrypted"
                assert 0x0001 not in set(_extra_ids(i.extra)), (
                    f"{fmu.name}: Zip64 extra field on {i.filename}"
                )
                assert max(i.file_size, i.compress_size, i.header_offset) < 0xFFFFFFFF
                assert i.create_system != 3 or (i.external_attr >> 16) & 0o170000 != 0o120000, (
                    f"{fmu.name}: {i.filename} is a symbolic link"
                )
            assert z.testzip() is None
        figures(
            f"{fmu.name} archive",
            f"{len(names)} entries, validate_fmu clean, win64 + linux64, no Zip64",
        )
