"""World poses of the config's entities → symbolic states: each relation's symbol pair as one integer code
(`RelationCoder`), and the states of N samples of poses (`ground_poses`), for the logs and the scenes alike."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from symbolctl.errors import GroundingError
from symbolctl.formats.config import Config
from symbolctl.formats.trace import Atom, State
from symbolctl.geometry.so3 import quaternion_norms
from symbolctl.grounding import tftree
from symbolctl.symbols.relations import relation_atoms, relation_symbols

Poses = dict[str, tuple[np.ndarray, np.ndarray]]
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


class RelationCoder:
    """Each relation's (position, orientation) symbol pair as one integer code, and back to atoms.

    `kernel`: whether large batches may go through the numba relation kernel (`relation_symbols`); `pairs`
    counts the pose pairs grounded.
    """

    def __init__(self, config: Config, kernel: bool = True) -> None:
        self.config = config
        self.relations = config.relations
        self.radix = [r.orientation_bins ** 3 + 1 for r in self.relations]
        self.kernel = kernel
        self.pairs = 0
        self._atoms: dict[tuple[int, int], tuple[Atom, ...]] = {}

    def codes(self, poses: Poses, changes: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """Codes (R, N) from world poses {entity: (positions (N, 3), quaternions (N, 4))}.

        `changes` may give, per entity, the rows where its pose may differ from the row before (row 0 among
        them; `tftree.TransformTree.world_poses`): a relation of two such entities is grounded at the rows
        either changes, and its code held in between.
        """
        out = []
        for r, radix in zip(self.relations, self.radix):
            p_ref, q_ref = poses[r.reference]
            p_t, q_t = poses[r.target]
            n, rows = len(p_ref), None
            if changes is not None and r.reference in changes and r.target in changes:
                changed = np.zeros(n, bool)
                changed[changes[r.reference]] = True
                changed[changes[r.target]] = True
                if not changed.all():
                    rows = np.flatnonzero(changed)
                    p_ref, q_ref, p_t, q_t = p_ref[rows], q_ref[rows], p_t[rows], q_t[rows]
            # An optional entity absent from the log has NaN poses: its relations have no symbol (code 0).
            f_ref, f_t = np.isfinite(p_ref), np.isfinite(p_t)  # by column: np.all along rows is slow in numpy
            absent = ~(f_ref[:, 0] & f_ref[:, 1] & f_ref[:, 2] & f_t[:, 0] & f_t[:, 1] & f_t[:, 2])
            if absent.any():
                p_ref, q_ref, p_t, q_t = (np.where(absent[:, None], fill, v) for v, fill in
                                          ((p_ref, 0.0), (q_ref, _IDENTITY), (p_t, 0.0), (q_t, _IDENTITY)))
            s = relation_symbols(r, p_ref, q_ref, p_t, q_t, self.config.orientation_partition, self.kernel)
            self.pairs += len(p_ref)
            code = np.where(absent, 0, (s.position + 1) * radix + (s.orientation + 1))
            out.append(code if rows is None else code[tftree.held_rows(rows, n)])
        return np.stack(out)

    def atoms(self, i: int, code: int) -> tuple[Atom, ...]:
        key = (i, code)
        if key not in self._atoms:
            pos, ori = divmod(int(code), self.radix[i])
            self._atoms[key] = tuple(relation_atoms(self.relations[i], pos - 1, ori - 1))
        return self._atoms[key]

    def state(self, codes: Sequence[int]) -> State:
        return frozenset(a for i, c in enumerate(codes) for a in self.atoms(i, c))


def ground_poses(config: Config, positions: Mapping[str, np.ndarray],
                 quaternions: Mapping[str, np.ndarray]) -> list[State]:
    """The state at each of N samples of world poses (the world entity defaults to the identity).

    Args:
        config: the relations config.
        positions: entity → positions (N, 3) in the world frame.
        quaternions: entity → unit quaternions (N, 4), x y z w.

    Returns:
        N states (frozensets of atoms), not debounced.
    """
    poses = _pose_arrays(config, positions, quaternions)
    coder = RelationCoder(config)
    codes = coder.codes(poses)
    return [coder.state(codes[:, k]) for k in range(codes.shape[1])]


def _pose_arrays(config: Config, positions: Mapping[str, Any], quaternions: Mapping[str, Any]) -> Poses:
    needed = {r.reference for r in config.relations} | {r.target for r in config.relations}
    n = None
    poses: Poses = {}
    for name in sorted(needed | set(positions)):
        try:
            entity = config.entity(name)
        except KeyError:
            raise GroundingError(f"unknown entity {name!r}; entities are: "
                                 f"{', '.join(e.name for e in config.entities)}") from None
        if name not in positions:
            if entity.is_world or entity.optional:
                continue
            raise GroundingError(f"no pose for entity {name!r}")
        p = np.asarray(positions[name], np.float64).reshape(-1, 3)
        q = np.asarray(quaternions[name], np.float64).reshape(-1, 4)
        norm = quaternion_norms(q)
        if not np.all(norm > 1e-9) or not np.all(np.isfinite(norm)) or not np.all(np.isfinite(p)):
            raise GroundingError(f"entity {name!r} has a zero or non-finite pose")
        poses[name] = (p, q / norm[:, None])
        n = len(p) if n is None else n
        if len(p) != n or len(q) != n:
            raise GroundingError(f"entity {name!r} has {len(p)} positions and {len(q)} orientations, "
                                 f"others have {n}")
    k = n or 1
    world = config.world.name
    if world not in poses:
        poses[world] = (np.zeros((k, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (k, 1)))
    for name in needed - set(poses):  # optional entities the scene leaves out: no atoms mention them
        poses[name] = (np.full((k, 3), np.nan), np.full((k, 4), np.nan))
    return poses
