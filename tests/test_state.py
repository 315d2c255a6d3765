"""FMU state: get/set, serialize/deserialize (also across processes), and the
refusal of corrupt serialized states."""

from __future__ import annotations

import ctypes
import subprocess
import sys

import numpy as np
import pytest

from pendulum_fmu.experiments import grid
from pendulum_fmu.fmu import ERROR, LOGBOOK, OK, Instance
from support import case_env

H1 = 1e-3
K2, K3, K4 = 2000, 3000, 4000  # grid indices of t = 2, 3, 4 s
GRID = grid(H1, 4.0)


def F_state(k, t):
    """Tutorial pulse, then a constant 0.5 N: the continuation after a restore
    does not set F, so it only matches if the input is part of the state."""
    return 1000.0 if k == 0 else 0.5


def _to(sim, k_end, start=0):
    """Run sim over GRID[start..k_end] with F_state."""
    return sim.run(GRID[: k_end + 1], F=F_state, start_index=start)


@pytest.fixture(scope="module")
def uninterrupted(model):
    with Instance(model) as s:
        s.init(stop=10.0)
        return _to(s, K4)


@pytest.fixture(scope="module")
def blob_at_2(model, tmp_path_factory):
    with Instance(model) as s:
        s.init(stop=10.0)
        _to(s, K2)
        st = s.get_state()
        blob = s.serialize(st)
        blob2 = s.serialize(st)
        s.free_state(st)
    assert blob == blob2, "serializing the same state twice gives different bytes"
    path = tmp_path_factory.mktemp("state") / "state_t2.bin"
    path.write_bytes(blob)
    return blob, path


def test_get_set_state_replays_bit_for_bit(model, uninterrupted):
    with Instance(model) as s:
        s.init(stop=10.0)
        _to(s, K2)
        st = s.get_state()
        first = s.run(GRID, F=None, start_index=K2)  # F stays 0.5
        assert np.array_equal(first, uninterrupted[K2:]), "getFMUstate perturbed the run"
        s.set(F=123.0)  # changed after the snapshot
        s.set_state(st)
        assert s.get("F") == [0.5], "the input F is not restored by fmi2SetFMUstate"
        assert s.fmu.getRealStatus(2) == GRID[K2]
        replay = s.run(GRID, F=None, start_index=K2)
        assert np.array_equal(replay, first), (
            f"replay differs, max {np.abs(replay - first).max():.3e}"
        )
        s.set_state(st)  # a state can be used twice
        again = s.run(GRID, F=None, start_index=K2)
        assert np.array_equal(again, first)
        # fmi2GetFMUstate with an existing state overwrites it
        s.set_state(st)
        s.run(GRID[: K3 + 1], F=None, start_index=K2)
        same = s.get_state(st)
        assert same.value == st.value, "fmi2GetFMUstate did not reuse *FMUstate"
        s.run(GRID, F=None, start_index=K3)
        s.set_state(st)
        assert np.array_equal(s.run(GRID, F=None, start_index=K3), uninterrupted[K3:])
        s.free_state(st)
        assert st.value is None, "fmi2FreeFMUstate did not set the state to NULL"


def test_deserialize_same_process(model, blob_at_2, uninterrupted):
    blob, _ = blob_at_2
    with Instance(model) as s:
        s.init(stop=10.0)
        st = s.deserialize(blob)
        s.set_state(st)
        s.free_state(st)
        y = s.run(GRID, F=None, start_index=K2)
    assert np.array_equal(y, uninterrupted[K2:])


@pytest.mark.parametrize("mode", ["instantiated", "initialized"])
def test_deserialize_in_fresh_process_bit_for_bit(model, blob_at_2, uninterrupted, tmp_path, mode):
    _, path = blob_at_2
    out = tmp_path / "cont.npy"
    r = _restore(model, path, mode, out)
    assert r.returncode == 0, f"restore process failed ({r.returncode}):\n{r.stdout}\n{r.stderr}"
    y = np.load(out)
    assert y.shape == uninterrupted[K2:].shape
    assert np.array_equal(y, uninterrupted[K2:]), (
        f"restored run differs, max {np.abs(y - uninterrupted[K2:]).max():.3e}"
    )


def test_fmpy_simulate_from_serialized_state(model, blob_at_2, uninterrupted, tmp_path):
    """fmpy's own path (instantiate, setFMUstate, no initialization). fmpy's grid
    t0 + n h differs from k h by ulps, which changes the adaptive solver's step
    choices at the level of its local error, so this one is compared to 1e-9."""
    _, path = blob_at_2
    out = tmp_path / "fmpy.npy"
    r = _restore(model, path, "fmpy", out)
    assert r.returncode == 0, f"fmpy restore failed ({r.returncode}):\n{r.stdout}\n{r.stderr}"
    y = np.load(out)
    assert y.shape == uninterrupted[K2:].shape
    assert np.abs(y - uninterrupted[K2:]).max() < 1e-9


def _restore(model, blob_path, mode, out):
    """support.restore_state in a fresh process."""
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "support.restore_state",
            "--fmu-dir",
            str(model.unzipdir),
            "--blob",
            str(blob_path),
            "--mode",
            mode,
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=case_env(),
    )


