"""Compliance of everything build-fmu ships, checked with the standard's rules and with the
checkers that can be had here.

* fmpy.validation.validate_fmu finds no problem in InvertedPendulum.fmu, StateFeedback.fmu,
  the system FMU of the closed loop (fmpy's container_fmu, built by pendulum_fmu.closed_loop)
  and the FMUs inside ClosedLoop.ssp.
* The archive rules of FMI 2.0 (section 2.3, "FMU Distribution") on every .fmu and on the
  .ssp, read from the ZIP records themselves: compression 0 (store) or 8 (deflate), general
  purpose bit 3 only with deflate, "version needed to extract" at most 2.0, so no Zip64 (no
  0x0001 extra field, no Zip64 end records), no encryption, not split or spanned, no links,
  forward slashes and relative paths, modelDescription.xml (SystemStructure.ssd for the SSP)
  at the root.  Each rule has a negative control: a ZIP that breaks it is caught.
* Every check of fmpy's cross-check tools (fmpy.cross_check) on the cross-check artifacts:
  validate_vendor_repo.validate_test_fmu, validate_cross_check_result on an FMPy result laid
  out as results/2.0/cs/<platform>/FMPy/<version>/<tool>/<version>/<model>/ (the _out.csv
  written as fmpy's cross-check writes it, and `passed`), validate_repo over both trees,
  result_tables (the result counts as passed), and the report of fmpy's own cross-check run
  (`python -m fmpy.cross_check --simulate`), every cell of which must be green.  The
  cross-check rules' CSV appendix (quoted names, C float literals, monotonic time, <= 1 MB)
  on every CSV.
* fmu_manipulation_toolbox's checker (`fmutool -check`: the FMI XSD and its semantic
  checks): pinned in requirements.txt and imported plainly, so a venv without it fails
  rather than skips; run as `python -m fmu_manipulation_toolbox.cli.fmutool` with this
  interpreter, or the executable the environment variable FMUTOOL names.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import stat
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import fmu_manipulation_toolbox.cli.fmutool
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.cross_check import validate_result
from fmpy.cross_check.result_tables import generate_result_tables
from fmpy.cross_check.validate_vendor_repo import (
    validate_cross_check_result,
    validate_repo,
    validate_test_fmu,
)
from fmpy.util import read_csv, read_ref_opt_file
from fmpy.validation import validate_fmu

from pendulum_fmu import closed_loop as CL
from pendulum_fmu import paths

PLATFORMS = ("c-code", "darwin64", "linux32", "linux64", "win32", "win64")  # the XC rules' list
IMPORTER, IMPORTER_VERSION = "FMPy", fmpy.__version__
# What FMI 2.0 section 2.3 puts at the root of an FMU.
FMU_ROOT = {
    "modelDescription.xml",
    "model.png",
    "documentation",
    "sources",
    "binaries",
    "resources",
    "extra",
}
# fmpy 0.3.32's create_container_fmu zips the folder into Container.zip inside that folder,
# so the container FMU carries a 79-byte truncated copy of itself at its root (fmpy's quirk,
# harmless for importers; allowed here for that FMU only).
CONTAINER_ROOT_QUIRK = {"Container.zip"}


def _need(path: Path) -> Path:
    if not path.is_file():
        pytest.fail(
            f"{path} missing (build with `cargo run --release -q -p build-fmu`)", pytrace=False
        )
    return path


@pytest.fixture(scope="module")
def pendulum() -> Path:
    return _need(paths.pendulum_fmu())


@pytest.fixture(scope="module")
def controller() -> Path:
    return _need(paths.controller_fmu())


@pytest.fixture(scope="module")
def ssp() -> Path:
    return _need(paths.ssp_file())


@pytest.fixture(scope="module")
def container(tmp_path_factory, pendulum, controller) -> Path:
    return CL.build_container(
        tmp_path_factory.mktemp("container") / "ClosedLoopContainer.fmu", CL.Experiment()
    )


@pytest.fixture(scope="module")
def xc_dirs(pendulum) -> list[Path]:
    root = pendulum.parent / "cross-check" / "fmus"
    dirs = sorted(p for p in root.glob("*/*/*/*/*/*") if p.is_dir())
    assert dirs, f"build-fmu wrote no cross-check folder under {root}"
    return dirs


# ---- fmpy's validate_fmu ----------------------------------------------------------------------


def test_validate_fmu_finds_no_problem(pendulum, controller, container, ssp, tmp_path):
    problems = {p.name: validate_fmu(str(p)) for p in (pendulum, controller, container)}
    # The FMUs inside the SSP are the standalone ones, byte for byte.
    with zipfile.ZipFile(ssp) as z:
        inner = [n for n in z.namelist() if n.endswith(".fmu")]
        assert sorted(inner) == ["resources/InvertedPendulum.fmu", "resources/StateFeedback.fmu"]
        for name in inner:
            data = z.read(name)
            standalone = pendulum if name.endswith("InvertedPendulum.fmu") else controller
            assert data == standalone.read_bytes(), f"{ssp.name}:{name} is not {standalone.name}"
            f = tmp_path / Path(name).name
            f.write_bytes(data)
            problems[f"{ssp.name}:{name}"] = validate_fmu(str(f))
    assert all(v == [] for v in problems.values()), problems


# ---- FMI 2.0 section 2.3: the archive ---------------------------------------------------------

EOCD, EOCD64, EOCD64_LOCATOR, LOCAL = b"PK\x05\x06", b"PK\x06\x06", b"PK\x06\x07", b"PK\x03\x04"


def _extra_ids(extra: bytes) -> list[int]:
    ids, i = [], 0
    while i + 4 <= len(extra):
        hid, size = struct.unpack_from("<HH", extra, i)
        ids.append(hid)
        i += 4 + size
    return ids


def _end_record_problems(data: bytes, e: int) -> list[str]:
    """The end records at offset `e`: not split or spanned, no Zip64."""
    problems = []
    disk, cd_disk, n_here, n_total = struct.unpack_from("<HHHH", data, e + 4)
    if disk or cd_disk or n_here != n_total:
        problems.append(f"split/spanned archive (disk {disk}, central directory disk {cd_disk})")
    if data.rfind(EOCD64_LOCATOR, 0, e) >= 0 or data.rfind(EOCD64, 0, e) >= 0:
        problems.append("Zip64 end of central directory record/locator")
    return problems


def _readable_problems(z: zipfile.ZipFile) -> list[str]:
    """Every entry reads back with its CRC; no name twice."""
    problems = []
    try:
        crc = z.testzip()
    except (RuntimeError, NotImplementedError, zipfile.BadZipFile) as ex:  # e.g. encrypted
        crc = f"({ex})"
    if crc is not None:
        problems.append(f"cannot read {crc}")
    names = [i.orig_filename for i in z.infolist()]
    if len(set(names)) != len(names):
        problems.append("duplicate entries")
    return problems


def _central_entry_problems(i: zipfile.ZipInfo) -> list[str]:
    """The central directory record of one entry: method, flags, version, no Zip64, no
    links, a relative path with forward slashes."""
    n = i.orig_filename
    problems = []

    def bad(msg):
        problems.append(f"{n}: {msg}")

    if i.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
        bad(f"compression method {i.compress_type} (only 0 store, 8 deflate)")
    if i.flag_bits & 0x0001 or i.flag_bits & 0x0040 or i.flag_bits & 0x2000:
        bad(f"encrypted (general purpose flags {i.flag_bits:#06x})")
    if i.flag_bits & 0x0008 and i.compress_type != zipfile.ZIP_DEFLATED:
        bad("general purpose bit 3 without deflate")
    if i.extract_version > 20:
        bad(f"version needed to extract {i.extract_version / 10} > 2.0")
    if 0x0001 in _extra_ids(i.extra):
        bad("Zip64 extra field (0x0001) in the central directory")
    if max(i.file_size, i.compress_size, i.header_offset) >= 0xFFFFFFFF:
        bad("sizes or offset need Zip64")
    if i.volume:
        bad(f"on disk {i.volume}")
    mode = i.external_attr >> 16
    if i.create_system == 3 and stat.S_ISLNK(mode):
        bad("symbolic link")
    if i.external_attr & 0x400:  # FILE_ATTRIBUTE_REPARSE_POINT (Windows links)
        bad("reparse point (link)")
    if "\\" in n:
        bad("backslash in the path")
    if n.startswith("/") or re.match(r"^[A-Za-z]:", n) or ".." in n.split("/"):
        bad("not a relative path inside the archive")
    return problems


def _local_header_problems(data: bytes, i: zipfile.ZipInfo) -> list[str]:
    """The local header of one entry says what its central directory record says."""
    n = i.orig_filename
    o = i.header_offset
    if data[o : o + 4] != LOCAL:
        return [f"{n}: no local file header at {o}"]
    problems = []
    need, flags, method = struct.unpack_from("<HHH", data, o + 4)
    name_len, extra_len = struct.unpack_from("<HH", data, o + 26)
    local_extra = data[o + 30 + name_len : o + 30 + name_len + extra_len]
    if (need & 0xFF) > 20:
        problems.append(f"{n}: local header: version needed {need / 10}")
    if flags & 0x0041:
        problems.append(f"{n}: local header: encrypted")
    if method != i.compress_type:
        problems.append(f"{n}: local header: method {method} != central {i.compress_type}")
    if 0x0001 in _extra_ids(local_extra):
        problems.append(f"{n}: local header: Zip64 extra field (0x0001)")
    return problems


def _fmu_content_problems(data: bytes, names: list[str], root_quirks) -> list[str]:
    """An FMU's root: modelDescription.xml, only what FMI 2.0 names, and a binary or the
    sources for each interface's model identifier."""
    if "modelDescription.xml" not in names:
        return ["no modelDescription.xml at the root"]
    problems = []
    stray = {n.split("/")[0] for n in names} - FMU_ROOT - set(root_quirks)
    if stray:
        problems.append(f"entries at the root that FMI 2.0 does not name: {sorted(stray)}")
    try:
        md = read_model_description(io.BytesIO(data), validate=False)
        ifaces = (md.coSimulation, md.modelExchange)
    except Exception as ex:
        problems.append(f"unreadable modelDescription.xml ({ex})")
        ifaces = ()
    for iface in ifaces:
        if iface is None:
            continue
        libs = [
            n
            for n in names
            if re.fullmatch(
                rf"binaries/[^/]+/{re.escape(iface.modelIdentifier)}\.(so|dll|dylib)", n
            )
        ]
        if not libs and not any(n.startswith("sources/") for n in names):
            problems.append(f"no binary or sources for {iface.modelIdentifier}")
    return problems


