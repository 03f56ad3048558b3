"""Debouncing each relation's code over time, and the trace's state records from the codes accepted.

A new value counts only once it has persisted `dwell_ns`, and is then dated to its onset, so pose
noise near a bin boundary does not flicker; a relation none of whose values persisted that long
takes its last value.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from symbolctl.formats.trace import Atom, ChangeRecord, StateRecord
from symbolctl.grounding.states import RelationCoder


class Debounce:
    """One relation's code over time: accept a new value once it has lasted `dwell_ns`."""

    def __init__(self, dwell_ns: int) -> None:
        self.dwell_ns = dwell_ns
        self.accepted: int | None = None
        self.run_value: int | None = None
        self.run_start = 0
        self.changes: list[tuple[int, int, int]] = []

    def feed(self, t: np.ndarray, c: np.ndarray) -> None:
        starts = np.concatenate([[0], np.flatnonzero(c[1:] != c[:-1]) + 1])
        for k in starts:
            v, s = int(c[k]), int(t[k])
            if v == self.run_value:
                continue
            if self.run_value is not None and s - self.run_start >= self.dwell_ns:
                self._accept(self.run_value, self.run_start)
            self.run_value, self.run_start = v, s

    def finish(self, t_last: int) -> None:
        if self.run_value is None:
            return
        if t_last - self.run_start >= self.dwell_ns or self.accepted is None:
            self._accept(self.run_value, self.run_start)

    def _accept(self, v: int, s: int) -> None:
        if self.accepted is None:
            self.accepted = v
        elif v != self.accepted:
            self.changes.append((s, self.accepted, v))
            self.accepted = v

    def initial(self) -> int:
        return self.changes[0][1] if self.changes else int(self.accepted)  # type: ignore[arg-type]


def state_records(debounce: Sequence[Debounce], coder: RelationCoder, t_first: int,
                  t_last: int) -> list[StateRecord | ChangeRecord]:
    """The trace's first state at `t_first` and a change record at each time an accepted code changes (the
    relations' changes at one time merged into one record); the debouncers are finished at `t_last`."""
    for d in debounce:
        d.finish(t_last)
    initial = [d.initial() for d in debounce]
    state = coder.state(initial)
    records: list[StateRecord | ChangeRecord] = [StateRecord(t_first, state)]
    changes = sorted((t, i, old, new) for i, d in enumerate(debounce) for t, old, new in d.changes)
    k = 0
    while k < len(changes):
        t = changes[k][0]
        add: set[Atom] = set()
        remove: set[Atom] = set()
        while k < len(changes) and changes[k][0] == t:
            _, i, old, new = changes[k]
            a_old, a_new = set(coder.atoms(i, old)), set(coder.atoms(i, new))
            add |= a_new - a_old
            remove |= a_old - a_new
            k += 1
        if add or remove:
            records.append(ChangeRecord(t, frozenset(add), frozenset(remove)))
    return records
