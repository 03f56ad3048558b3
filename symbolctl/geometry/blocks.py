"""The geometry of a rigid block: its vertices (with bevels), the stable poses it rests in, the face it rests
on (the support polygon and the centre of mass's margin inside it), its top face and its rest height.

Lengths are metres, in the block's own axes unless a pose is given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose

_ON_FACE = 1e-6  # m: a vertex this close to the lowest one touches the surface (rotation vectors in degrees)


@dataclass(frozen=True)
class StablePose:
    """A rest orientation of an object's box on a flat surface (the box axes in the world frame)."""

    name: str
    quaternion: np.ndarray


@dataclass(frozen=True)
class Support:
    """What an object rests on in a stable pose: the support polygon (the convex hull of the vertices
    that touch the surface, box axes) and the margin of the centre of mass's projection inside it (m:
    its distance to the nearest edge; negative outside, by as much as it is beyond the farthest edge
    it crosses)."""

    polygon: np.ndarray  # (K, 3), box axes, in order around the face
    margin: float

    @property
    def kind(self) -> str:
        return {1: "corner", 2: "edge"}.get(len(self.polygon), "face")


def contact_normal(quaternion: np.ndarray) -> np.ndarray:
    """The outward normal, in the box axes, of the face the box rests on with orientation `quaternion`."""
    return so3.rotate(so3.conjugate(quaternion), np.array([0.0, 0.0, -1.0]))


def block_vertices(size: np.ndarray, stable_poses: Any, bevel_depth: float | None) -> np.ndarray:
    """Vertices (M, 3) of a box of `size`, with (given `bevel_depth`) one bevel per stable pose that rests
    on no box face, its plane at `bevel_depth` of the way from the centre to the edge it cuts."""
    half = np.asarray(size) / 2
    planes = [np.concatenate([s * np.eye(3)[i], [-half[i]]]) for i in range(3) for s in (1.0, -1.0)]
    if bevel_depth is not None:
        for pose in stable_poses:
            n = contact_normal(pose.quaternion)
            if np.max(np.abs(n)) < 1 - 1e-9:
                corner = np.sign(np.round(n, 9)) * half
                planes.append(np.concatenate([n, [-bevel_depth * float(n @ corner)]]))
    hs = HalfspaceIntersection(np.array(planes), np.zeros(3))
    points = hs.intersections
    return points[ConvexHull(points).vertices]


def rest_faces(vertices: np.ndarray, centre_of_mass: np.ndarray) -> list[tuple[np.ndarray, StablePose, Support]]:
    """Every face of the convex hull the shape can rest on, lowest centre first: (its outward normal in
    the box axes, the shortest rotation turning it down as an unnamed stable pose, its `Support`)."""
    hull = ConvexHull(vertices)
    faces: dict[tuple[float, ...], float] = {}
    for eq in hull.equations:
        faces[tuple(np.round(eq[:3], 9))] = float(-eq[3])  # the face's distance from the centre
    found = []
    for normal, _ in sorted(faces.items(), key=lambda f: (f[1], f[0])):  # lowest centre first
        q = turn_down(np.array(normal))
        found.append((np.array(normal), StablePose("", q), support_of(vertices, q, centre_of_mass)))
    return found


def stable_poses_of(vertices: np.ndarray, centre_of_mass: np.ndarray | None = None,
                    min_margin: float = 0.0) -> list[StablePose]:
    """The faces of the convex hull the shape rests on stably (its centre of mass, default the box's
    centre, more than `min_margin` inside the face), lowest centre first: each as the shortest rotation
    turning the face's normal down, named "Pose 0", "Pose 1", …"""
    com = np.zeros(3) if centre_of_mass is None else centre_of_mass
    stable = [pose for _, pose, support in rest_faces(vertices, com) if support.margin > max(min_margin, 1e-9)]
    return [StablePose(f"Pose {i}", pose.quaternion) for i, pose in enumerate(stable)]


