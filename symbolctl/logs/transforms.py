"""The transforms a pose log gives, as arrays, and the checks every batch of them passes before the grounding.

The checks: a timed transform with neither a stamp nor a log time is dropped and counted
(`ReadStats.unknown_time`; the clock rule, `symbolctl.logs.clock`). Quaternions are normalised;
those off unit length by more than `NORM_TOLERANCE` are counted. A zero or non-finite quaternion
(or a translation not finite or beyond ±1 km) is an error naming topic, frame and time, or with
`skip_bad` the transform is dropped and counted.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symbolctl.errors import GroundingError
from symbolctl.geometry.so3 import quaternion_norms
from symbolctl.values import MAX_LENGTH_M

NORM_TOLERANCE = 1e-6


@dataclass
class Transforms:
    """Transforms parent → child as arrays (N samples); frames and topics are indices into tables."""

    stamp_ns: np.ndarray
    parent: np.ndarray
    child: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    static: np.ndarray
    topic: np.ndarray

    def __len__(self) -> int:
        return len(self.stamp_ns)

    @staticmethod
    def empty() -> Transforms:
        return Transforms(np.zeros(0, np.int64), np.zeros(0, np.int32), np.zeros(0, np.int32),
                          np.zeros((0, 3)), np.zeros((0, 4)), np.zeros(0, bool), np.zeros(0, np.int32))

    @staticmethod
    def concatenate(parts: Sequence[Transforms]) -> Transforms:
        if not parts:
            return Transforms.empty()
        if len(parts) == 1:
            return parts[0]
        return Transforms(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                            ("stamp_ns", "parent", "child", "translation", "rotation", "static", "topic")))

    def select(self, keep: np.ndarray | slice) -> Transforms:
        """The rows of a slice, a boolean mask or indices (by `np.take`: numpy's fancy indexing copies the rows of
        the (N, 3) and (N, 4) arrays one by one, ten times slower)."""
        if isinstance(keep, slice):
            return Transforms(self.stamp_ns[keep], self.parent[keep], self.child[keep], self.translation[keep],
                              self.rotation[keep], self.static[keep], self.topic[keep])
        rows = np.flatnonzero(keep) if keep.dtype == bool else keep
        return Transforms(*(a.take(rows, axis=0) for a in (self.stamp_ns, self.parent, self.child, self.translation,
                                                             self.rotation, self.static, self.topic)))


@dataclass
class ReadStats:
    """What reading counted: transforms renormalised, dropped as bad or of unknown time, messages read, and where a
    corrupt file was cut short (with `recover`)."""

    renormalised: int = 0
    skipped: int = 0
    truncated: str | None = None
    messages: int = 0
    unknown_time: int = 0


@dataclass
class Names:
    """What a check's error names: the file being read, and the tables a transform's indices point into."""

    path: Path | None
    topics: list[str]
    frames: list[str]


def checked(tr: Transforms, stats: ReadStats, skip_bad: bool, names: Names) -> Transforms:
    """A batch's transforms with the checks above passed: unknown times dropped, quaternions normalised."""
    return _sanitise(_known_times(tr, stats), stats, skip_bad, names)


def _known_times(tr: Transforms, stats: ReadStats) -> Transforms:
    """Drop timed transforms with neither a stamp nor a log time (counted), as the clock rule says."""
    unknown = (tr.stamp_ns == 0) & ~tr.static
    if not unknown.any():
        return tr
    stats.unknown_time += int(unknown.sum())
    return tr.select(~unknown)


def _sanitise(tr: Transforms, stats: ReadStats, skip_bad: bool, names: Names) -> Transforms:
    """Normalise quaternions (counting those off unit length); zero/NaN ones are errors or dropped."""
    if not len(tr):
        return tr
    norm = quaternion_norms(tr.rotation)
    bad = ~(norm > 1e-9) | ~np.isfinite(norm)
    # A translation is finite and within ±1 km (`symbolctl.values`, as every length symbolctl reads); checked row by
    # row only when one is not: a reduction along rows is slow.
    if not (np.abs(tr.translation) <= MAX_LENGTH_M).all():
        bad |= ~np.all(np.abs(tr.translation) <= MAX_LENGTH_M, axis=1)
    if bad.any():
        if not skip_bad:
            i = int(np.flatnonzero(bad)[0])
            q = tr.rotation[i]
            far = bool(np.isfinite(tr.translation[i]).all())
            what = (f"translation beyond ±{MAX_LENGTH_M:g} m" if far and np.isfinite(norm[i]) and norm[i] > 1e-9 else
                    "non-finite translation" if np.isfinite(norm[i]) and norm[i] > 1e-9 else
                    f"{'NaN' if np.isnan(q).any() else 'infinite' if np.isinf(q).any() else 'zero'} quaternion "
                    f"{q.tolist()}")
            raise GroundingError(
                f"{names.path}: {what} on {names.topics[tr.topic[i]]} for {names.frames[tr.parent[i]]!r} → "
                f"{names.frames[tr.child[i]]!r} at t={int(tr.stamp_ns[i])} ns "
                "(use --skip-bad to drop such transforms)")
        stats.skipped += int(bad.sum())
        keep = ~bad
        tr, norm = tr.select(keep), norm[keep]
    off = np.abs(norm - 1.0) > NORM_TOLERANCE
    stats.renormalised += int(off.sum())
    tr.rotation = tr.rotation / norm[:, None]
    return tr
