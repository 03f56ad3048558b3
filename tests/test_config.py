"""The relations config: the machine-tending file and every validation error, with file and line."""

from __future__ import annotations

from pathlib import Path

import pytest

from symbolctl.errors import ConfigError
from symbolctl.formats.config import load_config

GOOD = """\
version: 1
name: cell
entities:
  - {name: WRF, frame: world, world: true}
  - {name: Gripper, type: Gripper, frame: tcp}
  - {name: Part, type: Workpiece, frame: part}
relations:
  - {reference: Gripper, target: Part, threshold: 0.5, position_bins: 1, orientation_bins: 5}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "config.yaml"
    path.write_text(text)
    return path


def test_machine_tending_config_encodes_table_3(machine_config_path: Path) -> None:
    config = load_config(machine_config_path)
    rows = [(r.reference, r.target, r.threshold, r.position_bins, r.orientation_bins) for r in config.relations]
    assert rows == [
        ("Gripper", "Workpiece", 0.7, 1, 5),
        ("WRF", "MachineDoor", 1.1, 4, 1),
        ("MachineDoor", "Workpiece", 0.3, 1, 1),
        ("MachineJaws", "Workpiece", 0.1, 1, 1),
    ]
    assert config.world.name == "WRF" and config.world.type is None
    assert config.orientation_partition == "stretched-adjusted"
    assert len(config.hash) == 16


def test_hash_ignores_formatting_but_not_content(tmp_path: Path) -> None:
    a = load_config(write(tmp_path, GOOD))
    b = load_config(write(tmp_path, "# a comment\n" + GOOD.replace("{name: WRF, frame: world, world: true}",
                                                                 "{world: true, frame: world, name: WRF}")))
    c = load_config(write(tmp_path, GOOD.replace("threshold: 0.5", "threshold: 0.6")))
    assert a.hash == b.hash
    assert a.hash != c.hash


@pytest.mark.parametrize(
    ("old", "new", "line", "needle"),
    [
        ("orientation_bins: 5}", "orientation_bins: 5, colour: red}", 8, "unknown key 'colour'"),
        ("threshold: 0.5", "threshold: 0", 8, "threshold: must be a positive"),
        ("threshold: 0.5", "threshold: -1", 8, "must be a positive"),
        ("threshold: 0.5", "threshold: far", 8, "must be a number"),
        ("orientation_bins: 5", "orientation_bins: 0", 8, "must be at least 1"),
        ("orientation_bins: 5", "orientation_bins: 2.5", 8, "must be a whole number"),
        ("position_bins: 1, ", "", 8, "missing field 'position_bins'"),
        ("{name: Part, type: Workpiece, frame: part}", "{name: Gripper, type: Workpiece, frame: part}", 6,
         "duplicate entity name 'Gripper'"),
        ("target: Part", "target: Door", 8, "unknown entity 'Door'"),
        ("{name: WRF, frame: world, world: true}", "{name: WRF, frame: world}", 4, "missing field 'type'"),
        ("frame: part}", "frame: tcp}", 6, "frame 'tcp' is already used"),
        ("orientation_bins: 5}\n", "orientation_bins: 5}\n  - {reference: Gripper, target: Part, threshold: 1, "
         "position_bins: 1, orientation_bins: 1}\n", 9, "the pair (Gripper, Part) is already relations[0]"),
        ("name: cell\n", "name: cell\norientation_partition: hexagons\n", 3, "unknown partition 'hexagons'"),
        ("target: Part", "target: Gripper", 8, "must be different entities"),
    ],
)
def test_bad_config_names_file_line_and_key(tmp_path: Path, old: str, new: str, line: int, needle: str) -> None:
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}:"), message
    assert needle in message
    assert "\n" not in message


def test_malformed_yaml_names_the_line(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD.replace("relations:", "relations: [", 1))
    with pytest.raises(ConfigError, match=r"config.yaml:\d+: invalid YAML"):
        load_config(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "nope.yaml")


def test_two_world_frames(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD.replace("{name: Gripper, type: Gripper, frame: tcp}",
                                        "{name: Gripper, frame: tcp, world: true}"))
    with pytest.raises(ConfigError, match="exactly one entity must have 'world: true' \\(found 2\\)"):
        load_config(path)


def test_trivial_symbols_are_left_out() -> None:
    """A one-bin family is implied by the other: the state lists only what carries information (Fig. 8)."""
    from symbolctl.formats.config import Relation

    assert not Relation("G", "W", 0.7, 1, 5).emits_position
    assert Relation("G", "W", 0.7, 1, 5).emits_orientation
    assert Relation("J", "W", 0.1, 1, 1).emits_position
    assert not Relation("J", "W", 0.1, 1, 1).emits_orientation
    assert Relation("R", "D", 1.1, 4, 1).emits_position


# --- relations by type, optional entities, the learning switch ------------------------------------

BY_TYPE = """\
version: 1
name: kit
entities:
  - {name: world, frame: world, world: true}
  - {name: tcp, type: Gripper, frame: tcp}
  - {name: s1, type: Slot, frame: s1}
  - {name: s2, type: Slot, frame: s2}
  - {name: p1, type: Part, frame: p1}
  - {name: p2, type: Part, frame: p2}
relations:
  - {reference: {type: Slot}, target: {type: Part}, threshold: 0.03, position_bins: 1, orientation_bins: 1}
  - {reference: tcp, target: {type: Part}, threshold: 0.7, position_bins: 1, orientation_bins: 3}
  - {reference: {type: Slot}, target: {type: Slot}, threshold: 0.2, position_bins: 1, orientation_bins: 1}
