"""The skill library: learnt skills (PDDL action + waypoints) on disk as `skills.yaml` + `domain.pddl`.

`skills.yaml`, format `symbolctl-skills` version 1:

```yaml
format: symbolctl-skills
version: 1
task: machine_tending                 # the PDDL domain name
config: {name: machine_tending, hash: 3f0c...}
constants: [WRF]                      # the world frame
skills:
  - name: reorient_p6_p1
    parameters: ['?n0', '?n1']
    demonstrated_with: [Gripper, Workpiece]
    precondition: [[isAGripper, '?n0'], [isAWorkpiece, '?n1'], [isInRelativeOrientation_59, '?n0', '?n1']]
    add: [[isInRelativeOrientation_77, '?n0', '?n1']]
    delete: [[isInRelativeOrientation_59, '?n0', '?n1']]
    free_places:                      # only when the skill puts its object into a place (learn.py)
      - {type: isAWorkpiece, place: [isInRelativePosition_0, '?n0', '?x']}   # no workpiece ?x there
    distinct: [['?n2', '?n3']]        # only with parameters of one type: (not (= ?n2 ?n3))
    object: '?n1'                     # the entity the skill manipulates (null: none)
    place_target: null                # the entity the object ends in relation with (null: none)
    waypoints:                        # the TCP pose in the frame of `reference` at the skill's start
      - {kind: waypoint, reference: '?n1', position: [x, y, z], orientation: [x, y, z, w], gripper: null}
      - {kind: grasp, reference: '?n1', position: [...], orientation: [...], gripper: close}
      - ...
      - {kind: home, reference: WRF, position: [...], orientation: [...], gripper: null}
    object_final: {reference: '?n1', position: [...], orientation: [...]}   # where the object ends
    demonstrations: [{source: demo.mcap, t0_ns: ..., t1_ns: ...}]
```

References are parameters or the world constant: at plan time they resolve to the grounded
entity, whose pose in the scene before the step maps the waypoints back to the world.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from symbolctl.errors import ConfigError, LearningError
from symbolctl.files import Content, dump_yaml, write_all_atomic
from symbolctl.formats import pddl
from symbolctl.formats.config import Config
from symbolctl.inputs import KeyPath, YamlDoc, load_written
from symbolctl.values import Values, check_keys

FORMAT = "symbolctl-skills"
VERSION = 1
SKILLS_FILE = "skills.yaml"
DOMAIN_FILE = "domain.pddl"


@dataclass(frozen=True)
class Waypoint:
    """A TCP pose relative to a reference (a parameter or the world constant) and a gripper command."""

    kind: str
    reference: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    gripper: str | None = None


@dataclass(frozen=True)
class Skill:
    name: str
    action: pddl.Action
    demonstrated_with: tuple[str, ...]
    object: str | None
    place_target: str | None
    waypoints: tuple[Waypoint, ...]
    object_final: Waypoint | None
    demonstrations: tuple[dict[str, Any], ...] = field(default_factory=tuple)


@dataclass
class SkillLibrary:
    task: str
    config_name: str
    config_hash: str
    constants: tuple[str, ...]
    skills: list[Skill] = field(default_factory=list)
    source: Path | None = field(default=None, compare=False)  # the directory it was read from

    def check_config(self, config: Config) -> None:
        """A library extends or plans only with the config it was learnt with."""
        config.check_made_with(self.source or "the skill library", self.config_name, self.config_hash,
                               "learn it again with this config")

    def skill(self, name: str) -> Skill:
        for s in self.skills:
            if s.name.lower() == name.lower():
                return s
        raise LearningError(f"no skill named {name!r} in the library ({', '.join(s.name for s in self.skills)})")

    def domain(self) -> pddl.Domain:
        predicates: dict[str, int] = {}
        for s in self.skills:
            a = s.action
            for atom in a.precondition | a.add | a.delete:
                predicates[atom[0]] = len(atom) - 1
            for free in a.free_places:
                predicates[free.type_predicate] = 1
                predicates[free.place[0]] = len(free.place) - 1
        return pddl.Domain(name=self.task, predicates=predicates, constants=self.constants,
                           actions=tuple(s.action for s in self.skills))


def _atoms_yaml(atoms: Iterable[pddl.Atom]) -> list[list[str]]:
    return [list(a) for a in pddl.sorted_atoms(atoms)]


def _waypoint_yaml(w: Waypoint, with_kind: bool = True) -> dict[str, Any]:
    out: dict[str, Any] = {"kind": w.kind} if with_kind else {}
    out.update(reference=w.reference, position=[float(v) for v in w.position],
               orientation=[float(v) for v in w.orientation])
    if with_kind:
        out["gripper"] = w.gripper
    return out


def library_to_yaml(lib: SkillLibrary) -> str:
    skills = []
    for s in lib.skills:
        skills.append({
            "name": s.name,
            "parameters": list(s.action.parameters),
            "demonstrated_with": list(s.demonstrated_with),
            "precondition": _atoms_yaml(s.action.precondition),
            "add": _atoms_yaml(s.action.add),
            "delete": _atoms_yaml(s.action.delete),
            **({"free_places": [{"type": f.type_predicate, "place": list(f.place)}
                                for f in pddl.sorted_free_places(s.action.free_places)]}
               if s.action.free_places else {}),
            **({"distinct": [list(p) for p in pddl.sorted_pairs(s.action.distinct)]} if s.action.distinct else {}),
            "object": s.object,
            "place_target": s.place_target,
            "waypoints": [_waypoint_yaml(w) for w in s.waypoints],
            "object_final": None if s.object_final is None else _waypoint_yaml(s.object_final, with_kind=False),
            "demonstrations": [dict(d) for d in s.demonstrations],
        })
    data = {"format": FORMAT, "version": VERSION, "task": lib.task,
            "config": {"name": lib.config_name, "hash": lib.config_hash},
            "constants": list(lib.constants), "skills": skills}
    return dump_yaml(data)


def save_library(lib: SkillLibrary, directory: str | os.PathLike[str],
                 also: Mapping[Path, Content] | None = None) -> tuple[Path, Path]:
    """Write skills.yaml and domain.pddl, and the files of `also` with them: all complete, or none replaced.

    Args:
        also: other outputs of the same run (a problem file, the skill graph), path → content
            (text, bytes, or a function writing the file at the path it is given).
    """
    directory = Path(directory)
    domain_text = pddl.domain_pddl(lib.domain())
    skills_text = library_to_yaml(lib)
    skills_path, domain_path = directory / SKILLS_FILE, directory / DOMAIN_FILE
    write_all_atomic({skills_path: skills_text, domain_path: domain_text, **(also or {})})
    return skills_path, domain_path


def load_library(directory: str | os.PathLike[str]) -> SkillLibrary:
    """Read `directory/skills.yaml` (errors name the file and line), checked against its `domain.pddl`.

    `domain.pddl` is derived from `skills.yaml` (the planner renders the domain from the skills), so
    it must be the text `skills.yaml` gives: an edited, stale or truncated one is refused rather
    than silently ignored.
    """
    path = Path(directory) / SKILLS_FILE
    doc = load_written(path, FORMAT, VERSION, "skill library")
    data = doc.data
    config = data.get("config")
    if not isinstance(config, dict):
        raise doc.error(("config",), "must be {name: ..., hash: ...}: the config the skills were learnt with")
    skills = data.get("skills")
    if not isinstance(skills, list):
        raise doc.error(("skills",), f"must be a list of skills, got {skills!r}")
    lib = SkillLibrary(task=_string(doc, ("task",), data.get("task")),
                       config_name=_string(doc, ("config", "name"), config.get("name")),
                       config_hash=_string(doc, ("config", "hash"), config.get("hash")),
                       constants=_strings(doc, ("constants",), data.get("constants")), source=Path(directory))
    first: dict[str, int] = {}
    for i, item in enumerate(skills):
        skill = _parse_skill(doc, ("skills", i), item, lib.constants)
        if skill.name.lower() in first:
            raise doc.error(("skills", i, "name"), f"duplicate skill name {skill.name!r} "
                            f"(first at skills[{first[skill.name.lower()]}])")
        first[skill.name.lower()] = i
        lib.skills.append(skill)
    try:
        domain_text = pddl.domain_pddl(lib.domain())
    except ConfigError as exc:
        raise doc.error(("skills",), str(exc)) from None
    domain_path = Path(directory) / DOMAIN_FILE
    try:
        written = domain_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{domain_path}: no such file: regenerate it with learn-skill") from None
    except (OSError, UnicodeDecodeError):
        written = None
    if written != domain_text:
        raise ConfigError(f"{domain_path}: domain.pddl is not the one skills.yaml gives: regenerate with learn-skill")
    return lib


_SKILL_KEYS = {"name", "parameters", "demonstrated_with", "precondition", "add", "delete", "object", "place_target",
               "waypoints", "object_final", "demonstrations"}
_OPTIONAL_SKILL_KEYS = {"object_final", "demonstrations", "free_places", "distinct"}
_WAYPOINT_KINDS = ("waypoint", "grasp", "release", "home")
_GRIPPER_COMMANDS = (None, "open", "close")


def _parse_skill(doc: YamlDoc, at: KeyPath, item: Any, constants: tuple[str, ...] = ()) -> Skill:
    if not isinstance(item, dict):
        raise doc.error(at, f"a skill must be a mapping, got {item!r}")
    missing = sorted(_SKILL_KEYS - _OPTIONAL_SKILL_KEYS - set(item))
    if missing:
        raise doc.error(at, f"malformed skill: missing or wrong field {missing[0]!r}")
    name = _string(doc, at + ("name",), item["name"])
    action = pddl.Action(name=name, parameters=_strings(doc, at + ("parameters",), item["parameters"]),
                         precondition=_atoms(doc, at + ("precondition",), item["precondition"]),
                         add=_atoms(doc, at + ("add",), item["add"]),
                         delete=_atoms(doc, at + ("delete",), item["delete"]),
                         free_places=_free_places(doc, at + ("free_places",), item.get("free_places", [])),
                         distinct=_pairs(doc, at + ("distinct",), item.get("distinct", [])))
    waypoints = item["waypoints"]
    if not isinstance(waypoints, list):
        raise doc.error(at + ("waypoints",), f"must be a list of waypoints, got {waypoints!r}")
    final = item.get("object_final")
    demonstrations = item.get("demonstrations") or []
    if not isinstance(demonstrations, list) or not all(isinstance(d, dict) for d in demonstrations):
        raise doc.error(at + ("demonstrations",), "must be a list of {source, t0_ns, t1_ns}")
    # A waypoint, the object and the place are each given in a frame the step knows: a parameter or a constant.
    frames = (*action.parameters, *constants)
    for key, value in (("object", item["object"]), ("place_target", item["place_target"])):
        if value is not None and value not in frames:
            raise doc.error(at + (key,), f"{value!r} is neither a parameter of {name} nor a constant "
                            f"({', '.join(frames)})")
    for k, w in enumerate([*waypoints, *([final] if isinstance(final, dict) else [])]):
        where = at + (("waypoints", k) if k < len(waypoints) else ("object_final",))
        reference = w.get("reference") if isinstance(w, dict) else None
        if isinstance(reference, str) and reference not in frames:
            raise doc.error(where + ("reference",), f"{reference!r} is neither a parameter of {name} nor a "
                            f"constant ({', '.join(frames)})")
    return Skill(
        name=name, action=action,
        demonstrated_with=_strings(doc, at + ("demonstrated_with",), item["demonstrated_with"]),
        object=_optional_string(doc, at + ("object",), item["object"]),
        place_target=_optional_string(doc, at + ("place_target",), item["place_target"]),
        waypoints=tuple(_waypoint(doc, at + ("waypoints", k), w) for k, w in enumerate(waypoints)),
        object_final=None if final is None else _waypoint(doc, at + ("object_final",), final, final=True),
        demonstrations=tuple(demonstrations))


def _waypoint(doc: YamlDoc, at: KeyPath, item: Any, final: bool = False) -> Waypoint:
    """A waypoint, or with `final` the `object_final` pose (no kind, no gripper)."""
    keys = {"reference", "position", "orientation"} | (set() if final else {"kind", "gripper"})
    if not isinstance(item, dict):
        raise doc.error(at, f"must be a mapping with {', '.join(sorted(keys))}")
    check_keys(doc, at, item, keys, required=("reference", "position", "orientation"))
    kind = "final" if final else item.get("kind")
    if not final and kind not in _WAYPOINT_KINDS:
        raise doc.error(at + ("kind",), f"must be one of {', '.join(_WAYPOINT_KINDS)}, got {kind!r}")
    gripper = item.get("gripper")
    if gripper not in _GRIPPER_COMMANDS:
        raise doc.error(at + ("gripper",), f"must be open, close or null, got {gripper!r}")
    values = Values(doc)
    position = values.position(at + ("position",), item["position"])
    orientation = values.quaternion(at + ("orientation",), item["orientation"], normalise=False)
    return Waypoint(kind=kind, reference=_string(doc, at + ("reference",), item["reference"]),
                    position=tuple(float(v) for v in position), orientation=tuple(float(v) for v in orientation),
                    gripper=gripper)


def _string(doc: YamlDoc, at: KeyPath, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise doc.error(at, f"must be a non-empty string, got {value!r}")
    return value


def _optional_string(doc: YamlDoc, at: KeyPath, value: Any) -> str | None:
    return None if value is None else _string(doc, at, value)


def _strings(doc: YamlDoc, at: KeyPath, value: Any) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise doc.error(at, f"must be a list of names, got {value!r}")
    return tuple(value)


def _atoms(doc: YamlDoc, at: KeyPath, value: Any) -> frozenset[pddl.Atom]:
    if not isinstance(value, list) or not all(
            isinstance(a, list) and a and all(isinstance(x, str) and x for x in a) for a in value):
        raise doc.error(at, f"must be a list of atoms [predicate, argument, ...], got {value!r}")
    return frozenset(tuple(a) for a in value)


def _free_places(doc: YamlDoc, at: KeyPath, value: Any) -> frozenset[pddl.FreePlace]:
    if not isinstance(value, list) or not all(isinstance(f, dict) for f in value):
        raise doc.error(at, f"must be a list of {{type: isA<Type>, place: [predicate, ...]}}, got {value!r}")
    out = set()
    for k, f in enumerate(value):
        check_keys(doc, at + (k,), f, ("type", "place"), required=("type", "place"))
        place = _atoms(doc, at + (k, "place"), [f["place"]])
        out.add(pddl.FreePlace(_string(doc, at + (k, "type"), f["type"]), next(iter(place))))
    return frozenset(out)


def _pairs(doc: YamlDoc, at: KeyPath, value: Any) -> frozenset[tuple[str, str]]:
    if not isinstance(value, list) or not all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(x, str) and x for x in p) for p in value):
        raise doc.error(at, f"must be a list of parameter pairs [['?n0', '?n1'], ...], got {value!r}")
    return frozenset(pddl.distinct_pair(*p) for p in value)
