"""The clock of a pose log's transforms: the trace's clock, onto which log times are moved.

The rule: a transform's time is its own header stamp (tf2's clock, and the trace's); a stamp of
exactly zero falls back to the message's log time. Log times are moved onto the stamps' clock
when the two are different clocks (`CLOCK_SPLIT_NS`: the first timed transform with a stamp and
a log time has them more than 60 s apart, e.g. a simulated clock): by the difference measured
there, for the zero stamps and the events alike. A log time of zero is unknown: it does not
count for the log's start (`PoseLogReader.first_log_ns`), and a timed transform with neither a
stamp nor a log time is dropped and counted (`ReadStats.unknown_time`; tf2 would drop it as old
data).
"""

from __future__ import annotations

import numpy as np

CLOCK_SPLIT_NS = 60_000_000_000


class LogClock:
    """The trace clock minus the log clock (`offset_ns`), once measured on the first timed transform."""

    def __init__(self) -> None:
        self.offset_ns: int | None = None

    def log_to_trace(self, log_ns: int) -> int:
        """A log time on the trace's clock (the stamps')."""
        return log_ns + (self.offset_ns or 0)

    def times(self, stamp_ns: np.ndarray, log_ns: np.ndarray, static: bool) -> np.ndarray:
        """Transforms' times on the trace's clock; 0 where neither time is known."""
        if self.offset_ns is None and not static:
            both = np.flatnonzero((stamp_ns != 0) & (log_ns != 0))
            if len(both):
                diff = int(stamp_ns[both[0]]) - int(log_ns[both[0]])
                self.offset_ns = diff if abs(diff) > CLOCK_SPLIT_NS else 0
        return np.where(stamp_ns != 0, stamp_ns, np.where(log_ns != 0, log_ns + (self.offset_ns or 0), 0))