"""

BY_NAME = BY_TYPE.split("relations:")[0] + """relations:
  - {reference: s1, target: p1, threshold: 0.03, position_bins: 1, orientation_bins: 1}
  - {reference: s1, target: p2, threshold: 0.03, position_bins: 1, orientation_bins: 1}
  - {reference: s2, target: p1, threshold: 0.03, position_bins: 1, orientation_bins: 1}
  - {reference: s2, target: p2, threshold: 0.03, position_bins: 1, orientation_bins: 1}
  - {reference: tcp, target: p1, threshold: 0.7, position_bins: 1, orientation_bins: 3}
  - {reference: tcp, target: p2, threshold: 0.7, position_bins: 1, orientation_bins: 3}
  - {reference: s1, target: s2, threshold: 0.2, position_bins: 1, orientation_bins: 1}
  - {reference: s2, target: s1, threshold: 0.2, position_bins: 1, orientation_bins: 1}
"""


def test_relations_by_type_expand_over_ordered_pairs_in_config_order(tmp_path: Path) -> None:
    config = load_config(write(tmp_path, BY_TYPE))
    assert [(r.reference, r.target) for r in config.relations] == [
        ("s1", "p1"), ("s1", "p2"), ("s2", "p1"), ("s2", "p2"), ("tcp", "p1"), ("tcp", "p2"),
        ("s1", "s2"), ("s2", "s1")]  # distinct entities only: no (s1, s1)
    assert config.relations[0].declared == "relations[0] ({type: Slot}, {type: Part})"
    assert config.relations[4].declared == "relations[1] (tcp, {type: Part})"
    # The hash covers the expansion: the same relations listed by name hash the same.
    by_name = load_config(write(tmp_path, BY_NAME))
    assert by_name.relations == config.relations and by_name.relations[0].declared is None
    assert by_name.hash == config.hash


def test_evaluate_partition_shows_the_expansion(tmp_path: Path, cli) -> None:
    code, out, _ = cli(["evaluate-partition", write(tmp_path, BY_TYPE)])
    assert code == 0
    assert "(s2, p1) [from relations[0] ({type: Slot}, {type: Part})]: threshold 0.03 m" in out
    assert "(s2, s1) [from relations[2] ({type: Slot}, {type: Slot})]" in out


def test_machine_tending_hash_is_unchanged(machine_config_path: Path) -> None:
    """Plain entity names, no optional entity and no learning section hash exactly as before type relations."""
    assert load_config(machine_config_path).hash == "59d5f4ed2892a23e"


def test_optional_and_learning_switch(tmp_path: Path) -> None:
    plain = load_config(write(tmp_path, BY_TYPE))
    assert not any(e.optional for e in plain.entities) and plain.places_must_be_free
    optional = load_config(write(tmp_path, BY_TYPE.replace("frame: p2}", "frame: p2, optional: true}")))
    assert optional.entity("p2").optional
    assert optional.hash != plain.hash  # a log without p2 grounds only with the flag
    switched = load_config(write(tmp_path, BY_TYPE + "learning: {places_must_be_free: false}\n"))
    assert not switched.places_must_be_free
    assert switched.hash == plain.hash  # it changes what is learnt, not a symbol


@pytest.mark.parametrize(
    ("old", "new", "line", "needle"),
    [
        ("target: {type: Part}, threshold: 0.03", "target: {type: Widget}, threshold: 0.03", 11,
         "no entity has type 'Widget'; types are: Gripper, Part, Slot"),
        ("reference: tcp,", "reference: {type: Gripper},", 12, None),
        ("reference: tcp,", "reference: {kind: Gripper},", 12,
         "unknown entity {'kind': 'Gripper'}; entities are: p1, p2, s1, s2, tcp, world, or {type: T} for every "
         "entity of type T"),
        ("reference: tcp,", "reference: {type: Slot},", 12, "the pair (s1, p1) is already relations[0]"),
        ("- {reference: {type: Slot}, target: {type: Slot}", "- {reference: s1, target: {type: Slot}", 13, None),
        ("- {reference: {type: Slot}, target: {type: Slot}", "- {reference: tcp, target: {type: Gripper}", 13,
         "expands to no pair of distinct entities"),
        ("- {reference: {type: Slot}, target: {type: Slot}", "- {reference: s1, target: {type: Part}", 13,
         "the pair (s1, p1) is already relations[0]"),
        ("frame: p2}", "frame: p2, optional: yes-please}", 9, "optional: must be true or false"),
        ("frame: world, world: true}", "frame: world, world: true, optional: true}", 4,
         "the world frame cannot be optional"),
        ("name: kit\n", "name: kit\nlearning: {places_must_be_free: 0}\n", 3, "must be true or false"),
        ("name: kit\n", "name: kit\nlearning: {free: true}\n", 3, "unknown key 'free'"),
    ],
)
def test_bad_type_relation_names_file_line_and_key(tmp_path: Path, old: str, new: str, line: int,
                                                   needle: str | None) -> None:
    assert old in BY_TYPE
    path = write(tmp_path, BY_TYPE.replace(old, new, 1))
    if needle is None:  # valid: a type on one end only, or a one-entity type
        assert load_config(path).relations
        return
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}:"), message
    assert needle in message
