"""The transform tree: edges child → parent, static and timed, and world poses at many times at once.

- Each frame has at most one parent. Static transforms (from `/tf_static`) are merged by child frame
  (the newest stamp, then the last read, wins) and hold at all times. A frame that changes parent, or is published both
  static and timed, is an error: the tree would be ambiguous.
- At an evaluation time t an edge's transform is its latest sample with stamp ≤ t (zero-order hold),
  or with `interpolate=True` the linear (translation) / slerp (rotation) blend of the samples either
  side of t, held after the last one.
- Samples are kept per edge and pruned behind the evaluated time, so memory stays flat in the log's
  length.
- A chain from a frame to the root is at most `MAX_CHAIN_DEPTH` frames long (an error names the
  frame): each evaluation composes every edge of a chain, so the work grows with the square of a
  deep chain of timed edges. Real TF trees are a few dozen frames deep.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from symbolctl.errors import GroundingError
from symbolctl.geometry.pose import Pose

if TYPE_CHECKING:  # the reader is not needed to hold transforms (the planner's path grounds scenes)
    from symbolctl.logs.reader import Transforms

MAX_CHAIN_DEPTH = 1000


@dataclass
class _Edge:
    parent: int
    static: bool
    t: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    p: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    pending: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    first_ns: int | None = None

    def settle(self) -> None:
        """Merge pending samples in stamp order (stable: of equal stamps, the later read wins)."""
        if not self.pending:
            return
        t = np.concatenate([self.t] + [x[0] for x in self.pending])
        p = np.concatenate([self.p] + [x[1] for x in self.pending])
        q = np.concatenate([self.q] + [x[2] for x in self.pending])
        self.pending.clear()
        if len(t) > 1 and np.any(t[1:] < t[:-1]):
            order = np.argsort(t, kind="stable")
            t, p, q = t[order], p[order], q[order]
        self.t, self.p, self.q = t, p, q


class BrokenChain(Exception):
    """A frame's chain does not reach the root: `frame` has no parent (or `root` is another tree)."""

    def __init__(self, frame: int, chain: list[int], root: int | None) -> None:
        super().__init__(frame)
        self.frame, self.chain, self.root = frame, chain, root


