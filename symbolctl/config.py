"""The relations config: entities, the world frame, and the relations that make symbols."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from symbolctl.errors import ConfigError
from symbolctl.files import YamlDoc, load_yaml
from symbolctl.symbols.partitions import PARTITIONS

CONFIG_VERSION = 1
DEFAULT_PARTITION = "stretched-adjusted"
# Bins per axis are capped so that no config makes big work: the tuning report sweeps every bin
# count up to the configured one, ~0.4 s of CPU per orientation count on the shipped examples (position
# counts are cheap), and 10^6 bins per axis took minutes, 10^9 ran out of memory. 100 position bins are
# 10^6 position symbols per relation; 32 orientation bins are 32,768 orientation symbols (cells of
# about 11 degrees), finer than any demonstration resolves.
MAX_BINS = {"position_bins": 100, "orientation_bins": 32}


@dataclass(frozen=True)
class Entity:
    """Something whose pose is tracked. `type` names the `isA<Type>` predicate (None for the world)."""

    name: str
    frame: str
    type: str | None
    is_world: bool = False


@dataclass(frozen=True)
class Relation:
    """An ordered pair (reference, target) and the partition that turns its relative pose into symbols."""

    reference: str
    target: str
    threshold: float
    position_bins: int
    orientation_bins: int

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
                {"name": e.name, "frame": e.frame, "type": e.type, "world": e.is_world}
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


_TOP_KEYS = {"version", "name", "orientation_partition", "entities", "relations"}
_ENTITY_KEYS = {"name", "frame", "type", "world"}
_RELATION_KEYS = {"reference", "target", "threshold", "position_bins", "orientation_bins"}


def load_config(path: str | os.PathLike[str]) -> Config:
    """Read and validate a relations config; every problem is a `ConfigError` with file and line."""
    doc = load_yaml(path)
    return parse_config(doc)


def parse_config(doc: YamlDoc) -> Config:
    data = doc.data
    if not isinstance(data, dict):
        raise doc.error((), "the config must be a mapping with 'entities' and 'relations'")
    _check_keys(doc, (), data, _TOP_KEYS, required={"entities", "relations"})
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
    relations = _parse_relations(doc, data["relations"], {e.name for e in entities})
    return Config(name=name, path=doc.path, orientation_partition=partition,
                  entities=tuple(entities), relations=tuple(relations))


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
        _check_keys(doc, at, item, _ENTITY_KEYS, required={"name", "frame"})
        name = _identifier(doc, at + ("name",), item["name"])
        if name in names:
            raise doc.error(at + ("name",), f"duplicate entity name {name!r} (first at entities[{names[name]}])")
        names[name] = i
        frame = item["frame"]
        if not isinstance(frame, str) or not frame:
            raise doc.error(at + ("frame",), "must be a non-empty frame id")
        if frame in frames:
            raise doc.error(at + ("frame",), f"frame {frame!r} is already used by entities[{frames[frame]}]")
        frames[frame] = i
        is_world = item.get("world", False)
        if not isinstance(is_world, bool):
            raise doc.error(at + ("world",), "must be true or false")
        type_ = item.get("type")
        if is_world:
            if type_ is not None:
                raise doc.error(at + ("type",), "the world frame is a PDDL constant and has no type")
        else:
            if type_ is None:
                raise doc.error(at, "missing field 'type' (names the isA<Type> predicate)")
            type_ = _identifier(doc, at + ("type",), type_)
        entities.append(Entity(name=name, frame=frame, type=type_, is_world=is_world))
    worlds = [i for i, e in enumerate(entities) if e.is_world]
    if len(worlds) != 1:
        at = ("entities", worlds[1]) if worlds else ("entities",)
        raise doc.error(at, f"exactly one entity must have 'world: true' (found {len(worlds)})")
    return entities


def _parse_relations(doc: YamlDoc, items: Any, entity_names: set[str]) -> list[Relation]:
    if not isinstance(items, list) or not items:
        raise doc.error(("relations",), "must be a non-empty list of relations")
    relations: list[Relation] = []
    pairs: dict[tuple[str, str], int] = {}
    for i, item in enumerate(items):
        at = ("relations", i)
        if not isinstance(item, dict):
            raise doc.error(at, "each relation must be a mapping")
        _check_keys(doc, at, item, _RELATION_KEYS, required=_RELATION_KEYS)
        ends = []
        for key in ("reference", "target"):
            value = item[key]
            if not isinstance(value, str) or value not in entity_names:
                raise doc.error(at + (key,), f"unknown entity {value!r}; entities are: "
                                f"{', '.join(sorted(entity_names))}")
            ends.append(value)
        reference, target = ends
        if reference == target:
            raise doc.error(at + ("target",), "reference and target must be different entities")
        if (reference, target) in pairs:
            raise doc.error(at, f"the pair ({reference}, {target}) is already relations[{pairs[(reference, target)]}]")
        pairs[(reference, target)] = i
        threshold = item["threshold"]
        if isinstance(threshold, bool) or not isinstance(threshold, (int, float)):
            raise doc.error(at + ("threshold",), f"must be a number in metres, got {threshold!r}")
        if not threshold > 0 or threshold == float("inf"):
            raise doc.error(at + ("threshold",), f"must be a positive, finite distance in metres, got {threshold!r}")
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
        relations.append(Relation(reference=reference, target=target, threshold=float(threshold),
                                  position_bins=bins[0], orientation_bins=bins[1]))
    return relations


def _check_keys(doc: YamlDoc, at: tuple[Any, ...], item: dict[str, Any], allowed: set[str],
                required: set[str]) -> None:
    for key in item:
        if key not in allowed:
            raise doc.error(at + (key,), f"unknown key {key!r}; allowed: {', '.join(sorted(allowed))}")
    for key in sorted(required):
        if key not in item:
            raise doc.error(at, f"missing field {key!r}")


def _identifier(doc: YamlDoc, at: tuple[Any, ...], value: Any) -> str:
    if not isinstance(value, str) or not value.isidentifier():
        raise doc.error(at, f"must be a name of letters, digits and underscores, got {value!r}")
    return value
