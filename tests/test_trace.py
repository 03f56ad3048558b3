"""The trace format: JSONL and MCAP round trips, helpers, malformed files."""

from __future__ import annotations

from pathlib import Path

import pytest
from fixtures_mcap import write_cell_log, write_config
from hypothesis import given, settings
from hypothesis import strategies as st

from symbolctl.errors import TraceError
from symbolctl.formats.config import load_config
from symbolctl.formats.trace import ChangeRecord, Event, StateRecord, Trace, read_trace, write_trace
from symbolctl.grounding.ground import ground_log

A = ("isInRelativePosition_1", "World", "Door")
B = ("isInRelativeOrientation_62", "Gripper", "Workpiece")
HEADER = {"format": "symbolctl-trace", "version": 1, "config": {"name": "c", "hash": "h", "path": None},
          "sources": [], "topics": [], "time_range": [10, 30], "entities": ["World", "Door"],
          "min_dwell_s": 0.15, "rate_hz": None, "interpolate": False,
          "stats": {"renormalised": 2, "skipped": 0, "truncated": None, "entities_never_seen": []}}


def _trace() -> Trace:
    pose = ((0.1, 0.2, 0.30000000000000004), (0.0, 0.0, 0.0, 1.0))
    return Trace(dict(HEADER), [StateRecord(10, frozenset({A})), Event(15, "start", "open", frozenset({A}),
                                                                      {"Door": pose}),
                                ChangeRecord(20, frozenset({B}), frozenset({A})), Event(30, "stop", None,
                                                                                      frozenset({B}), {})])