def archive_problems(data: bytes, kind: str, where: str = "", root_quirks=frozenset()) -> list[str]:
    """The FMI 2.0 (2.3) archive rules broken by the ZIP `data` (kind "fmu" or "ssp"); the
    FMUs inside an SSP are checked too."""
    where = where or kind
    e = data.rfind(EOCD)
    if e < 0:
        return [f"{where}: no end of central directory record"]
    problems = [f"{where}: {msg}" for msg in _end_record_problems(data, e)]
    try:
        z = zipfile.ZipFile(io.BytesIO(data))
    except zipfile.BadZipFile as ex:
        return problems + [f"{where}: not a ZIP archive ({ex})"]
    with z:
        found = _readable_problems(z)
        for i in z.infolist():
            found += _central_entry_problems(i) + _local_header_problems(data, i)
        names = [i.orig_filename for i in z.infolist()]
        if kind == "fmu":
            found += _fmu_content_problems(data, names, root_quirks)
        elif kind == "ssp" and "SystemStructure.ssd" not in names:
            found.append("no SystemStructure.ssd at the root")
        problems += [f"{where}: {msg}" for msg in found]
        if kind == "ssp":
            for n in names:
                if n.endswith(".fmu"):
                    problems += archive_problems(z.read(n), "fmu", f"{where}:{n}")
    return problems


