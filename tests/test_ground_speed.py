"""What keeps `symbolctl ground` fast as a process: the modules it does not import, and the numpy shortcuts it
takes giving numpy's own results."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from cli_imports import imported_of, run_reporting_modules
from fixtures_mcap import write_cell_log, write_config
from hypothesis import given, settings
from hypothesis import strategies as st

from symbolctl.logs.cdr import unique

ROOT = Path(__file__).resolve().parents[1]
# Modules the ground command has no use for on a ROS 2 log of transforms (each costs milliseconds or more; numba,
# ~0.4 s, only once the pose pairs left to ground make its import pay: see the last test).
DEFERRED = ("numpy.ma", "numpy.polynomial", "numba", "symbolctl.formats.pddl", "symbolctl.planning", "symbolctl.sim",
            "mujoco")


def test_ground_imports_none_of_the_modules_it_does_not_need(tmp_path):
    log = tmp_path / "cell.mcap"
    write_cell_log(log, duration_s=2.0, events=[(0.5, "start open_door"), (1.5, "stop")])
    args = ["ground", str(log), "-c", str(write_config(tmp_path)), "-o", str(tmp_path / "trace.jsonl")]
    _, modules = run_reporting_modules(args)
    assert (tmp_path / "trace.jsonl").stat().st_size > 0
    assert imported_of(DEFERRED, modules) == []


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(st.integers(-(1 << 62), 1 << 62) | st.integers(0, 5), max_size=40),
       st.sampled_from([np.int64, np.int32, np.uint16]))
def test_unique_is_numpys_unique(values, dtype):
    info = np.iinfo(dtype)
    a = np.array([min(max(v, info.min), info.max) for v in values], dtype)
    got, want = unique(a), np.unique(a)
    assert got.dtype == want.dtype
    assert got.tolist() == want.tolist()


def test_radial_stretch_is_the_max_norm_formula_bit_for_bit():
    """‖v‖∞ by elementwise maxima instead of np.max along rows: the same bits, zeros, infinities and NaNs too."""
    from symbolctl.geometry import so3

    rng = np.random.default_rng(14)
    v = rng.normal(size=(400, 3)) * np.pi
    v[:40] = 0.0
    v[40:60, 1] = -0.0
    v[60:70, 2] = np.nan
    v[70:80, 0] = np.inf
    n2 = np.linalg.norm(v, axis=-1, keepdims=True)
    ninf = np.max(np.abs(v), axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        want = np.where(ninf > 0, v * (n2 / ninf), 0.0)
    with np.errstate(invalid="ignore"):
        got = so3.radial_stretch(v)
    assert got.tobytes() == want.tobytes()
    assert so3.radial_stretch(v[0]).tobytes() == want[0].tobytes()


def _message_record(channel: int, log_ns: int, payload: bytes) -> bytes:
    import struct

    body = struct.pack("<HIQQ", channel, 0, log_ns, log_ns) + payload
    return struct.pack("<BQ", 0x05, len(body)) + body


def _blocks(data: bytes, indexed: np.ndarray | None) -> list:
    from symbolctl.logs.mcap_scan import chunk_records
    from symbolctl.logs.scanning import MessageBlock

    return [(b.start.tolist(), b.length.tolist(), b.channel.tolist(), b.log_ns.tolist()) if isinstance(b, MessageBlock)
            else b for b in chunk_records(data, 0, "chunk", indexed)]


def test_a_chunks_message_index_gives_the_records_a_walk_finds_and_a_wrong_one_is_not_used(monkeypatch):
    import struct

    from symbolctl.logs import mcap_scan
    from symbolctl.logs.scanning import CorruptLog

    records = [_message_record(c, 10 * i, b"x" * (i % 5)) for i, c in enumerate([1, 2, 1, 1, 3, 2])]
    data = b"".join(records)
    offsets = np.cumsum([0] + [len(r) for r in records[:-1]]).astype(np.uint64)
    walked = _blocks(data, None)
    monkeypatch.setattr(mcap_scan, "walk_records", lambda *a: (_ for _ in ()).throw(AssertionError("walked")))
    assert _blocks(data, offsets) == walked  # the index used, no walk
    monkeypatch.undo()
    for wrong in (offsets[:-1], offsets[1:], np.sort(np.r_[offsets, offsets[2]]), offsets + 1):
        assert _blocks(data, wrong) == walked  # a wrong index: walked instead
    schema = struct.pack("<BQ", 0x03, 2 + 4 + 4 + 4) + struct.pack("<HI", 7, 0) + struct.pack("<I", 0) * 2
    with_schema = _blocks(schema + data, offsets + len(schema))
    assert with_schema[0].id == 7 and with_schema[1:] == _blocks(schema + data, None)[1:]
    short = struct.pack("<BQ", 0x05, 4) + b"abcd"
    for indexed in (None, np.array([0], np.uint64)):
        with pytest.raises(CorruptLog, match="shorter than a message header"):
            _blocks(short, indexed)


def test_the_relation_kernel_is_used_only_when_numbas_import_pays(tmp_path, monkeypatch):
    """Batches of the kernel's size go to numpy while the pose pairs left to ground, projected from the bytes read,
    would take less time in numpy than importing numba (a 1M-transform log: ~350,000 pairs), and to the kernel
    once they would take more."""
    from symbolctl.formats.config import load_config
    from symbolctl.grounding import ground, states
    from symbolctl.symbols import relations

    real = states.relation_symbols

    def numpy_only(relation, p_ref, q_ref, p_t, q_t, partition, kernel=True):
        if kernel and len(p_ref) >= relations.KERNEL_MIN_BATCH:  # what relation_symbols sends to the kernel
            raise AssertionError("the numba kernel was called")
        return real(relation, p_ref, q_ref, p_t, q_t, partition, kernel)

    monkeypatch.setattr(states, "relation_symbols", numpy_only)
    monkeypatch.setattr(relations, "KERNEL_MIN_BATCH", 16)  # every batch of this short log is the kernel's size
    log = write_cell_log(tmp_path / "cell.mcap", duration_s=3.0, chunk_size=8192)
    config = load_config(write_config(tmp_path))
    assert ground.ground_log([log], config).states()
    monkeypatch.setattr(ground, "NUMBA_IMPORT_S", 0.0)  # an import that always pays
    with pytest.raises(AssertionError, match="kernel was called"):
        ground.ground_log([log], config)