class TransformTree:
    """Edges keyed by child frame index; `names` is the frame table the indices refer to."""

    def __init__(self, names: Sequence[str], *, interpolate: bool = False) -> None:
        self.names = names
        self.interpolate = interpolate
        self.edges: dict[int, _Edge] = {}

    def add(self, tr: Transforms) -> None:
        """Add a batch of samples (any order)."""
        if not len(tr):
            return
        order = np.lexsort((tr.stamp_ns, tr.child))
        child = tr.child[order]
        cuts = np.flatnonzero(np.diff(child)) + 1
        for group in np.split(order, cuts):
            c = int(tr.child[group[0]])
            parents = np.unique(tr.parent[group])
            static = bool(tr.static[group[0]])
            edge = self.edges.get(c)
            if edge is None:
                edge = self.edges[c] = _Edge(int(parents[0]), static)
            for p in parents:
                if int(p) != edge.parent:
                    t = int(tr.stamp_ns[group][tr.parent[group] == p][0])
                    raise GroundingError(
                        f"frame {self.names[c]!r} changes parent from {self.names[edge.parent]!r} to "
                        f"{self.names[int(p)]!r} at t={t} ns; re-parenting frames is not supported")
            if bool(np.any(tr.static[group] != edge.static)):
                raise GroundingError(f"frame {self.names[c]!r} is published both as a static and as a "
                                     f"timed transform (parent {self.names[edge.parent]!r})")
            if static:
                # Static transforms are timeless: the newest for a child replaces the others.
                last = group[-1]
                edge.t = np.zeros(1, np.int64)
                edge.p = tr.translation[last][None].copy()
                edge.q = tr.rotation[last][None].copy()
                edge.first_ns = 0
            else:
                edge.pending.append((tr.stamp_ns[group], tr.translation[group], tr.rotation[group]))
                first = int(tr.stamp_ns[group].min())
                edge.first_ns = first if edge.first_ns is None else min(edge.first_ns, first)

    def chain(self, frame: int, root: int) -> list[int]:
        """The child frames from `frame` up to (not including) `root`; raises `BrokenChain`."""
        out: list[int] = []
        f = frame
        while f != root:
            edge = self.edges.get(f)
            if edge is None:
                raise BrokenChain(f, out, None)
            out.append(f)
            f = edge.parent
            if len(out) > len(self.edges):
                raise GroundingError(f"the transforms above frame {self.names[frame]!r} form a cycle")
            if len(out) > MAX_CHAIN_DEPTH:
                raise GroundingError(f"the chain of transforms from frame {self.names[frame]!r} to the root "
                                     f"{self.names[root]!r} is more than {MAX_CHAIN_DEPTH:,} frames deep (the limit)")
        return out

    def ready_time(self, edges: Sequence[int]) -> int | None:
        """The first time every one of `edges` has a sample (static ones always do), or None."""
        times = []
        for c in edges:
            e = self.edges[c]
            if not e.static:
                e.settle()
                if not len(e.t):
                    return None
                times.append(int(e.t[0]))
        return max(times, default=0)

    def last_time(self, edges: Sequence[int]) -> int | None:
        """The latest stamp of the timed samples of `edges` (None when all are static)."""
        last = None
        for c in edges:
            e = self.edges[c]
            if not e.static:
                e.settle()
                if len(e.t):
                    last = int(e.t[-1]) if last is None else max(last, int(e.t[-1]))
        return last

    def sample_times(self, edges: Sequence[int], after: int, until: int) -> np.ndarray:
        """Sorted unique stamps of the timed samples of `edges` in (after, until]."""
        parts = []
        for c in edges:
            e = self.edges[c]
            if e.static:
                continue
            e.settle()
            lo, hi = np.searchsorted(e.t, [after, until], side="right")
            parts.append(e.t[lo:hi])
        return np.unique(np.concatenate(parts)) if parts else np.zeros(0, np.int64)

    def edge_at(self, c: int, times: np.ndarray) -> Pose:
        """One edge's transform at `times` (N,): positions (N, 3), quaternions (N, 4)."""
        e = self.edges[c]
        if e.static:
            n = len(times)
            return Pose(np.broadcast_to(e.p[0], (n, 3)), np.broadcast_to(e.q[0], (n, 4)))
        e.settle()
        i0 = np.searchsorted(e.t, times, side="right") - 1
        if np.any(i0 < 0):
            t = int(times[np.flatnonzero(i0 < 0)[0]])
            raise GroundingError(f"no transform {self.names[e.parent]!r} → {self.names[c]!r} at or before "
                                 f"t={t} ns (first at {int(e.t[0]) if len(e.t) else 'never'})")
        if not self.interpolate:
            return Pose(e.p[i0], e.q[i0])
        i1 = np.minimum(i0 + 1, len(e.t) - 1)
        t0, t1 = e.t[i0], e.t[i1]
        span = (t1 - t0).astype(np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            a = np.where(span > 0, (times - t0) / span, 0.0)
        p = e.p[i0] + a[:, None] * (e.p[i1] - e.p[i0])
        return Pose(p, slerp(e.q[i0], e.q[i1], a))

    def world_poses(self, chains: dict[int, list[int]], times: np.ndarray) -> dict[int, Pose]:
        """World poses of frames at `times`, composing each chain from the root down (shared prefixes once)."""
        times = np.asarray(times, np.int64)
        root = Pose.identity(len(times))
        memo: dict[int, Pose] = {}
        out = {}
        for frame, chain in chains.items():
            # A loop, not recursion: a chain may be deeper than Python's recursion limit. The
            # frames above the nearest one already composed were composed with it.
            known = next((k for k, c in enumerate(chain) if c in memo), len(chain))
            pose = memo[chain[known]] if known < len(chain) else root
            for c in reversed(chain[:known]):
                pose = memo[c] = pose @ self.edge_at(c, times)
            out[frame] = pose
        return out

    def prune(self, until: int) -> None:
        """Drop timed samples no evaluation after `until` needs (keep the last one at or before it)."""
        for e in self.edges.values():
            if e.static:
                continue
            e.settle()
            k = int(np.searchsorted(e.t, until, side="right")) - 1
            if k > 0:
                e.t, e.p, e.q = e.t[k:], e.p[k:], e.q[k:]


def slerp(q0: np.ndarray, q1: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation of unit quaternions (N, 4) by fractions a (N,), shortest path."""
    dot = np.einsum("ij,ij->i", q0, q1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    dot = np.clip(np.abs(dot), -1.0, 1.0)
    theta = np.arccos(dot)
    s = np.sin(theta)
    small = s < 1e-9
    with np.errstate(invalid="ignore", divide="ignore"):
        w0 = np.where(small, 1.0 - a, np.sin((1.0 - a) * theta) / s)
        w1 = np.where(small, a, np.sin(a * theta) / s)
    q = w0[:, None] * q0 + w1[:, None] * q1
    return q / np.linalg.norm(q, axis=1, keepdims=True)
