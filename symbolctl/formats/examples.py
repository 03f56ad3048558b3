"""Labelled example scenes: what `evaluate-partition --examples` checks a config's partitions against.

The examples file (YAML):

```yaml
version: 1
examples:
  - name: Pose 0                       # the label, unless `label:` is given
    relation: [Gripper, Workpiece]     # reference, target: a relation of the config
    scene:                             # world poses (scene format); the world entity may be left out
      Gripper: {position: [0.4, -0.3, 0.45], orientation: [1, 0, 0, 0]}
      Workpiece: {position: [0.4, -0.3, 0.055], orientation: [0.4248, -0.8562, -0.0588, 0.2881]}
```
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from symbolctl.formats.config import Config
from symbolctl.formats.scene import Scene, parse_scene
from symbolctl.inputs import load_yaml
from symbolctl.values import check_keys

EXAMPLES_VERSION = 1


@dataclass(frozen=True)
class Example:
    name: str
    label: str
    relation: tuple[str, str]
    scene: Scene


def load_examples(path: str | os.PathLike[str], config: Config) -> list[Example]:
    """Read and validate a labelled examples file against a config."""
    doc = load_yaml(path)
    data = doc.data
    if not isinstance(data, dict) or "examples" not in data:
        raise doc.error((), "an examples file is a mapping with an 'examples' list")
    check_keys(doc, (), data, ("version", "config", "examples"))
    if data.get("version", EXAMPLES_VERSION) != EXAMPLES_VERSION:
        raise doc.error(("version",), f"unsupported version {data['version']!r} (this symbolctl reads 1)")
    items = data["examples"]
    if not isinstance(items, list) or not items:
        raise doc.error(("examples",), "must be a non-empty list")
    pairs = {(r.reference, r.target) for r in config.relations}
    examples = []
    for i, item in enumerate(items):
        at = ("examples", i)
        if not isinstance(item, dict):
            raise doc.error(at, "each example is a mapping with name, relation and scene")
        check_keys(doc, at, item, ("name", "label", "relation", "scene"), required=("name", "relation", "scene"))
        name = item["name"]
        if not isinstance(name, str) or not name:
            raise doc.error(at + ("name",), "must be a non-empty string")
        label = item.get("label", name)
        if not isinstance(label, str) or not label:
            raise doc.error(at + ("label",), "must be a non-empty string")
        relation = item["relation"]
        if (not isinstance(relation, list) or len(relation) != 2
                or not all(isinstance(v, str) for v in relation)):
            raise doc.error(at + ("relation",), "must be [reference, target]")
        if tuple(relation) not in pairs:
            raise doc.error(at + ("relation",), f"({relation[0]}, {relation[1]}) is not a relation of the config")
        scene = parse_scene(doc, at + ("scene",), item["scene"], config)
        for entity in relation:
            if entity not in scene:
                raise doc.error(at + ("scene",), f"the scene has no pose for {entity!r}")
        examples.append(Example(name=name, label=label, relation=(relation[0], relation[1]), scene=scene))
    return examples
