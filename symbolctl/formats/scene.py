"""Scene files: the world pose of each entity at one instant (DESIGN.md's scene YAML).

```yaml
Workpiece: {position: [0.4, -0.3, 0.055], orientation: [0.4248, -0.8562, -0.0588, 0.2881]}
MachineDoor: {position: [0.35, 0.35, 0.35], orientation: [0, 0, 0, 1]}
```

Positions in metres, orientations as quaternions x y z w (ROS order), all in the world frame. The
world entity itself may be left out (it is the identity).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from symbolctl.files import KeyPath, YamlDoc, load_yaml
from symbolctl.formats.config import Config
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.values import Values

Scene = dict[str, Pose]


def parse_pose(doc: YamlDoc, at: KeyPath, value: Any) -> Pose:
    """A `{position, orientation}` mapping as a `Pose`: position (3,), unit quaternion (4,)."""
    if not isinstance(value, dict):
        raise doc.error(at, "a pose must be a mapping with 'position' and 'orientation'")
    Values(doc).mapping(at, value, ("position", "orientation"), ("position", "orientation"))
    position = parse_vector(doc, at + ("position",), value["position"], 3, "[x, y, z] in metres")
    q = parse_quaternion(doc, at + ("orientation",), value["orientation"])
    return Pose(position, q / _norm(q))


def parse_quaternion(doc: YamlDoc, at: KeyPath, value: Any) -> np.ndarray:
    """Four finite numbers [x, y, z, w], not all zero (as written: not normalised)."""
    q = parse_vector(doc, at, value, 4, "a quaternion [x, y, z, w]", "quaternion")
    if float(_norm(q)) < 1e-9:
        raise doc.error(at, "zero quaternion: not a rotation")
    return q


def _norm(q: np.ndarray) -> float:
    """numpy's norm, except where squaring finite components overflows (1e308): then scaled."""
    with np.errstate(over="ignore"):
        norm = np.linalg.norm(q)
    return norm if np.isfinite(norm) else float(so3.quaternion_norms(q[None])[0])


def parse_vector(doc: YamlDoc, at: KeyPath, value: Any, size: int, what: str, unit: str = "m") -> np.ndarray:
    """`size` finite numbers within the range of `unit` (`symbolctl.values`: lengths within ±1 km)."""
    return Values(doc).vector(at, value, size, unit, what)


def parse_scene(doc: YamlDoc, at: KeyPath, data: Any, config: Config | None = None) -> Scene:
    """A mapping entity name → pose, checked against the config's entities when given."""
    if not isinstance(data, dict) or not data:
        raise doc.error(at, "a scene must be a mapping from entity names to poses")
    names = {e.name for e in config.entities} if config is not None else None
    scene: Scene = {}
    for name, value in data.items():
        if names is not None and name not in names:
            raise doc.error(at + (name,), f"unknown entity {name!r}; the config has: {', '.join(sorted(names))}")
        scene[str(name)] = parse_pose(doc, at + (name,), value)
    if config is not None:
        scene.setdefault(config.world.name, Pose.identity())
    return scene



def load_scene(path: str | os.PathLike[str], config: Config) -> Scene:
    """Read a scene YAML that has a pose for every entity the config's relations use."""
    doc = load_yaml(path)
    scene = parse_scene(doc, (), doc.data, config)
    needed = {r.reference for r in config.relations} | {r.target for r in config.relations}
    missing = sorted(n for n in needed if n not in scene)
    if missing:
        raise doc.error((), f"no pose for entit{'ies' if len(missing) > 1 else 'y'} {', '.join(missing)} "
                        "(used by the config's relations)")
    return scene