def test_archives_follow_fmi2_section_2_3(pendulum, controller, container, ssp, xc_dirs):
    problems = []
    for path in (pendulum, controller, *(d / f"{d.name}.fmu" for d in xc_dirs)):
        problems += archive_problems(path.read_bytes(), "fmu", str(path))
    problems += archive_problems(
        container.read_bytes(), "fmu", container.name, root_quirks=CONTAINER_ROOT_QUIRK
    )
    problems += archive_problems(ssp.read_bytes(), "ssp", ssp.name)
    assert problems == []


def _zip(entries, **kw) -> bytes:
    """A small ZIP: entries are (ZipInfo or name, bytes)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, **kw) as z:
        for info, payload in entries:
            z.writestr(info, payload)
    return buf.getvalue()


def test_archive_checker_catches_each_broken_rule(pendulum):
    """Negative controls: each rule, broken on its own, is reported."""
    md = zipfile.ZipFile(pendulum).read("modelDescription.xml")
    lib = ("binaries/linux64/InvertedPendulum.so", b"\x7fELF")
    good = [("modelDescription.xml", md), lib]
    assert archive_problems(_zip(good), "fmu") == []

    def info(name, **attrs):
        i = zipfile.ZipInfo(name)
        i.compress_type = zipfile.ZIP_DEFLATED
        for k, v in attrs.items():
            setattr(i, k, v)
        return i

    link = info(
        "binaries/linux64/libdep.so", create_system=3, external_attr=(stat.S_IFLNK | 0o777) << 16
    )
    cases = {
        "compression method 12": good
        + [(info("resources/a.txt", compress_type=zipfile.ZIP_BZIP2), b"a")],
        "symbolic link": good + [(link, b"InvertedPendulum.so")],
        "backslash": good + [(info("resources\\a.txt"), b"a")],
        "no modelDescription.xml": [lib],
        "root that FMI 2.0 does not name": good + [(info("notes.txt"), b"a")],
        "no binary or sources": [("modelDescription.xml", md)],
    }
    for what, entries in cases.items():
        found = archive_problems(_zip(entries), "fmu")
        assert any(what in p for p in found), (what, found)
    # Zip64, forced: version 4.5, 0x0001 extra fields, Zip64 end records.
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, allowZip64=True) as z:
        for name, payload in good:
            with z.open(name, "w", force_zip64=True) as f:
                f.write(payload)
    found = archive_problems(buf.getvalue(), "fmu")
    assert any("Zip64 extra field" in p for p in found), found
    assert any("version needed to extract 4.5" in p for p in found), found
    # Encryption: the flag set in both headers of a stored entry.
    data = bytearray(_zip(good))
    for sig, off in ((LOCAL, 6), (b"PK\x01\x02", 8)):
        i = data.find(sig)
        struct.pack_into("<H", data, i + off, struct.unpack_from("<H", data, i + off)[0] | 1)
    found = archive_problems(bytes(data), "fmu")
    assert any("encrypted" in p for p in found), found
    # An SSP without its SSD, and a bad FMU inside an SSP.
    bad_fmu = _zip([lib])
    found = archive_problems(_zip([("resources/x.fmu", bad_fmu)]), "ssp")
    assert any("no SystemStructure.ssd" in p for p in found), found
    assert any("resources/x.fmu: no modelDescription.xml" in p for p in found), found


# ---- the cross-check artifacts ----------------------------------------------------------------

C_FLOAT = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


def csv_problems(path: Path, variable_names) -> list[str]:
    """The cross-check rules' CSV appendix (section 10)."""
    p = []
    raw = path.read_bytes()
    if len(raw) > 1_000_000:
        p.append(f"{path.name}: larger than 1 MB ({len(raw)} bytes)")
    lines = raw.decode("utf-8").splitlines()
    header = lines[0].split(",")
    names = []
    for h in header:
        if not (len(h) >= 2 and h[0] == h[-1] == '"'):
            p.append(f"{path.name}: header name {h!r} not quoted")
        names.append(h.strip('"'))
    if names[0] != "time":
        p.append(f"{path.name}: first column is {names[0]!r}, not time")
    for n in names[1:]:
        if n not in variable_names:
            p.append(f"{path.name}: {n!r} is not a variable of the FMU")
    times = []
    for k, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(names):
            p.append(f"{path.name}:{k}: {len(cells)} cells for {len(names)} columns")
            continue
        bad = [c for c in cells if not C_FLOAT.fullmatch(c)]
        if bad:
            p.append(f"{path.name}:{k}: not C floating point literals: {bad}")
            continue
        times.append(float(cells[0]))
    if np.any(np.diff(times) < 0):
        p.append(f"{path.name}: time decreases")
    return p[:20]


