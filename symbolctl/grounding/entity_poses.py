"""The entities' world poses in a log: each used entity's chain of frames up to the transform tree's root, and
the poses along the chains at any times.

The world pose of an entity is its frame's pose in the root's frame expressed in the world entity's
frame: the world frame itself is usually the root (nothing places it), else its topmost ancestor is
(e.g. `map` above a world entity `base_link`). An optional entity whose frame has not appeared by
the time the others have is absent from the log (NaN poses, no atoms); an entity no relation uses
has its pose where its chain is complete, else NaN. A frame with two parents (tf2: the parent of
its latest sample) has, for each run of times with the same parents, the chains of that run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from symbolctl.errors import GroundingError
from symbolctl.formats.config import Config, Entity
from symbolctl.grounding import tftree
from symbolctl.grounding.states import Poses
from symbolctl.symbols.relations import relative_pose

if TYPE_CHECKING:
    from symbolctl.logs.reader import PoseLogReader

PosePair = tuple[np.ndarray, np.ndarray]


class EntityChains:
    """The used entities' chains in the tree of a log being read, once every one is complete (`resolve`).

    Attributes:
        used: the entities a relation uses (the optional ones absent from the log left out once resolved).
        chains: frame → its chain of frames to the root, once resolved; else None.
        edges: the frames whose transforms the chains run through.
        t_ready: the first time every chain has a pose.
    """

    def __init__(self, config: Config, reader: PoseLogReader, tree: tftree.TransformTree) -> None:
        self.config = config
        self.reader = reader
        self.tree = tree
        used = {r.reference for r in config.relations} | {r.target for r in config.relations}
        self.used = [e for e in config.entities if e.name in used and not e.is_world]
        self.chains: dict[int, list[int]] | None = None
        self.version = 0  # the tree's version the chains were resolved at
        self.edges: list[int] = []
        self.t_ready = 0

    @property
    def stale(self) -> bool:
        """Resolved, and the tree has changed since (a parent changed, or a static edge turned timed)."""
        return self.chains is not None and self.tree.version != self.version

    def frame(self, name: str) -> int:
        """The index of a frame the log has (the resolved chains' frames have one)."""
        frame = self.reader.frame_index(name)
        assert frame is not None, name
        return frame

    def root(self) -> int:
        """The top of the world frame's tree: the world frame itself when nothing places it (the
        usual case), else its topmost ancestor (e.g. `map` above a world entity `base_link`)."""
        f = self.frame(self.config.world.frame)
        seen: set[int] = set()
        while f in self.tree.edges:
            if f in seen:
                raise GroundingError(f"the transforms above frame {self.config.world.frame!r} form a cycle")
            seen.add(f)
            f = self.tree.edges[f].parent
        return f

    def resolve(self) -> bool:
        """Find each used entity's chain to the tree's root (and the world frame's, if it is not
        the root); False while a frame is missing."""
        if self.reader.frame_index(self.config.world.frame) is None:
            return False
        root = self.root()
        # An optional entity whose frame has not appeared by the time the others have is absent from
        # this log: it is grounded like an entity no relation uses (NaN poses, no atoms).
        present = [e for e in self.used if not e.optional or self.reader.frame_index(e.frame) is not None]
        chains = {}
        for e in [*present, self.config.world]:
            frame = self.reader.frame_index(e.frame)
            if frame is None:
                return False
            try:
                chains[frame] = self.tree.chain(frame, root)
            except tftree.BrokenChain:
                return False
        edges = self.tree.edges_reaching(list(chains), root)
        ready = self.tree.ready_time(edges)
        if ready is None:
            return False
        self.chains, self.edges, self.t_ready, self.used = chains, edges, ready, present
        self.version = self.tree.version
        if not self.reader.joints.needed(edges):
            self.reader.joints.drop()  # /tf has the links too (robot_state_publisher ran): no more decoding
        return True

    def poses(self, times: np.ndarray, changes: dict[str, np.ndarray] | None = None) -> Poses:
        """The entities' world poses at `times`; `changes`, if given, receives the rows each pose may change at
        (`RelationCoder.codes`), for the entities where they are known."""
        assert self.chains is not None
        if not self.tree.multi_parent:
            return self._poses_along(self.chains, times, changes)
        # A frame with two parents (tf2: the parent of its latest sample): the chains of each run of
        # times with the same parents.
        root = self.root()
        parts = []
        for run in np.split(times, self.tree.parent_changes(times)):
            try:
                chains = {f: self.tree.chain(f, root, at=int(run[0])) for f in self.chains}
            except tftree.BrokenChain as b:
                raise GroundingError(f"frame {self.reader.frames[b.frame]!r} has no transform to the world frame "
                                     f"{self.config.world.frame!r} at t={int(run[0])} ns, after a change of "
                                     "parent") from None
            parts.append(self._poses_along(chains, run))
        return {name: (np.concatenate([p[name][0] for p in parts]), np.concatenate([p[name][1] for p in parts]))
                for name in parts[0]}

    def _poses_along(self, chains: dict[int, list[int]], times: np.ndarray,
                     changes: dict[str, np.ndarray] | None = None) -> Poses:
        frame_changes: dict[int, np.ndarray] = {}
        in_root = self.tree.world_poses(chains, times, frame_changes)
        n = len(times)
        world_is_root = not chains or not chains.get(self.frame(self.config.world.frame))
        changes = {} if changes is None else changes
        poses: Poses = {}
        for e in self.config.entities:
            if e.is_world:
                poses[e.name] = (np.zeros((n, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))
                changes[e.name] = np.zeros(1, np.intp)
            elif e in self.used:
                frame = self.frame(e.frame)
                poses[e.name] = self._in_world(chains, in_root, in_root[frame])
                if world_is_root and frame in frame_changes:
                    changes[e.name] = frame_changes[frame]
            else:
                poses[e.name] = self._optional_pose(e, times, chains, in_root)
        return poses

    def _in_world(self, chains: dict[int, list[int]], in_root: dict[int, PosePair], pose: PosePair) -> PosePair:
        """A pose in the tree root's frame expressed in the world entity's frame."""
        world = self.frame(self.config.world.frame)
        if not chains or not chains.get(world):
            return pose
        return relative_pose(*in_root[world], *pose)

    def _optional_pose(self, e: Entity, times: np.ndarray, chains: dict[int, list[int]],
                       in_root: dict[int, PosePair]) -> PosePair:
        """An entity no relation uses: its pose if its chain is complete, else NaN."""
        n = len(times)
        nan = (np.full((n, 3), np.nan), np.full((n, 4), np.nan))
        frame = self.reader.frame_index(e.frame)
        if frame is None:
            return nan
        try:
            chain = self.tree.chain(frame, self.root(), at=int(times[0]))
        except tftree.BrokenChain:
            return nan
        ready = self.tree.ready_time(chain)
        if ready is None or ready > int(times[0]):
            return nan
        return self._in_world(chains, in_root, self.tree.world_poses({frame: chain}, times)[frame])
