"""The relations config: entities, the world frame, and the relations that make symbols.

A relation's `reference` and `target` are each an entity name or `{type: T}`, every entity of type
T: a relation by type expands over every ordered pair of distinct entities of those types, in
config order (references outer, targets inner), and the expanded relations are the config's
relations (what is grounded, shown by `evaluate-partition` and hashed). An entity may be
`optional: true`: a log without its frame grounds without it (no atoms mention it) instead of
failing. `learning: {places_must_be_free: false}` switches off the learner's free-place
preconditions, `learning: {objects_must_be_free: false}` its free-object ones
(symbolctl/learning/learn.py); they change no symbol, so they are not in the hash.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from symbolctl.errors import ConfigError
from symbolctl.inputs import YamlDoc, load_yaml
from symbolctl.symbols.partitions import PARTITIONS
from symbolctl.values import MAX_LENGTH_M, check_keys, is_number, problem_with

CONFIG_VERSION = 1
DEFAULT_PARTITION = "stretched-adjusted"
# Bins per axis are capped so that no config makes big work: the tuning report sweeps every bin
# count up to the configured one, ~0.4 s of CPU per orientation count on the shipped examples (position
# counts are cheap), and 10^6 bins per axis took minutes, 10^9 ran out of memory. 100 position bins are
# 10^6 position symbols per relation; 32 orientation bins are 32,768 orientation symbols (cells of
# about 11 degrees), finer than any demonstration resolves.
MAX_BINS = {"position_bins": 100, "orientation_bins": 32}


def tf2_frame_id(name: str) -> str:
    """A frame id as tf2 sees it: one leading slash stripped (tf2's `stripSlash`), so tf1's `/base_link` is
    tf2's `base_link`; configs and logs may spell a frame either way."""
    return name[1:] if name.startswith("/") else name


@dataclass(frozen=True)
class Entity:
    """Something whose pose is tracked. `type` names the `isA<Type>` predicate (None for the world)."""

    name: str
    frame: str
    type: str | None
    is_world: bool = False
    optional: bool = False  # may be absent from a log: then absent from the state


@dataclass(frozen=True)
class Relation:
    """An ordered pair (reference, target) and the partition that turns its relative pose into symbols."""

    reference: str
    target: str
    threshold: float
    position_bins: int
    orientation_bins: int
    # Where a relation by type came from, e.g. "relations[1] ({type: Slot}, {type: Workpiece})"; None for
    # a relation between two named entities. Not part of the symbols (or the hash).
    declared: str | None = field(default=None, compare=False)

    @property
    def emits_position(self) -> bool:
        """A one-bin position symbol is implied by any orientation symbol, so it is left out then."""
        return self.position_bins > 1 or self.orientation_bins == 1

    @property
    def emits_orientation(self) -> bool:
        """A one-bin orientation symbol is implied by the position symbol."""
        return self.orientation_bins > 1


@dataclass(frozen=True)
class Config:
    """A validated relations config."""

    name: str
    path: Path | None
    orientation_partition: str
    entities: tuple[Entity, ...]
    relations: tuple[Relation, ...]
    places_must_be_free: bool = True
    objects_must_be_free: bool = True

    @property
    def world(self) -> Entity:
        return next(e for e in self.entities if e.is_world)

    def entity(self, name: str) -> Entity:
        for entity in self.entities:
            if entity.name == name:
                return entity
        raise KeyError(name)

    def canonical(self) -> dict[str, Any]:
        """The content that defines the symbols, independent of YAML formatting."""
        return {
            "version": CONFIG_VERSION,
            "name": self.name,
            "orientation_partition": self.orientation_partition,
            "entities": [
                # `optional` only when set, so that configs without it keep their hash.
                {"name": e.name, "frame": e.frame, "type": e.type, "world": e.is_world,
                 **({"optional": True} if e.optional else {})}
                for e in self.entities
            ],
            "relations": [
                {"reference": r.reference, "target": r.target, "threshold": r.threshold,
                 "position_bins": r.position_bins, "orientation_bins": r.orientation_bins}
                for r in self.relations
            ],
        }

    @property
    def hash(self) -> str:
        """A short SHA-256 of the canonical content: traces, libraries and plans record it."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def check_made_with(self, where: object, name: object, config_hash: object, remedy: str) -> None:
        """Refuse a file made with another config (the one check for traces, libraries and plans).

        Args:
            where: the file, or what it is when there is no file ("the skill library").
            name, config_hash: the config the file records.
            remedy: what to do, e.g. "ground it again with this config".
        """
        if config_hash != self.hash:
            raise ConfigError(f"{where}: made with config {name!r} (hash {config_hash}), not with {self.name!r} "
                              f"(hash {self.hash}): {remedy}")


_TOP_KEYS = {"version", "name", "orientation_partition", "entities", "relations", "learning"}
_ENTITY_KEYS = {"name", "frame", "type", "world", "optional"}
_LEARNING_KEYS = ("places_must_be_free", "objects_must_be_free")
_RELATION_KEYS = {"reference", "target", "threshold", "position_bins", "orientation_bins"}


def load_config(path: str | os.PathLike[str]) -> Config:
    """Read and validate a relations config; every problem is a `ConfigError` with file and line."""
    doc = load_yaml(path)
    return parse_config(doc)


def parse_config(doc: YamlDoc) -> Config:
    data = doc.data
    if not isinstance(data, dict):
        raise doc.error((), "the config must be a mapping with 'entities' and 'relations'")
    check_keys(doc, (), data, _TOP_KEYS, required={"entities", "relations"})
    version = data.get("version", CONFIG_VERSION)
    if version != CONFIG_VERSION:
        raise doc.error(("version",), f"unsupported version {version!r} (this symbolctl reads {CONFIG_VERSION})")
    name = data.get("name", doc.path.stem)
    if not isinstance(name, str) or not name:
        raise doc.error(("name",), "must be a non-empty string")
    partition = data.get("orientation_partition", DEFAULT_PARTITION)
    if not isinstance(partition, str) or partition not in PARTITIONS:
        raise doc.error(("orientation_partition",),
                        f"unknown partition {partition!r}; one of: {', '.join(PARTITIONS)}")

    entities = _parse_entities(doc, data["entities"])
    relations = _parse_relations(doc, data["relations"], entities)
    return Config(name=name, path=doc.path, orientation_partition=partition,
                  entities=tuple(entities), relations=tuple(relations),
                  **_parse_learning(doc, data.get("learning", {})))


def _parse_learning(doc: YamlDoc, item: Any) -> dict[str, bool]:
    if not isinstance(item, dict):
        raise doc.error(("learning",), "must be a mapping, e.g. {places_must_be_free: false}")
    check_keys(doc, ("learning",), item, _LEARNING_KEYS)
    out = {}
    for key in _LEARNING_KEYS:
        value = item.get(key, True)
        if not isinstance(value, bool):
            raise doc.error(("learning", key), "must be true or false")
        out[key] = value
    return out


def _parse_entities(doc: YamlDoc, items: Any) -> list[Entity]:
    if not isinstance(items, list) or not items:
        raise doc.error(("entities",), "must be a non-empty list of entities")
    entities: list[Entity] = []
    names: dict[str, int] = {}
    frames: dict[str, int] = {}
    for i, item in enumerate(items):
        at = ("entities", i)
        if not isinstance(item, dict):
            raise doc.error(at, "each entity must be a mapping with 'name' and 'frame'")
        check_keys(doc, at, item, _ENTITY_KEYS, required={"name", "frame"})
        name = _identifier(doc, at + ("name",), item["name"])
        if name in names:
            raise doc.error(at + ("name",), f"duplicate entity name {name!r} (first at entities[{names[name]}])")
        names[name] = i
        frame = item["frame"]
        if isinstance(frame, str):
            frame = tf2_frame_id(frame)  # "/base_link" and "base_link" are one frame, as in the logs
        if not isinstance(frame, str) or not frame:
            raise doc.error(at + ("frame",), "must be a non-empty frame id")
        if frame in frames:
            raise doc.error(at + ("frame",), f"frame {frame!r} is already used by entities[{frames[frame]}]")
        frames[frame] = i
        is_world = item.get("world", False)
        if not isinstance(is_world, bool):
            raise doc.error(at + ("world",), "must be true or false")
        optional = item.get("optional", False)
        if not isinstance(optional, bool):
            raise doc.error(at + ("optional",), "must be true or false")
        type_ = item.get("type")
        if is_world:
            if optional:
                raise doc.error(at + ("optional",), "the world frame cannot be optional")
            if type_ is not None:
                raise doc.error(at + ("type",), "the world frame is a PDDL constant and has no type")
        else:
            if type_ is None:
                raise doc.error(at, "missing field 'type' (names the isA<Type> predicate)")
            type_ = _identifier(doc, at + ("type",), type_)
        entities.append(Entity(name=name, frame=frame, type=type_, is_world=is_world, optional=optional))
    worlds = [i for i, e in enumerate(entities) if e.is_world]
    if len(worlds) != 1:
        at = ("entities", worlds[1]) if worlds else ("entities",)
        raise doc.error(at, f"exactly one entity must have 'world: true' (found {len(worlds)})")
    return entities


def _parse_relations(doc: YamlDoc, items: Any, entities: list[Entity]) -> list[Relation]:
    if not isinstance(items, list) or not items:
        raise doc.error(("relations",), "must be a non-empty list of relations")
    relations: list[Relation] = []
    pairs: dict[tuple[str, str], int] = {}
    for i, item in enumerate(items):
        at = ("relations", i)
        if not isinstance(item, dict):
            raise doc.error(at, "each relation must be a mapping")
        check_keys(doc, at, item, _RELATION_KEYS, required=_RELATION_KEYS)
        references = _relation_end(doc, at + ("reference",), item["reference"], entities)
        targets = _relation_end(doc, at + ("target",), item["target"], entities)
        by_type = isinstance(item["reference"], dict) or isinstance(item["target"], dict)
        expanded = [(r, t) for r in references for t in targets if r != t]
        if not expanded:
            raise doc.error(at + ("target",), "reference and target must be different entities" if not by_type
                            else "expands to no pair of distinct entities")
        threshold = item["threshold"]
        if not is_number(threshold):
            raise doc.error(at + ("threshold",), f"must be a number in metres, got {threshold!r}")
        if problem_with(threshold, "m") is not None or not threshold > 0:
            raise doc.error(at + ("threshold",), f"must be a positive, finite distance in metres, at most "
                            f"{MAX_LENGTH_M:g} m, got {threshold!r}")
        bins = []
        for key in ("position_bins", "orientation_bins"):
            value = item[key]
            if isinstance(value, bool) or not isinstance(value, int):
                raise doc.error(at + (key,), f"must be a whole number of bins per axis, got {value!r}")
            if value < 1:
                raise doc.error(at + (key,), f"must be at least 1, got {value}")
            if value > MAX_BINS[key]:
                raise doc.error(at + (key,), f"must be at most {MAX_BINS[key]} bins per axis "
                                f"({MAX_BINS[key] ** 3:,} symbols), got {value}")
            bins.append(value)
        declared = (f"relations[{i}] ({_end_text(item['reference'])}, {_end_text(item['target'])})"
                    if by_type else None)
        for reference, target in expanded:
            if (reference, target) in pairs:
                first = pairs[(reference, target)]
                raise doc.error(at, f"the pair ({reference}, {target}) is already relations[{first}]")
            pairs[(reference, target)] = i
            relations.append(Relation(reference=reference, target=target, threshold=float(threshold),
                                      position_bins=bins[0], orientation_bins=bins[1], declared=declared))
    return relations


def _relation_end(doc: YamlDoc, at: tuple[Any, ...], value: Any, entities: list[Entity]) -> list[str]:
    """The entities a relation's reference or target names: one entity, or `{type: T}`: all of type T."""
    if isinstance(value, dict) and set(value) == {"type"}:
        of_type = [e.name for e in entities if e.type == value["type"]]
        if not of_type:
            types = sorted({e.type for e in entities if e.type is not None})
            raise doc.error(at + ("type",), f"no entity has type {value['type']!r}; types are: {', '.join(types)}")
        return of_type
    names = [e.name for e in entities]
    if not isinstance(value, str) or value not in names:
        raise doc.error(at, f"unknown entity {value!r}; entities are: {', '.join(sorted(names))}, "
                        "or {type: T} for every entity of type T")
    return [value]


def _end_text(value: Any) -> str:
    return f"{{type: {value['type']}}}" if isinstance(value, dict) else str(value)


def _identifier(doc: YamlDoc, at: tuple[Any, ...], value: Any) -> str:
    if not isinstance(value, str) or not value.isidentifier():
        raise doc.error(at, f"must be a name of letters, digits and underscores, got {value!r}")
    return value