def test_cross_check_fmus_pass_validate_test_fmu(xc_dirs, pendulum):
    for d in xc_dirs:
        fmi_version, fmi_type, platform, tool, version, model = d.parts[-6:]
        assert (fmi_version, fmi_type) == ("2.0", "cs") and platform in PLATFORMS, d
        fmu = d / f"{model}.fmu"
        assert validate_test_fmu(str(d)) == [], d
        # As fmpy.cross_check reads it: schema and variable names.
        md = read_model_description(str(fmu), validate=True, validate_variable_names=True)
        assert md.fmiVersion == "2.0" and md.coSimulation is not None
        assert fmu.read_bytes() == pendulum.read_bytes(), "the cross-check FMU is the built one"
        with zipfile.ZipFile(fmu) as z:
            assert any(n.startswith(f"binaries/{platform}/") for n in z.namelist()), platform
            assert "documentation/index.html" in z.namelist()


def test_cross_check_files_follow_the_rules(xc_dirs):
    for d in xc_dirs:
        model = d.name
        md = read_model_description(str(d / f"{model}.fmu"))
        variables = [v.name for v in md.modelVariables]
        inputs = {v.name for v in md.modelVariables if v.causality == "input"}
        opts = read_ref_opt_file(str(d / f"{model}_ref.opt"))
        problems = csv_problems(d / f"{model}_ref.csv", variables)
        problems += csv_problems(d / f"{model}_in.csv", variables)
        ref = read_csv(str(d / f"{model}_ref.csv"))
        assert len(ref.dtype.names) - 1 <= 10, "at most 10 variables in the reference"
        assert ref["time"][0] == opts["StartTime"] and ref["time"][-1] == opts["StopTime"]
        inp = read_csv(str(d / f"{model}_in.csv"))
        assert set(inp.dtype.names[1:]) == inputs, "the input file lists the FMU's inputs"
        assert inp["time"][0] <= opts["StartTime"] and inp["time"][-1] >= opts["StopTime"]
        assert problems == []


