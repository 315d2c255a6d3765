"""The FMUs' macOS binaries, read with LIEF: built and checked here, never run (no Mac).

The FMUs under test are target/fmu/{,fmi3/}<id>.fmu ($PENDULUM_FMU_DIR) when they carry the
macOS binaries; otherwise all four are built once per session into a temporary directory
with the linker and SDK stub that `scripts/macos-toolchain.sh --check` reports:

    cargo run --release -q -p build-fmu -- --target x86_64-unknown-linux-gnu \\
        --target x86_64-apple-darwin --target aarch64-apple-darwin --out <tmp>

- FMI 2.0 (InvertedPendulum, StateFeedback): binaries/darwin64/<id>.dylib is universal,
  exactly an x86_64 and an arm64 slice (FMI 2.0 has no Apple Silicon folder; macOS's
  loader picks the slice).  FMI 3.0: binaries/x86_64-darwin and binaries/aarch64-darwin
  hold one thin library each, byte for byte the slices of the FMI 2.0 library.
- Every slice: a Mach-O dylib of its architecture; its exported symbols are exactly the
  functions the Linux library of the same FMU exports (read from binaries/linux64/<id>.so
  with pyelftools), which are the standards' functions: FMI 2.0's 44 by name
  (support.platforms.FMI2_FUNCTIONS) and FMI 3.0's 75 (the count of fmi3FunctionTypes.h);
  that is, rustc's exported-symbols list was honoured; the install name is @rpath/<id>.dylib (not
  a build path); the minimum macOS is 11.0 on arm64 and at most 10.13 on x86_64; it loads
  only system libraries (/usr/lib/libSystem.B.dylib and its kin).
- arm64 slices: an ad-hoc code signature (Apple Silicon loads nothing unsigned), whose
  SHA-256 page hashes are recomputed here over the slice's bytes (negative control: one
  byte of code changed fails that check).

Missing binaries or tools skip with a loud reason; FMU_REQUIRE_MACOS=1 turns those skips
into failures (scripts/test sets it when scripts/macos-toolchain.sh succeeded).
"""

from __future__ import annotations

import hashlib
import os
import struct
import subprocess
import time
import zipfile
from pathlib import Path

import lief
import pytest
from elftools.elf.elffile import ELFFile

from pendulum_fmu import paths
from support import tools
from support.platforms import FMI2_FUNCTIONS, IDENTIFIERS, LINUX_TARGET

FLAG = "FMU_REQUIRE_MACOS"
TARGETS = ("x86_64-apple-darwin", "aarch64-apple-darwin")
CPU = lief.MachO.Header.CPU_TYPE
LC = lief.MachO.LoadCommand.TYPE
#: FMI 3.0's folder of each slice (FMI 3.0.2, 2.5.1.4.1), by Mach-O architecture
FMI3_FOLDER = {CPU.X86_64: "x86_64-darwin", CPU.ARM64: "aarch64-darwin"}
#: the oldest macOS each slice may require (issue 18), (major, minor, patch)
MIN_OS = {CPU.X86_64: (10, 13, 0), CPU.ARM64: (11, 0, 0)}
#: what every Mac has: libSystem (libc, libm, pthread, the unwinder) and its siblings
SYSTEM_LIBS = {
    "/usr/lib/libSystem.B.dylib",
    "/usr/lib/libiconv.2.dylib",
    "/usr/lib/libresolv.9.dylib",
}
TIMINGS: dict[str, float] = {}
#: the functions fmi3FunctionTypes.h of FMI 3.0.2 declares, which every FMU here exports
FMI3_FUNCTION_COUNT = 75


def missing(reason: str):
    tools.missing(FLAG, "MACOS BINARIES", reason)


# --------------------------------------------------------------------------
# the FMUs


def has_mac_binaries(fmu_dir: Path, ident: str) -> bool:
    """Do both FMI versions' FMUs of `ident` in fmu_dir carry the macOS libraries?"""
    want = {
        fmu_dir / f"{ident}.fmu": {f"binaries/darwin64/{ident}.dylib"},
        fmu_dir / "fmi3" / f"{ident}.fmu": {
            f"binaries/{folder}/{ident}.dylib" for folder in FMI3_FOLDER.values()
        },
    }
    try:
        return all(names <= set(zipfile.ZipFile(f).namelist()) for f, names in want.items())
    except (OSError, zipfile.BadZipFile):
        return False


