"""Bad pose logs and traces, systematically: damaged MCAPs and traces either ground (read) or fail cleanly.

For every mutation (truncation at every record boundary, which includes every chunk boundary, and
at other offsets; bit flips in compressed and uncompressed files; quaternions that are zero, NaN,
infinite or huge; damaged trace files) the library either succeeds or raises a `SymbolctlError`
whose message is one line naming the file: never another exception, never a RuntimeWarning, never
a hang (each call is timed), and no output file on failure. A few of the same through the CLI.
"""

from __future__ import annotations

import struct
import time
import warnings
from pathlib import Path

import pytest
from fixtures_mcap import CELL_CONFIG, Ros2Log, write_cell_log, write_config
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from symbolctl.errors import SymbolctlError
from symbolctl.formats.config import load_config
from symbolctl.formats.trace import read_trace, write_trace
from symbolctl.grounding.ground import ground_log

ROOT = Path(__file__).resolve().parents[1]
T0 = 1_700_000_000_000_000_000
SECONDS_PER_CALL = 5.0  # a small log grounds in ~50 ms: far slower is a hang in the making
PROPERTY = settings(derandomize=True, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """A short cell log, zstd-chunked and uncompressed, in 8 kB chunks (a dozen of them), and its config."""
    tmp = tmp_path_factory.mktemp("logs")
    config = load_config(write_config(tmp))
    out = {"config": config, "tmp": tmp}
    for name, options in (("zstd", {}), ("none", {"compression": None})):
        path = write_cell_log(tmp / f"{name}.mcap", duration_s=1.2, arm_hz=50.0, camera_hz=10.0, chunk_size=8192,
                              events=((0.2, "start open_door"), (0.6, "grasp"), (1.0, "stop")), **options)
        out[name] = path.read_bytes()
    out["none-no-crc"] = _without_chunk_crcs(out["none"])
    return out


def _without_chunk_crcs(data: bytes) -> bytes:
    """The file with every chunk's CRC set to 0 (not checked): bit flips then reach the records and messages."""
    out = bytearray(data)
    for pos in _record_boundaries(data)[:-1]:
        if data[pos] == 0x06:  # Chunk: start, end, uncompressed size (u64 each), then the CRC (u32)
            out[pos + 9 + 24:pos + 9 + 28] = bytes(4)
    return bytes(out)


def _record_boundaries(data: bytes) -> list[int]:
    """The offset of every top-level record (chunks, indexes, summary, footer) and the file's end."""
    offsets, pos = [], 8
    while pos + 9 <= len(data):
        offsets.append(pos)
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        pos += 9 + length
    return offsets + [len(data)]


def _clean_outcome(path: Path, call) -> str:
    """Run `call()`: 'ok', or the message of a one-line SymbolctlError naming `path`; anything else fails."""
    started = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a numpy RuntimeWarning would reach the user's stderr
            call()
        outcome = "ok"
    except SymbolctlError as exc:
        outcome = str(exc)
        assert "\n" not in outcome and len(outcome) < 1000, outcome
        assert path.name in outcome, outcome
    assert time.perf_counter() - started < SECONDS_PER_CALL
    return outcome


def _ground_to(path: Path, config, out: Path, **options) -> str:
    """Ground `path` into `out`; on failure `out` must not exist."""
    out.unlink(missing_ok=True)
    outcome = _clean_outcome(path, lambda: write_trace(ground_log([path], config, **options), out))
    assert out.exists() == (outcome == "ok"), outcome
    return outcome


def _mutant(logs: dict, name: str, data: bytes) -> Path:
    path = logs["tmp"] / name
    path.write_bytes(data)
    return path


def test_truncation_at_every_record_boundary(logs: dict) -> None:
    data = logs["zstd"]
    boundaries = _record_boundaries(data)
    assert len(boundaries) > 20  # the fixture has the chunks (and their indexes) it is meant to have
    data_end = next(b for b in boundaries if data[b] == 0x0F)  # the summary after it is not read
    out = logs["tmp"] / "cut.jsonl"
    grounded = 0
    for cut in boundaries[:-1]:
        path = _mutant(logs, "cut.mcap", data[:cut])
        outcome = _ground_to(path, logs["config"], out)
        assert f"truncated at byte {cut}" in outcome if cut <= data_end else outcome == "ok", (cut, outcome)
        grounded += _ground_to(path, logs["config"], out, recover=True) == "ok"
    assert grounded > len(boundaries) // 3  # --recover grounds what is intact once the poses are known
    assert _ground_to(_mutant(logs, "whole.mcap", data), logs["config"], out) == "ok"


@settings(PROPERTY, max_examples=40)
@given(fraction=st.floats(0.0, 1.0), recover=st.booleans(), compression=st.sampled_from(["zstd", "none"]))
def test_truncation_at_any_offset(logs: dict, fraction: float, recover: bool, compression: str) -> None:
    data = logs[compression]
    path = _mutant(logs, "cut.mcap", data[:round(fraction * len(data))])
    _ground_to(path, logs["config"], logs["tmp"] / "cut.jsonl", recover=recover)


@settings(PROPERTY, max_examples=150)
@given(flips=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 7)), min_size=1, max_size=6),
       compression=st.sampled_from(["zstd", "none", "none-no-crc", "none-no-crc"]), recover=st.booleans(),
       rate=st.sampled_from([None, 30.0]))