def _write_fmpy_result(fmu_dir: Path, repo: Path, tamper=None) -> Path:
    """Simulate the cross-check FMU with fmpy as the rules ask (its _in.csv, the _ref.opt)
    and lay the result out as fmpy's cross-check does: _out.csv (quoted header, %g),
    ReadMe.txt and `passed`."""
    fmi_version, fmi_type, platform, tool, version, model = fmu_dir.parts[-6:]
    opts = read_ref_opt_file(str(fmu_dir / f"{model}_ref.opt"))
    ref = read_csv(str(fmu_dir / f"{model}_ref.csv"))
    res = fmpy.simulate_fmu(
        str(fmu_dir / f"{model}.fmu"),
        start_time=opts["StartTime"],
        stop_time=opts["StopTime"],
        output_interval=opts["StepSize"],
        relative_tolerance=opts["RelTol"],
        input=read_csv(str(fmu_dir / f"{model}_in.csv")),
        output=list(ref.dtype.names[1:]),
    )
    if tamper:
        tamper(res)
    out = (
        repo
        / "results"
        / fmi_version
        / fmi_type
        / platform
        / IMPORTER
        / IMPORTER_VERSION
        / tool
        / version
        / model
    )
    out.mkdir(parents=True)
    header = ",".join(f'"{n}"' for n in res.dtype.names)
    np.savetxt(out / f"{model}_out.csv", res, delimiter=",", header=header, comments="", fmt="%g")
    (out / "ReadMe.txt").write_text(
        f"Simulated with fmpy {fmpy.__version__}: fmpy.simulate_fmu with "
        f"{model}_in.csv and the options of {model}_ref.opt.\n"
    )
    (out / "passed").write_text("")
    return out