def support_of(vertices: np.ndarray, quaternion: np.ndarray, centre_of_mass: np.ndarray) -> Support:
    """The support polygon of the shape resting on a flat surface with orientation `quaternion`, and the
    margin of its centre of mass inside it (`Support`)."""
    q = np.asarray(quaternion)
    world = so3.rotate(q[None], vertices)
    touching = np.abs(world[:, 2] - world[:, 2].min()) < _ON_FACE
    flat, com = world[touching][:, :2], so3.rotate(q, centre_of_mass)[:2]
    try:
        hull = ConvexHull(flat)
    except QhullError:  # fewer than 3 points off one line: it stands on a corner or an edge
        apart = np.linalg.norm(flat[:, None] - flat[None], axis=2)
        i, j = np.unravel_index(int(np.argmax(apart)), apart.shape)  # the edge's ends (i == j: a corner)
        polygon = vertices[touching][[i] if i == j else [i, j]]
        a, b = flat[i], flat[j]
        t = 0.0 if i == j else float(np.clip((com - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0))
        return Support(polygon, -float(np.linalg.norm(com - (a + t * (b - a)))))
    margin = float(np.min(-(hull.equations[:, :2] @ com + hull.equations[:, 2])))
    return Support(vertices[touching][hull.vertices], margin)


def mass_properties(vertices: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Volume (m³), centroid (m) and inertia tensor per unit density about the centroid (m⁵) of the
    convex solid `vertices` spans, uniformly dense: the sum over the tetrahedra from an inner point to
    the hull's triangles."""
    hull = ConvexHull(vertices)
    inner = vertices.mean(axis=0)
    tets = np.stack([np.broadcast_to(inner, (len(hull.simplices), 3)), *np.moveaxis(vertices[hull.simplices], 1, 0)],
                    axis=1)  # (T, 4, 3)
    edges = tets[:, 1:] - tets[:, :1]
    volumes = np.abs(np.linalg.det(edges)) / 6
    volume = float(volumes.sum())
    centroid = (volumes[:, None] * tets.mean(axis=1)).sum(axis=0) / volume
    # a tetrahedron's second moment ∫ r rᵀ dV = V/20 (Σ_i r_i r_iᵀ + (Σ_i r_i)(Σ_i r_i)ᵀ), about the centroid
    r = tets - centroid
    second = (volumes[:, None, None] / 20 * (np.einsum("tij,tik->tjk", r, r)
                                              + np.einsum("tj,tk->tjk", r.sum(axis=1), r.sum(axis=1)))).sum(axis=0)
    inertia = np.trace(second) * np.eye(3) - second
    return volume, centroid, inertia


def turn_down(n: np.ndarray) -> np.ndarray:
    """The rotation that turns the unit vector `n` to point down (world -z)."""
    down = np.array([0.0, 0.0, -1.0])
    axis = np.cross(n, down)
    if np.linalg.norm(axis) < 1e-12:
        return np.array([0.0, 0.0, 0.0, 1.0]) if n @ down > 0 else np.array([1.0, 0.0, 0.0, 0.0])
    return so3.from_axis_angle(axis / np.linalg.norm(axis), float(np.arccos(np.clip(n @ down, -1, 1))))


def top_face(vertices: np.ndarray, pose: Pose, flat: float = 1e-4) -> tuple[float, np.ndarray] | None:
    """The flat top face of a shape (`vertices` in its axes) at world `pose`: its height and its
    corners' x, y (K, 2), the corners within `flat` of the top (0.1 mm: an object at rest under physics
    may lean a little); None when the top is an edge or a corner (nothing rests on it)."""
    world = so3.rotate(np.asarray(pose.orientation)[None], vertices) + pose.position
    top = float(world[:, 2].max())
    corners = world[world[:, 2] >= top - flat, :2]
    if len(corners) < 3:
        return None
    try:
        hull = ConvexHull(corners)
    except QhullError:  # the corners are on a line: no face
        return None
    return top, corners[hull.vertices]


def rest_height(vertices: np.ndarray, quaternion: np.ndarray) -> float:
    """Height of the box's centre above the surface it rests on, rotated by `quaternion`."""
    world = so3.rotate(np.asarray(quaternion)[None], vertices)
    return float(-world[:, 2].min())
