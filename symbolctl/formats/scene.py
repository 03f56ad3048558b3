"""Scene files: the world pose of each entity at one instant (DESIGN.md's scene YAML).

```yaml
Workpiece: {position: [0.4, -0.3, 0.055], orientation: [0.4248, -0.8562, -0.0588, 0.2881]}
MachineDoor: {position: [0.35, 0.35, 0.35], orientation: [0, 0, 0, 1]}
```

Positions in metres, orientations as quaternions x y z w (ROS order) of norm 1 (within 0.001, then
normalised: `symbolctl.values`), all in the world frame. The world entity itself may be left out (it is the
identity).
"""

from __future__ import annotations

import os
from typing import Any

from symbolctl.formats.config import Config
from symbolctl.geometry.pose import Pose
from symbolctl.inputs import KeyPath, YamlDoc, load_yaml
from symbolctl.values import Values

Scene = dict[str, Pose]


def parse_pose(doc: YamlDoc, at: KeyPath, value: Any) -> Pose:
    """A `{position, orientation}` mapping as a `Pose`: position (3,), unit quaternion (4,)."""
    if not isinstance(value, dict):
        raise doc.error(at, "a pose must be a mapping with 'position' and 'orientation'")
    return Values(doc).pose(at, value, required=True)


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