def test_bit_flips(logs: dict, flips: list, compression: str, recover: bool, rate: float | None) -> None:
    data = bytearray(logs[compression])
    for where, bit in flips:
        data[8 + int(where * (len(data) - 8))] ^= 1 << bit  # past the magic: a wrong magic is refused up front
    path = _mutant(logs, "flipped.mcap", bytes(data))
    _ground_to(path, logs["config"], logs["tmp"] / "flipped.jsonl", recover=recover, rate_hz=rate)


_COMPONENT = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                       st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324, float("nan"), float("inf")]))


@settings(PROPERTY, max_examples=60)
@given(q=st.tuples(_COMPONENT, _COMPONENT, _COMPONENT, _COMPONENT), skip_bad=st.booleans())
def test_random_quaternions(logs: dict, q: tuple, skip_bad: bool) -> None:
    path = logs["tmp"] / "q.mcap"
    with Ros2Log(path) as log:
        for k in range(3):
            log.tf(T0 + k * 100_000_000, [("world", "tcp", (0.3, 0.0, 0.5), (0.0, 0.0, 0.0, 1.0)),
                                          ("world", "workpiece", (0.6, 0.1, 0.2), (0.0, 0.0, 0.0, 1.0)),
                                          ("world", "door_marker", (0.9, 0.2, 0.8), (0.0, 0.0, 0.0, 1.0))])
        log.tf(T0 + 150_000_000, [("world", "tcp", (0.3, 0.0, 0.5), q)])
    outcome = _ground_to(path, logs["config"], logs["tmp"] / "q.jsonl", skip_bad=skip_bad)
    if skip_bad:
        assert outcome == "ok"


def _good_trace(logs: dict, fmt: str) -> bytes:
    path = logs["tmp"] / f"good.{fmt}"
    if not path.exists():
        write_trace(ground_log([_mutant(logs, "good.mcap", logs["zstd"])], logs["config"]), path, format=fmt)
    return path.read_bytes()


_EDIT = st.one_of(
    st.tuples(st.just("cut"), st.floats(0.0, 1.0)),
    st.tuples(st.just("flip"), st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 7)),
    st.tuples(st.just("insert"), st.floats(0.0, 1.0), st.binary(min_size=1, max_size=8)),
    st.tuples(st.just("insert"), st.floats(0.0, 1.0), st.sampled_from(
        [b"\n", b"[" * 5000, b'"\xe2\x80\xa8"', b"NaN", b"1" * 5000, b"\xff", b"{}", b"\x00"])),
)


def _edit(data: bytes, edits: list) -> bytes:
    out = bytearray(data)
    for e in edits:
        at = int(e[1] * len(out))
        if e[0] == "cut":
            del out[at:]
        elif e[0] == "flip" and out:
            out[min(at, len(out) - 1)] ^= 1 << e[2]
        elif e[0] == "insert":
            out[at:at] = e[2]
    return bytes(out)


@settings(PROPERTY, max_examples=120)
@given(edits=st.lists(_EDIT, min_size=1, max_size=4), fmt=st.sampled_from(["jsonl", "mcap"]))
@example(edits=[("insert", 0.0, b"[" * 5000)], fmt="jsonl")  # was RecursionError
@example(edits=[("insert", 0.5, b"\xe2\x80\xa8")], fmt="jsonl")
def test_damaged_traces_read_or_fail_cleanly(logs: dict, edits: list, fmt: str) -> None:
    path = _mutant(logs, f"damaged.{fmt}", _edit(_good_trace(logs, fmt), edits))
    _clean_outcome(path, lambda: read_trace(path))


