"""The goal file, either predicates:

```yaml
goal:
  - isInRelativePosition_0(MachineJaws, Workpiece)
  - isInRelativePosition_42(WRF, MachineDoor)
```

or a goal scene and the relations that must hold in it, grounded for the user so nobody has to
know symbol indices:

```yaml
scene:                                    # world poses, as in a scene file
  Workpiece: {position: [0.5, 0.5, 0.2], orientation: [0, 0, 0, 1]}
  MachineDoor: {position: [0.35, 0.35, 0.35], orientation: [0, 0, 0, 1]}
relations: [[MachineJaws, Workpiece], [WRF, MachineDoor]]
```
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable

from symbolctl.formats import pddl
from symbolctl.formats.config import Config
from symbolctl.formats.scene import Scene, parse_scene
from symbolctl.inputs import load_yaml
from symbolctl.symbols import relations as symbols
from symbolctl.symbols.predicates import ORIENTATION_FAMILY, POSITION_FAMILY, symbol_family
from symbolctl.values import check_keys

_ATOM = re.compile(r"^\s*([A-Za-z][A-Za-z0-9_\-]*)\s*\(\s*([^()]*)\)\s*$")


def parse_atom(text: str) -> pddl.Atom:
    """`pred(a, b)` or `(pred a b)` → ('pred', 'a', 'b')."""
    m = _ATOM.match(text)
    if m:
        args = [a.strip() for a in m.group(2).split(",") if a.strip()]
        return (m.group(1), *args)
    t = text.strip()
    if t.startswith("(") and t.endswith(")") and "(" not in t[1:-1]:
        parts = t[1:-1].split()
        if parts:
            return tuple(parts)
    raise ValueError(f"not an atom: {text!r} (write pred(a, b) or (pred a b))")


def load_goal(path: str | os.PathLike[str], config: Config,
              library_predicates: Iterable[str] = ()) -> frozenset[pddl.Atom]:
    """Read a goal file (predicates, or a goal scene with relations).

    A predicate must be a symbol of the config (a type's `isA<Type>`, or a relation's position or
    orientation symbol within its bins); the error lists the library's predicates (`library_predicates`),
    which a goal can reach. A symbol of the config no skill mentions is no error here: the planner says
    that no skill reaches it (exit 3).
    """
    doc = load_yaml(path)
    data = doc.data
    if not isinstance(data, dict) or not ({"goal"} <= set(data) or {"scene", "relations"} <= set(data)):
        raise doc.error((), "a goal file has 'goal: [predicates]', or 'scene' and 'relations'")
    check_keys(doc, (), data, {"goal"} if "goal" in data else {"scene", "relations"})
    names = {e.name for e in config.entities}
    if "goal" in data:
        items = data["goal"]
        if not isinstance(items, list) or not items:
            raise doc.error(("goal",), "must be a non-empty list of predicates like pred(a, b)")
        types = {atom[0] for atom in symbols.type_atoms(config)}
        goal = set()
        for i, item in enumerate(items):
            try:
                atom = parse_atom(str(item))
            except ValueError as exc:
                raise doc.error(("goal", i), str(exc)) from None
            for arg in atom[1:]:
                if arg not in names:
                    raise doc.error(("goal", i), f"unknown entity {arg!r}; entities are: {', '.join(sorted(names))}")
            if atom[0] not in types and not _is_symbol(atom[0], config):
                where = "the library" if library_predicates else f"config {config.name!r}"
                raise doc.error(("goal", i), f"no predicate {atom[0]!r}; those of {where} are "
                                f"{_predicates_text(set(library_predicates) | types)}")
            arity = 1 if atom[0] in types else 2  # isA<Type>(entity), or a relation's (reference, target)
            if len(atom) - 1 != arity:
                raise doc.error(("goal", i), f"{atom[0]} takes {arity} argument{'s' if arity > 1 else ''}, "
                                f"got {len(atom) - 1}: {str(item)!r}")
            goal.add(atom)
        return frozenset(goal)
    scene = parse_scene(doc, ("scene",), data["scene"], config)
    pairs = data["relations"]
    if not isinstance(pairs, list) or not pairs:
        raise doc.error(("relations",), "must be a non-empty list of [reference, target]")
    relations = {(r.reference, r.target): r for r in config.relations}
    goal = set()
    for i, pair in enumerate(pairs):
        if (not isinstance(pair, list) or len(pair) != 2 or not all(isinstance(e, str) for e in pair)
                or tuple(pair) not in relations):
            raise doc.error(("relations", i), f"{pair!r} is not a relation [reference, target] of the config")
        relation = relations[tuple(pair)]
        for entity in pair:
            if entity not in scene:
                raise doc.error(("scene",), f"the goal scene has no pose for {entity!r}")
        atoms = _ground_relation(relation, scene, config)
        if not atoms:
            raise doc.error(("relations", i), f"({pair[0]}, {pair[1]}) is not active in the goal scene "
                            f"(farther than {relation.threshold:g} m): it cannot be a goal")
        goal.update(atoms)
    return frozenset(goal)


def _is_symbol(predicate: str, config: Config) -> bool:
    """Whether `predicate` is a position or orientation symbol some relation of the config can take."""
    family = symbol_family(predicate)
    if family is None:
        return False
    kind = "position_bins" if family[0] == POSITION_FAMILY else "orientation_bins"
    return any(family[1] < getattr(r, kind) ** 3 for r in config.relations)


def _predicates_text(predicates: set[str]) -> str:
    """Predicates in short: the types, then each symbol family's indices (a library has hundreds of them)."""
    types = sorted(p for p in predicates if symbol_family(p) is None)
    parts = [", ".join(types)] if types else []
    for family in (POSITION_FAMILY, ORIENTATION_FAMILY):
        indices = sorted(k for f, k in filter(None, map(symbol_family, predicates)) if f == family)
        parts.append(f"{family}_<k> for k in {', '.join(map(str, indices))}" if indices else
                     f"{family}_<k> of the relations' bins")
    return "; ".join(parts)


def _ground_relation(relation, scene: Scene, config: Config) -> list[pddl.Atom]:
    p_ref, q_ref = scene[relation.reference]
    p_t, q_t = scene[relation.target]
    s = symbols.relation_symbols(relation, p_ref[None], q_ref[None], p_t[None], q_t[None], config.orientation_partition)
    return symbols.relation_atoms(relation, int(s.position[0]), int(s.orientation[0]))