@pytest.fixture(scope="module")
def xc_repo(tmp_path_factory, xc_dirs) -> Path:
    """A vendor repository: our fmus/ tree and an FMPy result for each FMU."""
    repo = tmp_path_factory.mktemp("xc_repo")
    shutil.copytree(xc_dirs[0].parents[5], repo / "fmus")
    for d in sorted(p for p in (repo / "fmus").glob("*/*/*/*/*/*") if p.is_dir()):
        _write_fmpy_result(d, repo)
    return repo


def test_fmpy_result_passes_validate_cross_check_result(xc_repo, xc_dirs):
    results = sorted(p for p in (xc_repo / "results").glob("*/*/*/*/*/*/*/*") if p.is_dir())
    assert len(results) == len(xc_dirs)
    for r in results:
        model = r.name
        assert (r / "passed").is_file()  # else the validator checks nothing
        assert validate_cross_check_result(str(r)) == [], r
        fmu_dir = xc_repo.joinpath("fmus", *r.parts[-8:-5], *r.parts[-3:])
        md = read_model_description(str(fmu_dir / f"{model}.fmu"))
        assert csv_problems(r / f"{model}_out.csv", [v.name for v in md.modelVariables]) == []
        # The band check is far from its limit: the result is close to the reference.
        out = read_csv(str(r / f"{model}_out.csv"))
        ref = read_csv(str(fmu_dir / f"{model}_ref.csv"))
        opts = read_ref_opt_file(str(fmu_dir / f"{model}_ref.opt"))
        assert validate_result(out, ref, opts["StartTime"], opts["StopTime"]) is None
        for n in ref.dtype.names[1:]:
            err = np.max(np.abs(np.interp(ref["time"], out["time"], out[n]) - ref[n]))
            assert err < 1e-3 * max(1.0, np.max(np.abs(ref[n]))), (n, err)  # %g rounding


def test_validate_repo_and_result_tables(xc_repo, xc_dirs, tmp_path):
    fmu_count, result_count, problems = validate_repo(str(xc_repo))
    assert (fmu_count, result_count, problems) == (len(xc_dirs), len(xc_dirs), [])
    # The result tables of fmi-standard.org count the result as passed.
    tool = xc_dirs[0].parts[-3]
    data = tmp_path / "_data"
    (data / "cross-check").mkdir(parents=True)
    (data / "tools.csv").write_text(
        f'"name","id","vendor"\n"FMPy","{IMPORTER}","v1"\n"{tool}","{tool}","v2"\n'
    )
    generate_result_tables(str(xc_repo), str(data))
    for d in xc_dirs:
        platform = d.parts[-4]
        table = (data / "cross-check" / f"fmi2-cs-{platform}.csv").read_text().splitlines()
        assert table == [f",{tool}", "FMPy,1"], table


def test_validators_reject_a_wrong_result(xc_dirs, tmp_path):
    """Negative control: a result with the cart running the other way fails the band check."""

    def flip(res):
        res["x"] = -res["x"]

    fmu_dir = tmp_path.joinpath("fmus", *xc_dirs[0].parts[-6:])
    shutil.copytree(xc_dirs[0], fmu_dir)
    r = _write_fmpy_result(fmu_dir, tmp_path, flip)
    problems = validate_cross_check_result(str(r))
    assert len(problems) == 1 and 'outside epsilon band for variable "x"' in problems[0], problems