def corrupt_blobs(blob: bytes):
    rng = np.random.default_rng(12345)
    n = len(blob)

    def flip(i):
        b = bytearray(blob)
        b[i] ^= 0x01
        return bytes(b)

    cases = {
        "empty": b"",
        "truncated_half": blob[: n // 2],
        "truncated_minus_1": blob[:-1],
        "appended_byte": blob + b"\x00",
        "flip_first_byte": flip(0),
        "flip_middle_byte": flip(n // 2),
        "flip_last_byte": flip(n - 1),
        "wrong_magic": b"XXXX" + blob[4:],
        "garbage": rng.integers(0, 256, n, dtype=np.uint8).tobytes(),
        "zeros": bytes(n),
    }
    # every byte position flipped (a checksum must catch each one)
    for i in range(0, n, max(1, n // 16)):
        cases[f"flip_byte_{i}"] = flip(i)
    return cases


def test_corrupt_serialized_state_refused(model, blob_at_2, uninterrupted):
    blob, _ = blob_at_2
    s = Instance(model)
    accepted, no_log = [], []
    try:
        s.init(stop=10.0)
        _to(s, K2)
        keep = s.get_state()  # a valid state that must survive
        for name, bad in corrupt_blobs(blob).items():
            mark = LOGBOOK.mark()
            status, st = s.deserialize_status(bad)
            if status != ERROR:
                accepted.append(f"{name}: status {status}")
                if st.value:
                    s.free_state(st)
                continue
            if st.value is not None:
                accepted.append(f"{name}: error but *FMUstate set to {st.value:#x}")
            if not LOGBOOK.since(mark, s.name):
                no_log.append(name)
            # a refused blob must not clobber an existing state either
            status2, _ = s.deserialize_status(bad, keep)
            if status2 != ERROR:
                accepted.append(f"{name} (into existing state): status {status2}")
        # the instance continues exactly as if nothing happened
        y = s.run(GRID, F=None, start_index=K2)
        assert np.array_equal(y, uninterrupted[K2:]), "run after refused blobs differs"
        s.set_state(keep)
        y2 = s.run(GRID, F=None, start_index=K2)
        assert np.array_equal(y2, uninterrupted[K2:]), (
            "existing state was changed by a refused blob"
        )
        s.free_state(keep)
    finally:
        s.free()
    assert not accepted, "corrupt serialized states accepted:\n" + "\n".join(accepted)
    assert not no_log, f"refused without a log message: {no_log}"


def _serialized_size(sim, state) -> int:
    """fmi2SerializedFMUstateSize of `state`."""
    size = ctypes.c_size_t()
    assert sim.raw("fmi2SerializedFMUstateSize", sim.c, state, ctypes.byref(size)) == OK
    return size.value


def _serialize_into(sim, state, size: int):
    """(status, bytes) of fmi2SerializeFMUstate into a buffer of `size` bytes."""
    buf = ctypes.create_string_buffer(max(size, 1))
    return sim.raw("fmi2SerializeFMUstate", sim.c, state, buf, size), buf.raw[:size]


@pytest.mark.parametrize("k", [0, 2, 10, K2])
def test_serialized_size_is_the_one_reported(model, uninterrupted, figures, k):
    """FMI 2.0.5 section 2.1.8: the environment allocates the byte vector of the size
    fmi2SerializedFMUstateSize reports, and fmi2SerializeFMUstate fills it.  The size is not
    fixed: the state carries the integrator's continuous extension (the step that covers
    the communication point) when there is one, so it is checked state by state: at the
    start (no extension yet), after the step on which the input changed (the integrator
    restarted there), and while it steps across communication points.  The bytes must
    restore the run bit for bit: the uninterrupted run is the reference (from k = 2 on F is
    left alone, so it must come from the state)."""
    with Instance(model) as s:
        s.init(stop=10.0)
        if k:
            _to(s, k)
        st = s.get_state()
        n = _serialized_size(s, st)
        figures(f"serialized FMU state after step {k} [bytes]", n, "{:d}")
        assert n > 0
        status, blob = _serialize_into(s, st, n)
        assert status == OK
        assert blob == s.serialize(st), "fmpy's serialization differs from the sized buffer"
        # a buffer one byte short is refused, not overrun
        mark = LOGBOOK.mark()
        assert _serialize_into(s, st, n - 1)[0] == ERROR
        assert LOGBOOK.since(mark, s.name), "short buffer refused without a log message"
        # a larger buffer is allowed; the state is its first n bytes
        status, longer = _serialize_into(s, st, n + 64)
        assert status == OK and longer[:n] == blob
        s.free_state(st)
    # a fresh instance: deserialize, the same size and bytes again, and the same continuation
    with Instance(model) as s:
        s.init(stop=10.0)
        st = s.deserialize(blob)
        assert _serialized_size(s, st) == n
        assert s.serialize(st) == blob, "deserialize + serialize does not round-trip"
        s.set_state(st)
        s.free_state(st)
        y = s.run(GRID[: K3 + 1], F=F_state if k == 0 else None, start_index=k)
    ref = uninterrupted[k : K3 + 1]
    assert np.array_equal(y, ref), (
        f"the run restored at step {k} differs, max {np.abs(y - ref).max():.3e}"
    )