def test_jsonl_round_trip_and_helpers(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    write_trace(_trace(), path)
    lines = path.read_text().splitlines()
    assert lines[0].startswith('{"format":"symbolctl-trace","version":1,')
    assert lines[1] == '{"t":10,"type":"state","atoms":[["isInRelativePosition_1","World","Door"]]}'
    back = read_trace(path)
    assert back.records == _trace().records and back.header == HEADER
    assert back.states() == [(10, frozenset({A})), (20, frozenset({B}))]
    assert back.state_at(19) == {A} and back.state_at(25) == {B}
    assert [e.kind for e in back.events()] == ["start", "stop"]
    assert back.events()[0].poses["Door"][0][2] == 0.30000000000000004  # floats round-trip exactly
    assert back.summary() == {"records": 4, "state_changes": 1, "events": 2, "duration_s": 2e-08,
                              "entities_never_seen": [], "renormalised_quaternions": 2, "skipped": 0,
                              "truncated": None}
    with pytest.raises(TraceError, match="before the trace starts"):
        back.state_at(5)


def test_mcap_round_trip_with_pose_topics(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    log = write_cell_log(tmp_path / "cell.mcap", duration_s=3.0)
    trace = ground_log([log], config)
    out = tmp_path / "trace.mcap"
    write_trace(trace, out, format="mcap")
    back = read_trace(out)
    assert back.records == trace.records and back.header == trace.header
    from mcap.reader import make_reader
    with open(out, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert {"/tf", "/tf_static", "/demo/events", "/symbolctl/state", "/symbolctl/events"} <= topics


@pytest.mark.parametrize("lines,match", [
    (['{"format": "other"}'], r"t\.jsonl:1: not a symbolctl trace"),
    (['{"format": "symbolctl-trace", "version": 3}'],
     r"t\.jsonl:1: unsupported trace version 3 \(this symbolctl reads versions 1, 2\)"),
    (['{"format": "symbolctl-trace", "version": 2, "config": {}, "time_range": [0, 1], "entities": []}'],
     r"t\.jsonl:1: a version 2 header needs 'kinematics'"),
    (['{"format": "symbolctl-trace", "version": 1, "config": {}, "time_range": [0, 1], "entities": []}',
      '{"t": 1, "type": "change", "add": [], "remove": []}'], r"t\.jsonl:2: the first record must be a full 'state'"),
    (['{"format": "symbolctl-trace", "version": 1, "config": {}, "time_range": [0, 1], "entities": []}',
      '{"t": 1, "type": "state", "atoms": []}', '{"t": 0, "type": "state", "atoms": [["p", "a"]]}'],
     r"t\.jsonl:3: 'atoms' must be a list of \[predicate, argument, argument\]"),
    (['{"format": "symbolctl-trace", "version": 1, "config": {}, "time_range": [0, 1], "entities": []}',
      '{"t": 5, "type": "state", "atoms": []}', '{"t": 1, "type": "change", "add": [], "remove": []}'],
     r"t\.jsonl:3: records out of time order"),
    (['{"format": "symbolctl-trace", "version": 1, "config": {}, "time_range": [0, 1], "entities": []}',
      '{"t": 5, "type": "state", "atoms": []', ], r"t\.jsonl:2: invalid JSON"),
])
def test_malformed_traces_name_the_line(tmp_path: Path, lines: list[str], match: str) -> None:
    path = tmp_path / "t.jsonl"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(TraceError, match=match):
        read_trace(path)


def test_unknown_format_writes_nothing(tmp_path: Path) -> None:
    with pytest.raises(TraceError, match="unknown trace format 'csv'"):
        write_trace(_trace(), tmp_path / "t.csv", format="csv")
    assert list(tmp_path.iterdir()) == []


_HEADER_LINE = '{"format": "symbolctl-trace", "version": 1, "config": {}, "time_range": [0, 1], "entities": []}'


@pytest.mark.parametrize("record,match", [
    ("[" * 100_000, r"t\.jsonl:2: JSON nested more than 16 levels deep"),  # was RecursionError
    ('{"t": 1, "type": "state", "atoms": [], "x": ' + "[" * 17 + "]" * 17 + "}",
     r"t\.jsonl:2: JSON nested more than 16 levels deep"),
    ('{"t": NaN, "type": "state", "atoms": []}', r"t\.jsonl:2: invalid JSON: NaN is not a JSON number"),
    ('{"t": 1, "type": "state", "atoms": [], "x": -Infinity}', r"t\.jsonl:2: invalid JSON: -Infinity is not"),
    ('{"t": ' + "1" * 5000 + ', "type": "state", "atoms": []}', r"t\.jsonl:2: invalid JSON: Exceeds the limit"),
])
def test_json_beyond_the_format_names_the_line(tmp_path: Path, record: str, match: str) -> None:
    path = tmp_path / "t.jsonl"
    path.write_text(_HEADER_LINE + "\n" + record + "\n")
    with pytest.raises(TraceError, match=match):
        read_trace(path)


def test_a_line_that_is_not_utf8_is_named(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    path.write_bytes(_HEADER_LINE.encode() + b'\n{"t": 1, "type": "state", "atoms": []}\n\xff\n')
    with pytest.raises(TraceError, match=r"t\.jsonl:3: not a symbolctl trace \(not UTF-8 text\)"):
        read_trace(path)


@settings(max_examples=150, deadline=None, derandomize=True)
@given(argument=st.text(), entity=st.text(min_size=1), predicate=st.text(min_size=1))
def test_any_text_round_trips_one_record_per_line(tmp_path_factory: pytest.TempPathFactory, argument: str,
                                                  entity: str, predicate: str) -> None:
    # U+2028 in an event text once made a trace its own reader rejected ("invalid JSON").
    atom = (predicate, "World", entity)
    pose = ((0.1, 0.2, 0.3), (0.0, 0.0, 0.0, 1.0))
    trace = Trace(dict(HEADER), [StateRecord(10, frozenset({atom})),
                                 Event(15, "start", argument, frozenset({atom}), {entity: pose})])
    path = tmp_path_factory.mktemp("rt") / "t.jsonl"
    write_trace(trace, path)
    data = path.read_bytes()
    assert len(data.decode().splitlines()) == data.count(b"\n") == 3  # no other line break, by any definition
    assert read_trace(path).records == trace.records


@pytest.mark.parametrize("separator", ["\u2028", "\u2029", "\x85"])
def test_a_raw_unicode_line_separator_inside_a_string_is_read_as_text(tmp_path: Path, separator: str) -> None:
    # A trace written by another tool (or an older symbolctl) with the separator raw in a string.
    path = tmp_path / "t.jsonl"
    path.write_text(_HEADER_LINE + "\n" + '{"t": 1, "type": "state", "atoms": [["p' + separator + 'q", "a", "b"]]}\n',
                    encoding="utf-8")
    assert read_trace(path).records == [StateRecord(1, frozenset({("p" + separator + "q", "a", "b")}))]