REPORT_CELLS = ("FMU", "Opts", "In", "Ref", "Doc", "Sim", "Res")


def test_fmpy_cross_check_report_is_green(xc_dirs, tmp_path):
    """fmpy's own cross-check run (`python -m fmpy.cross_check --simulate`): it validates the
    model description, reads the _ref.opt, the _in.csv and the _ref.csv, looks for
    documentation/index.html, simulates the FMU with the input and compares the result with
    the reference.  Every cell of its report must be green (label-success)."""
    fmus = tmp_path / "fmus"
    shutil.copytree(xc_dirs[0].parents[5], fmus)
    report = tmp_path / "report.html"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "fmpy.cross_check",
            "--fmus_dir",
            str(fmus),
            "--report",
            str(report),
            "--simulate",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    html = report.read_text()
    rows = re.findall(r"<tr><td>([^<]*)</td>(.*?)</tr>", html, re.S)
    assert len(rows) == len(xc_dirs), html
    failing = {}
    for folder, cells in rows:
        labels = re.findall(
            r'<span class="label ([\w-]+)"(?: title="([^"]*)")?>([^<]*)</span>', cells
        )
        assert len(labels) == len(REPORT_CELLS), cells
        for name, (label, title, text) in zip(REPORT_CELLS, labels):
            if label != "label-success":
                failing[f"{Path(folder).name} {name}"] = f"{label} {text!r} (title {title!r})"
    if failing:
        # Say why, in the terms of fmpy 0.3.32's cross_check.check_csv_file: it reads the
        # _ref.csv selecting every output of the FMU, and marks more than 1000 samples.
        d = xc_dirs[0]
        md = read_model_description(str(d / f"{d.name}.fmu"))
        outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        ref = read_csv(str(d / f"{d.name}_ref.csv"))
        why = {
            "outputs missing from _ref.csv": sorted(set(outputs) - set(ref.dtype.names)),
            "_ref.csv samples (fmpy warns above 1000)": ref.size,
        }
        pytest.fail(f"fmpy's cross-check report is not green: {failing}; {why}")


# ---- fmu_manipulation_toolbox (fmutool -check) --------------------------------------------


def _fmutool() -> list[str]:
    exe = os.environ.get("FMUTOOL")
    if exe:
        return [exe]
    return [sys.executable, "-m", fmu_manipulation_toolbox.cli.fmutool.__name__]


def _fmutool_check(fmu: Path):
    run = subprocess.run(
        [*_fmutool(), "-input", str(fmu), "-check"], capture_output=True, text=True, timeout=120
    )
    return run.returncode, run.stdout + run.stderr


def test_fmutool_check_passes(pendulum, controller, container):
    for fmu in (pendulum, controller, container):
        rc, out = _fmutool_check(fmu)
        assert rc == 0, (fmu.name, out)
        assert "This FMU seems to be compliant with FMI-2.0." in out, out
        assert "No semantic error against the FMI-2 standard." in out, out
        assert not re.search(r"^(ERROR|WARNING)\b", out, re.M), out


def test_fmutool_check_catches_a_broken_fmu(pendulum, tmp_path):
    """Negative control: a second variable named F (a duplicate name and a second input)."""
    broken = tmp_path / "Broken.fmu"
    with (
        zipfile.ZipFile(pendulum) as src,
        zipfile.ZipFile(broken, "w", zipfile.ZIP_DEFLATED) as dst,
    ):
        for i in src.infolist():
            data = src.read(i)
            if i.filename == "modelDescription.xml":
                data = re.sub(rb'name="x"', b'name="F"', data, count=1)
            dst.writestr(i, data)
    rc, out = _fmutool_check(broken)
    assert rc != 0 and "ERROR" in out, out
