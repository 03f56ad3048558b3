"""The transform tree: edges child → parent, static and timed, and world poses at many times at once.

tf2's rules (ros2/geometry2 at 1b005c6, tf2/src/buffer_core.cpp `BufferCore::setTransformImpl`,
static_cache.cpp, cache.cpp), not stricter ones; each departure from one tree is one warning
(`warnings`), never an error:
- Static transforms (from `/tf_static`) hold at all times; a later static transform of a child
  replaces the earlier one, whatever the stamps (tf2's `StaticCache::insertData` keeps the last
  received). One that disagrees (moves the frame by more than `STATIC_JUMP_M` or
  `STATIC_JUMP_RAD`) is warned about once per frame, with the size of the jump.
- The same child both static and timed (on `/tf_static` and on `/tf`): tf2 replaces the frame's
  cache with the kind of each transform that arrives (`allocateFrame` when `is_static` differs), so
  the latest to arrive wins. Here the edge becomes a timed edge: its timed samples win from the
  first one on, and a static sample counts as a sample at its own time (its stamp, or its log
  time when stamped zero) — so a static transform latched before the timed ones holds until the
  first of them, and one arriving between timed samples holds until the next, as in tf2. A static
  sample with no time at all is dropped from a timed edge. Warned once per edge.
- A frame with samples from two parents: as tf2's `TimeCache` (each sample keeps its parent;
  between two samples of different parents the earlier holds), the parent at time t is the parent
  of the frame's latest sample at or before t; warned once per frame. A static frame's parent is
  its latest static transform's.
- At an evaluation time t an edge's transform is its latest sample with stamp ≤ t (zero-order hold),
  or with `interpolate=True` the linear (translation) / slerp (rotation) blend of the samples either
  side of t (held after the last one, and at the earlier one when the two have different parents).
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
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.logs.cdr import unique

if TYPE_CHECKING:  # the log modules are not needed to hold transforms (the planner's path grounds scenes)
    from symbolctl.logs.transforms import Transforms

MAX_CHAIN_DEPTH = 1000
# A later static transform that moves its frame by more than this is warned about (re-latched
# copies of the same transform differ by rounding only).
STATIC_JUMP_M = 1e-6
STATIC_JUMP_RAD = 1e-6


@dataclass
class _Edge:
    """A child frame's samples: `par` is each sample's parent (timed), `parent` the latest one's."""

    parent: int
    static: bool
    t: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    p: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    par: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    pending: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    first_ns: int | None = None
    static_ns: int = 0  # a static edge's sample's time (its stamp, or log time), 0 if unknown
    parents: set[int] = field(default_factory=set)

    @property
    def multi_parent(self) -> bool:
        return len(self.parents) > 1

    def settle(self) -> None:
        """Merge pending samples in stamp order (stable: of equal stamps, the later read wins)."""
        if not self.pending:
            return
        t = np.concatenate([self.t] + [x[0] for x in self.pending])
        p = np.concatenate([self.p] + [x[1] for x in self.pending])
        q = np.concatenate([self.q] + [x[2] for x in self.pending])
        par = np.concatenate([self.par] + [x[3] for x in self.pending])
        self.pending.clear()
        if len(t) > 1 and np.any(t[1:] < t[:-1]):
            order = np.argsort(t, kind="stable")
            t, p, q, par = t[order], p[order], q[order], par[order]
        self.t, self.p, self.q, self.par = t, p, q, par
        if len(par):
            self.parent = int(par[-1])

    def parents_at(self, times: np.ndarray) -> np.ndarray:
        """The parent at each of `times`: its latest sample's at or before it (the first sample's before any)."""
        self.settle()
        return self.par[np.maximum(np.searchsorted(self.t, times, side="right") - 1, 0)]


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
        self.warnings: list[str] = []
        self.version = 0  # counts the changes of the tree's shape (a parent, a static edge turned timed)
        self._warned: set[tuple[str, int]] = set()

    @property
    def multi_parent(self) -> bool:
        """Whether some timed frame has samples from more than one parent."""
        return any(e.multi_parent for e in self.edges.values())

    def _warn(self, kind: str, child: int, text: str) -> None:
        if (kind, child) not in self._warned:
            self._warned.add((kind, child))
            self.warnings.append(text)

    def add(self, tr: Transforms) -> None:
        """Add a batch of samples (any order)."""
        if not len(tr):
            return
        for rows in _child_groups(tr.child):
            samples = tr.select(rows)
            t = samples.stamp_ns
            if len(t) > 1 and np.any(t[1:] < t[:-1]):  # in stamp order, the first read first among equal stamps
                samples = samples.select(np.argsort(t, kind="stable"))
            c = int(samples.child[0])
            static = samples.static
            edge = self.edges.get(c)
            if edge is None:
                edge = self.edges[c] = _Edge(int(samples.parent[0]), bool(static.all()))
                for f in (edge.parent, c):
                    if "\ufffd" in self.names[f]:  # a decoder replaced bytes that are not UTF-8 (genpy does)
                        self._warn("utf-8", f, f"frame {self.names[f]!r}: its id in the log is not UTF-8 (the bytes "
                                   "that are not were replaced by U+FFFD); a config cannot name it")
            if edge.static and not static.all():
                self._to_timed(c, edge)
            elif edge.static:
                self._add_static(c, edge, _last(rows), tr)
                continue
            elif static.any():
                self._warn_both(c, int(samples.parent[static][0]))
            self._add_timed(c, edge, samples)

    def _add_static(self, c: int, edge: _Edge, last: int, tr: Transforms) -> None:
        """The last static transform read for a child (at index `last` of `tr`) replaces the others (tf2's
        StaticCache)."""
        p, q, parent = tr.translation[last], tr.rotation[last], int(tr.parent[last])
        if len(edge.p):
            moved = float(np.linalg.norm(p - edge.p[0]))
            turned = float(so3.angle_between(edge.q[0], q)[0])
            if moved > STATIC_JUMP_M or turned > STATIC_JUMP_RAD or parent != edge.parent:
                self._warn("static", c, f"frame {self.names[c]!r}: a later static transform (parent "
                           f"{self.names[parent]!r}) moves it by {moved:.3f} m and {np.degrees(turned):.1f}°; "
                           "the latest wins, as in tf2")
        if parent != edge.parent:
            self.version += 1
        edge.parent = parent
        edge.parents = {parent}
        edge.t = np.zeros(1, np.int64)
        edge.p = p[None].copy()
        edge.q = q[None].copy()
        edge.par = np.full(1, parent, np.int32)
        edge.static_ns = int(tr.stamp_ns[last])
        edge.first_ns = 0

    def _to_timed(self, c: int, edge: _Edge) -> None:
        """A static edge that gets timed samples becomes timed; its static sample counts at its time."""
        self._warn_both(c, edge.parent)
        if len(edge.p) and edge.static_ns != 0:
            edge.pending.append((np.full(1, edge.static_ns, np.int64), edge.p, edge.q, edge.par))
            edge.first_ns = edge.static_ns
        else:
            edge.first_ns = None
        edge.static = False
        edge.t, edge.p, edge.q, edge.par = (np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 4)),
                                            np.zeros(0, np.int32))
        self.version += 1

    def _warn_both(self, c: int, parent: int) -> None:
        self._warn("both", c, f"the edge {self.names[parent]!r} → {self.names[c]!r} is published both as a "
                   "static and as a timed transform; as in tf2, the latest to arrive wins: the timed samples "
                   "from the first one on, a static one until the next timed sample")

    def _add_timed(self, c: int, edge: _Edge, samples: Transforms) -> None:
        """One child's samples of a batch, in stamp order, on its timed edge."""
        # A static sample on a timed edge counts at its time; one with no time (0) cannot be placed.
        unplaced = samples.static & (samples.stamp_ns == 0)
        if unplaced.any():
            samples = samples.select(~unplaced)
        if not len(samples):
            return
        parents = samples.parent
        if parents[0] == parents[-1] and (parents == parents[0]).all():  # one parent (the usual case)
            appearing = parents[:1]
        else:
            unique, first = np.unique(parents, return_index=True)
            appearing = unique[np.argsort(first)]
        for p in appearing:  # the samples are in stamp order: the parents in the order they appear
            if int(p) not in edge.parents:
                edge.parents.add(int(p))
                if len(edge.parents) > 1:
                    self.version += 1
                    t = int(samples.stamp_ns[parents == p][0])
                    others = ", ".join(repr(self.names[o]) for o in sorted(edge.parents - {int(p)}))
                    self._warn("parents", c, f"frame {self.names[c]!r} has more than one parent: {others} and "
                               f"{self.names[int(p)]!r} (from t={t} ns); as in tf2, at each time the parent of "
                               "its latest sample counts")
        edge.pending.append((samples.stamp_ns, samples.translation, samples.rotation, parents))
        first = int(samples.stamp_ns.min())
        edge.first_ns = first if edge.first_ns is None else min(edge.first_ns, first)
        if not edge.multi_parent:
            edge.parent = int(parents[0])

    def grows_after(self, tr: Transforms, t: int) -> bool:
        """Whether adding `tr` leaves the tree at and before time `t` as it is, and its shape too: every sample
        stamped after `t`, on a timed edge the tree has, from a parent that edge has had (a static sample on a
        timed edge counts at its stamp)."""
        if not len(tr):
            return True
        if int(tr.stamp_ns.min()) <= t:
            return False
        for pair in unique(tr.child.astype(np.int64) << 32 | tr.parent.astype(np.int64)).tolist():
            edge = self.edges.get(pair >> 32)
            if edge is None or edge.static or (pair & 0xFFFFFFFF) not in edge.parents:
                return False
        return True

    def chain(self, frame: int, root: int, at: int | None = None) -> list[int]:
        """The child frames from `frame` up to (not including) `root`, with each frame's parent at time `at`
        (default: its latest sample's); raises `BrokenChain`."""
        out: list[int] = []
        f = frame
        while f != root:
            edge = self.edges.get(f)
            if edge is None:
                raise BrokenChain(f, out, None)
            out.append(f)
            f = int(edge.parents_at(np.array([at]))[0]) if at is not None and edge.multi_parent else edge.parent
            if len(out) > len(self.edges):
                raise GroundingError(f"the transforms above frame {self.names[frame]!r} form a cycle")
            if len(out) > MAX_CHAIN_DEPTH:
                raise GroundingError(f"the chain of transforms from frame {self.names[frame]!r} to the root "
                                     f"{self.names[root]!r} is more than {MAX_CHAIN_DEPTH:,} frames deep (the limit)")
        return out

    def edges_reaching(self, frames: Sequence[int], root: int) -> list[int]:
        """Every edge on a chain from `frames` towards `root` through any parent a frame has had."""
        out: set[int] = set()
        todo = list(frames)
        while todo:
            f = todo.pop()
            edge = self.edges.get(f)
            if f == root or edge is None or f in out:
                continue
            out.add(f)
            todo.extend(edge.parents | {edge.parent})
        return sorted(out)

    def parent_changes(self, times: np.ndarray) -> np.ndarray:
        """Indices k of sorted `times` where some frame's parent differs from at times[k - 1]."""
        cuts = [np.flatnonzero(np.diff(e.parents_at(times)) != 0) + 1
                for e in self.edges.values() if e.multi_parent and not e.static]
        return unique(np.concatenate(cuts)) if cuts else np.zeros(0, np.int64)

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
        return unique(np.concatenate(parts)) if parts else np.zeros(0, np.int64)

    def edge_at(self, c: int, times: np.ndarray) -> Pose:
        """One edge's transform at `times` (N,): positions (N, 3), quaternions (N, 4)."""
        e = self.edges[c]
        if e.static:
            n = len(times)
            return Pose(np.broadcast_to(e.p[0], (n, 3)), np.broadcast_to(e.q[0], (n, 4)))
        i0 = self._sample_index(c, times)
        if not self.interpolate:
            return Pose(e.p[i0], e.q[i0])
        i1 = np.minimum(i0 + 1, len(e.t) - 1)
        if e.multi_parent:  # tf2's TimeCache::getData: samples of two parents are not blended
            i1 = np.where(e.par[i1] == e.par[i0], i1, i0)
        t0, t1 = e.t[i0], e.t[i1]
        span = (t1 - t0).astype(np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            a = np.where(span > 0, (times - t0) / span, 0.0)
        p = e.p[i0] + a[:, None] * (e.p[i1] - e.p[i0])
        return Pose(p, so3.slerp(e.q[i0], e.q[i1], a))

    def _sample_index(self, c: int, times: np.ndarray) -> np.ndarray:
        """The index of a timed edge's latest sample at or before each of `times`."""
        e = self.edges[c]
        e.settle()
        i0 = np.searchsorted(e.t, times, side="right") - 1
        if np.any(i0 < 0):
            t = int(times[np.flatnonzero(i0 < 0)[0]])
            raise GroundingError(f"no transform {self.names[e.parent]!r} → {self.names[c]!r} at or before "
                                 f"t={t} ns (first at {int(e.t[0]) if len(e.t) else 'never'})")
        return i0

    def world_poses(self, chains: dict[int, list[int]], times: np.ndarray,
                    changes: dict[int, np.ndarray] | None = None) -> dict[int, Pose]:
        """World poses of frames at `times`, composing each chain from the root down (shared prefixes once).

        With samples held (no interpolation), `changes`, if given, receives each frame's rows where its pose
        may differ from the row before (row 0 among them); elsewhere it repeats it, bit for bit.
        """
        times = np.asarray(times, np.int64)
        if not self.interpolate:
            return self._held_world_poses(chains, times, {} if changes is None else changes)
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

    def _held_world_poses(self, chains: dict[int, list[int]], times: np.ndarray,
                          changes: dict[int, np.ndarray]) -> dict[int, Pose]:
        """`world_poses` with samples held: a chain's pose changes only at the times one of its timed edges'
        sample does (a static prefix, never), so each prefix is composed at those rows alone and gathered
        back. Composing is elementwise: every row has the bits it has composed over all times."""
        n = len(times)
        first = np.zeros(1, np.intp)
        root = (first, Pose.identity(1))
        memo: dict[int, tuple[np.ndarray, Pose]] = {}  # frame: (the rows its pose changes at, the pose there)
        out = {}
        for frame, chain in chains.items():
            known = next((k for k, c in enumerate(chain) if c in memo), len(chain))
            rows, pose = memo[chain[known]] if known < len(chain) else root
            above: tuple[np.ndarray, np.ndarray] | None = None  # the timed edge above: its stamps, sample index
            for c in reversed(chain[:known]):
                e = self.edges[c]
                if e.static:
                    edge = Pose(e.p[0], e.q[0])  # one pose, broadcast over the rows
                else:
                    e.settle()
                    if above is not None and len(above[0]) == len(e.t) and np.array_equal(above[0], e.t):
                        # Stamped as the edge above (one message's transforms): the same samples, whose changes
                        # are among the rows already.
                        i0 = above[1]
                    else:
                        i0 = self._sample_index(c, times)
                        changed = np.empty(n, bool)
                        changed[0] = True
                        np.not_equal(i0[1:], i0[:-1], out=changed[1:])
                        changed[rows] = True
                        at = np.flatnonzero(changed)
                        if len(at) > len(rows):  # the prefix's pose on the new rows: its latest change's
                            pose, rows = pose.take(np.searchsorted(rows, at, side="right") - 1), at
                        above = (e.t, i0)
                    edge = Pose(e.p, e.q).take(i0.take(rows))
                pose = pose @ edge
                memo[c] = (rows, pose)
            out[frame] = pose.take(held_rows(rows, n))
            changes[frame] = rows
        return out

    def prune(self, until: int) -> None:
        """Drop timed samples no evaluation after `until` needs (keep the last one at or before it)."""
        for e in self.edges.values():
            if e.static:
                continue
            e.settle()
            k = int(np.searchsorted(e.t, until, side="right")) - 1
            if k > 0:
                e.t, e.p, e.q, e.par = e.t[k:], e.p[k:], e.q[k:], e.par[k:]


def _child_groups(child: np.ndarray) -> list[slice | np.ndarray]:
    """Each child's rows of a batch, in read order, children ascending: slices (views) when each child's rows are
    one run, as a batch's decoded transforms come (a layout's transforms one after the other), else indices."""
    cuts = (np.flatnonzero(child[1:] != child[:-1]) + 1).tolist()
    starts, ends = [0, *cuts], [*cuts, len(child)]
    firsts = child[starts].tolist()
    if len(set(firsts)) == len(firsts):
        return [slice(a, b) for _, a, b in sorted(zip(firsts, starts, ends))]
    order = np.argsort(child, kind="stable")
    bounds = [0, *(np.flatnonzero(np.diff(child[order])) + 1).tolist(), len(order)]
    return [order[a:b] for a, b in zip(bounds[:-1], bounds[1:])]


def _last(rows: slice | np.ndarray) -> int:
    """The last read of a child's rows (`_child_groups`)."""
    return rows.stop - 1 if isinstance(rows, slice) else int(rows.max())


def held_rows(changes: np.ndarray, n: int) -> np.ndarray:
    """For each of `n` rows, the latest of the sorted rows `changes` (which start at 0) at or before it: each
    index repeated up to the next change (`searchsorted(changes, arange(n), "right") - 1`, in a third of its time)."""
    return np.repeat(np.arange(len(changes)), np.diff(changes, append=n))