def toolchain_env() -> dict[str, str]:
    """The linker and SDK variables that scripts/macos-toolchain.sh --check prints."""
    script = paths.REPO / "scripts" / "macos-toolchain.sh"
    r = subprocess.run([script, "--check"], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        missing(
            "the FMUs carry no macOS binaries and they cannot be built here "
            f"(run scripts/macos-toolchain.sh):\n{r.stderr[-2000:]}"
        )
    return dict(line.split("=", 1) for line in r.stdout.splitlines() if "=" in line)


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """A folder with all four FMUs carrying the macOS binaries: target/fmu, or built."""
    given = paths.fmu_dir()
    if all(has_mac_binaries(given, ident) for ident in IDENTIFIERS):
        return given
    env = {**os.environ, **toolchain_env()}
    out = tmp_path_factory.mktemp("fmu-macos")
    cmd = ["cargo", "run", "--release", "-q", "-p", "build-fmu", "--", "--target", LINUX_TARGET]
    for t in TARGETS:
        cmd += ["--target", t]
    t0 = time.perf_counter()
    r = subprocess.run(
        [*cmd, "--out", str(out)],
        cwd=paths.REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    TIMINGS["build-fmu with the macOS targets"] = time.perf_counter() - t0
    assert r.returncode == 0, f"build-fmu with {TARGETS} failed:\n{r.stdout}\n{r.stderr}"
    for ident in IDENTIFIERS:
        assert has_mac_binaries(out, ident), f"build-fmu wrote {ident} without the macOS binaries"
    return out


def member(fmu: Path, name: str, tmp: Path) -> Path:
    """The archive member `name` of `fmu`, extracted into tmp."""
    with zipfile.ZipFile(fmu) as z:
        return Path(z.extract(name, tmp))


# --------------------------------------------------------------------------
# reading the files


def linux_exports(so: Path) -> set[str]:
    """The functions an ELF shared library defines in its dynamic symbol table."""
    with so.open("rb") as f:
        return {
            sym.name
            for sym in ELFFile(f).get_section_by_name(".dynsym").iter_symbols()
            if sym["st_shndx"] != "SHN_UNDEF"
            and sym["st_info"]["bind"] in ("STB_GLOBAL", "STB_WEAK")
            and sym["st_info"]["type"] == "STT_FUNC"
        }


def slices(path: Path) -> tuple[lief.MachO.FatBinary, list[tuple[lief.MachO.Binary, bytes]]]:
    """Every Mach-O slice of `path` (one, or those of a universal file) with its bytes, and
    the file they belong to (which the caller keeps: LIEF frees the slices with it)."""
    fat = lief.MachO.parse(str(path))
    assert fat is not None, f"{path}: LIEF cannot read it as Mach-O"
    data = path.read_bytes()
    return fat, [(b, data[b.fat_offset : b.fat_offset + b.original_size]) for b in fat]


def exports(b: lief.MachO.Binary) -> set[str]:
    """The exported symbols, without the Mach-O leading underscore of C names."""
    names = {s.name for s in b.exported_symbols}
    assert all(n.startswith("_") for n in names), sorted(n for n in names if n[:1] != "_")
    return {n[1:] for n in names}


def min_os(b: lief.MachO.Binary) -> tuple[int, ...]:
    """The minimum macOS: LC_BUILD_VERSION's minos, or LC_VERSION_MIN_MACOSX's (the
    command the linker writes for targets before 10.14)."""
    if b.has_build_version:
        assert b.build_version.platform == lief.MachO.BuildVersion.PLATFORMS.MACOS
        return tuple(b.build_version.minos)
    assert b.has_version_min, "neither LC_BUILD_VERSION nor LC_VERSION_MIN_MACOSX"
    return tuple(b.version_min.version)


CSMAGIC_EMBEDDED_SIGNATURE, CSMAGIC_CODEDIRECTORY = 0xFADE0CC0, 0xFADE0C02
CS_ADHOC, CS_HASHTYPE_SHA256 = 0x2, 2


def check_adhoc_signature(b: lief.MachO.Binary, data: bytes, what: str) -> int:
    """The LC_CODE_SIGNATURE blob of a slice is an ad-hoc signature whose SHA-256 code
    hashes match the slice's pages (Apple's cs_blobs.h layout, big endian).  Returns the
    number of pages hashed."""
    assert b.has_code_signature, f"{what}: no LC_CODE_SIGNATURE (arm64 macOS needs one)"
    sig = b.code_signature
    blob = data[sig.data_offset : sig.data_offset + sig.data_size]
    magic, _, count = struct.unpack_from(">III", blob)
    assert magic == CSMAGIC_EMBEDDED_SIGNATURE, f"{what}: signature magic {magic:#x}"
    offsets = [struct.unpack_from(">II", blob, 12 + 8 * i)[1] for i in range(count)]
    cds = [o for o in offsets if struct.unpack_from(">I", blob, o)[0] == CSMAGIC_CODEDIRECTORY]
    assert cds, f"{what}: no CodeDirectory in the signature"
    cd = cds[0]
    (_, _, _, flags, hash_offset, _, _, n_code_slots, code_limit, hash_size, hash_type) = (
        struct.unpack_from(">IIIIIIIIIBB", blob, cd)
    )
    page_shift = blob[cd + 39]
    assert flags & CS_ADHOC, f"{what}: CodeDirectory flags {flags:#x} lack CS_ADHOC"
    assert hash_type == CS_HASHTYPE_SHA256 and hash_size == 32, (what, hash_type, hash_size)
    assert code_limit == sig.data_offset, f"{what}: the signature covers {code_limit} bytes"
    page = 1 << page_shift
    for i in range(n_code_slots):
        want = blob[cd + hash_offset + 32 * i : cd + hash_offset + 32 * (i + 1)]
        got = hashlib.sha256(data[i * page : min((i + 1) * page, code_limit)]).digest()
        assert got == want, f"{what}: page {i} does not match its code hash"
    assert n_code_slots == -(-code_limit // page), f"{what}: {n_code_slots} code slots"
    return n_code_slots


# --------------------------------------------------------------------------
# the tests


@pytest.mark.parametrize("ident", IDENTIFIERS)
def test_macos_binaries(fmu_dir, ident, tmp_path, figures):
    fmu2, fmu3 = fmu_dir / f"{ident}.fmu", fmu_dir / "fmi3" / f"{ident}.fmu"
    linux = linux_exports(member(fmu2, f"binaries/linux64/{ident}.so", tmp_path / "2"))
    assert linux and all(n.startswith(("fmi2", "fmi3")) for n in linux), sorted(linux)
    # the standards' lists, not the build's: what the Mach-O slices must then export too
    fmi2 = {n for n in linux if n.startswith("fmi2")}
    assert fmi2 == set(FMI2_FUNCTIONS), (
        f"linux64 FMI 2.0 exports: missing {sorted(set(FMI2_FUNCTIONS) - fmi2)}, "
        f"extra {sorted(fmi2 - set(FMI2_FUNCTIONS))}"
    )
    assert len(linux - fmi2) == FMI3_FUNCTION_COUNT, f"{len(linux - fmi2)} FMI 3.0 exports"
    assert "binaries/aarch64-darwin/" not in " ".join(zipfile.ZipFile(fmu2).namelist())

    _fat, universal = slices(member(fmu2, f"binaries/darwin64/{ident}.dylib", tmp_path / "2"))
    archs = sorted(str(b.header.cpu_type) for b, _ in universal)
    assert archs == sorted(str(c) for c in FMI3_FOLDER), f"darwin64/{ident}.dylib: {archs}"
    for b, data in universal:
        cpu = b.header.cpu_type
        folder = FMI3_FOLDER[cpu]
        what = f"{ident} {folder}"
        # FMI 3.0's thin library is this very slice
        _file, (thin,) = slices(member(fmu3, f"binaries/{folder}/{ident}.dylib", tmp_path / "3"))
        assert thin[0].header.cpu_type == cpu, f"fmi3 {what}: {thin[0].header.cpu_type}"
        assert thin[1] == data, f"fmi3 {what} differs from the darwin64 slice"

        assert b.header.file_type == lief.MachO.Header.FILE_TYPE.DYLIB, what
        names = exports(b)
        assert names == linux, (
            f"{what}: exports differ from the Linux library's: "
            f"{len(names - linux)} extra (e.g. {sorted(names - linux)[:5]}), "
            f"missing {sorted(linux - names)}"
        )
        ids = [lib.name for lib in b.libraries if lib.command == LC.ID_DYLIB]
        assert ids == [f"@rpath/{ident}.dylib"], f"{what}: install name (LC_ID_DYLIB) {ids}"
        os_min = min_os(b)
        if cpu == CPU.ARM64:
            assert os_min == MIN_OS[cpu], f"{what}: minimum macOS {os_min}"
            pages = check_adhoc_signature(b, data, what)
        else:
            assert os_min <= MIN_OS[cpu], f"{what}: minimum macOS {os_min}"
            pages = None
        libs = [lib.name for lib in b.libraries if lib.command != LC.ID_DYLIB]
        assert libs and set(libs) <= SYSTEM_LIBS, f"{what}: loads {libs}"
        figures(
            f"macOS {what}",
            f"{len(names)} exports (= linux64), {len(data)} bytes, macOS >= "
            f"{'.'.join(map(str, os_min))}, loads {', '.join(libs)}"
            + (f", ad-hoc signed ({pages} pages)" if pages else ""),
        )
    for name, secs in TIMINGS.items():
        figures(f"time: {name}", f"{secs:.1f} s")


def test_a_changed_byte_breaks_the_signature(fmu_dir, tmp_path):
    """Negative control of the signature check: one byte of code changed after signing."""
    ident = IDENTIFIERS[0]
    lib = member(
        fmu_dir / "fmi3" / f"{ident}.fmu", f"binaries/aarch64-darwin/{ident}.dylib", tmp_path
    )
    _file, ((b, data),) = slices(lib)
    text = b.get_section("__text")
    assert text is not None, "no __text section"
    where = text.offset + text.size // 2
    tampered = data[:where] + bytes([data[where] ^ 0xFF]) + data[where + 1 :]
    with pytest.raises(AssertionError, match="does not match its code hash"):
        check_adhoc_signature(b, tampered, "tampered")
