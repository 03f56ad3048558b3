"""Rigid transforms as one value type: `Pose`, a position and a unit quaternion, vectorised over N.

As mink's `SE3`: `a.compose(b)` (also `a @ b`) is b given in a's frame, expressed in a's parent;
`a.inverse()`; `b.relative_to(a)` is b expressed in a's frame (`a.inverse() @ b`, computed
directly, as the paper writes it); `a.apply(points)` maps points given in a's frame to its parent.
Quaternions are x, y, z, w (ROS order), as everywhere in symbolctl. A pose holds one transform,
shapes (3,) and (4,), or N of them, (N, 3) and (N, 4); operations broadcast as numpy does, so one
pose composes with N.

Each operation is the same numpy calls, in the same order, as the code it replaced (tftree,
relation symbols, the learner's waypoints, the plan's waypoints, the simulator's grip), so every
number written to a trace, skills.yaml or plan.yaml is bit for bit what it was. The numba kernel
`symbols._relation_kernel` repeats `relative_to` operation by operation: change one, change both.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from symbolctl.geometry import so3


class Pose(NamedTuple):
    """A position (..., 3) in metres and a unit quaternion (..., 4), x y z w, both float64 arrays.

    A named tuple rather than a dataclass: `p, q = pose` and `pose[1]` keep working wherever poses
    were (position, orientation) pairs (the simulator's frames, the recorder's transforms, the
    grounding's arrays), and making one costs a tuple, which matters where a pose is made per edge
    of a transform chain. Fields are taken as given: build from lists or tuples with `Pose.of`.
    """

    position: np.ndarray
    orientation: np.ndarray

    @classmethod
    def of(cls, position: Sequence[float] | np.ndarray, orientation: Sequence[float] | np.ndarray) -> Pose:
        """A pose from any array-likes (lists in a file, tuples in a trace), as float64 arrays."""
        return cls(np.asarray(position, dtype=np.float64), np.asarray(orientation, dtype=np.float64))

    @classmethod
    def identity(cls, n: int | None = None) -> Pose:
        """The identity: one, or `n` of them stacked."""
        if n is None:
            return cls(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
        return cls(np.zeros((n, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))

    def take(self, rows: np.ndarray) -> Pose:
        """The poses at `rows` of N poses: `np.take` along the first axis, a tenth of the time of indexing
        `position[rows]` on the grounding's batches (numpy's fancy indexing copies row by row)."""
        return Pose(self.position.take(rows, axis=0), self.orientation.take(rows, axis=0))

    def compose(self, other: Pose) -> Pose:
        """`other`, given in this pose's frame, expressed in this pose's parent frame (`T_self · T_other`)."""
        return Pose(self.position + so3.rotate(self.orientation, other.position),
                    so3.multiply(self.orientation, other.orientation))

    def __matmul__(self, other: Pose) -> Pose:
        return self.compose(other)

    def inverse(self) -> Pose:
        """The inverse transform: `R⁻¹ = Rᵀ`, `p⁻¹ = −Rᵀ p`."""
        inv = so3.conjugate(self.orientation)
        return Pose(-so3.rotate(inv, self.position), inv)

    def relative_to(self, reference: Pose) -> Pose:
        """This pose expressed in `reference`'s frame: `p = R_refᵀ(p − p_ref)`, `R = R_refᵀ R` (the paper's)."""
        return Pose(self.position_relative_to(reference),
                    so3.multiply(so3.conjugate(reference.orientation), self.orientation))

    def position_relative_to(self, reference: Pose) -> np.ndarray:
        """`relative_to(reference).position` alone (a relation with one orientation bin needs no orientation)."""
        return reference.to_local(self.position)

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """Points (..., 3) given in the parent frame, in this pose's frame: the inverse of `apply`."""
        return so3.rotate(so3.conjugate(self.orientation), np.asarray(points, dtype=np.float64) - self.position)

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Points (..., 3) given in this pose's frame, mapped to its parent frame."""
        return self.position + so3.rotate(self.orientation, np.asarray(points, dtype=np.float64))

    def canonical(self) -> Pose:
        """The same pose with its quaternion's sign fixed (w > 0; see `so3.canonical`)."""
        q = so3.canonical(self.orientation)
        return Pose(self.position, q[0] if np.ndim(self.orientation) == 1 else q)