def test_a_1100_frame_chain_in_a_log_is_a_clear_error(logs: dict) -> None:
    # It gave RecursionError; chains are capped at 1,000 frames.
    path = logs["tmp"] / "deep.mcap"
    q = (0.0, 0.0, 0.0, 1.0)
    chain = [("world", "f1", (0.001, 0.0, 0.0), q)] + [(f"f{k}", f"f{k + 1}", (0.001, 0.0, 0.0), q)
                                                        for k in range(1, 1100)]
    with Ros2Log(path) as log:
        log.tf_static(T0, chain + [("f1100", "tcp", (0, 0, 0), q), ("world", "workpiece", (0.6, 0.1, 0.2), q),
                                   ("world", "door_marker", (0.9, 0.2, 0.8), q)])
        log.tf(T0, [("world", "tick", (0, 0, 0), q)])
    outcome = _ground_to(path, logs["config"], logs["tmp"] / "deep.jsonl")
    assert "more than 1,000 frames deep (the limit)" in outcome


# The CLI: one line on stderr, exit 2, no output file ---------------------------------------------------------


@pytest.mark.parametrize("mutation", ["garbage", "cut", "flip-header", "bad-rate", "late-start"])
def test_cli_on_bad_logs(logs: dict, cli, tmp_path: Path, mutation: str) -> None:
    data, args = logs["zstd"], []
    if mutation == "garbage":
        data = data[:8] + bytes(range(256)) * 4
    elif mutation == "cut":
        data = data[:_record_boundaries(data)[5]]
    elif mutation == "flip-header":
        data = data[:9] + bytes([data[9] ^ 0x80]) + data[10:]  # the header record's length
    elif mutation == "bad-rate":
        args = ["--rate", "inf"]
    else:
        args = ["--start", "1e6"]
    path = tmp_path / "bad.mcap"
    path.write_bytes(data)
    config, out = write_config(tmp_path, CELL_CONFIG), tmp_path / "out.jsonl"
    code, stdout, err = cli(["ground", path, "-c", config, "-o", out, *args])
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err, err
    assert "bad.mcap" in err or mutation == "bad-rate", err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["bad.mcap", "cell.yaml"]


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A demonstration recorded on the simulated arm, as `make demo` records them."""
    from symbolctl.commands.record import record
    from symbolctl.sim.model import default_cell_path

    out = tmp_path_factory.mktemp("demo") / "open_door.mcap"
    record([ROOT / "demos/machine_tending/scripts/open_door.yaml"], out, default_cell_path())
    return out


@pytest.mark.parametrize("rate", ["30", "1"])
def test_cli_rate_on_a_recorded_demo(demo: Path, cli, tmp_path: Path, rate: str) -> None:
    # "MemoryError: Unable to allocate 651 GiB" at --rate 30: the grid ran to the end-of-log sentinel.
    out = tmp_path / "demo.jsonl"
    code, stdout, err = cli(["ground", demo, "-c", ROOT / "configs" / "machine_tending.yaml", "-o", out,
                             "--rate", rate, "--json"])
    assert code == 0, err
    header = read_trace(out).header
    assert header["rate_hz"] == float(rate)
    assert (header["time_range"][1] - header["time_range"][0]) / 1e9 < 10  # the demo's own few seconds


def test_event_texts_with_unicode_line_separators_ground_into_a_readable_trace(logs: dict) -> None:
    # learn-skill rejected ("invalid JSON") the trace ground wrote for a start event with U+2028.
    texts = ["start a\u2028b", "start c\u2029d", "start e\x85f", "start g\u000bh"]
    path = write_cell_log(logs["tmp"] / "sep.mcap", duration_s=1.0,
                          events=[(0.1 + 0.2 * k, text) for k, text in enumerate(texts)])
    out = logs["tmp"] / "sep.jsonl"
    write_trace(ground_log([path], logs["config"]), out)
    assert [e.argument for e in read_trace(out).events()] == ["a\u2028b", "c\u2029d", "e\x85f", "g\u000bh"]
