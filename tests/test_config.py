"""The relations config: the machine-tending file and every validation error, with file and line."""

from __future__ import annotations

from pathlib import Path

import pytest

from symbolctl.config import load_config
from symbolctl.errors import ConfigError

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
    from symbolctl.config import Relation

    assert not Relation("G", "W", 0.7, 1, 5).emits_position
    assert Relation("G", "W", 0.7, 1, 5).emits_orientation
    assert Relation("J", "W", 0.1, 1, 1).emits_position
    assert not Relation("J", "W", 0.1, 1, 1).emits_orientation
    assert Relation("R", "D", 1.1, 4, 1).emits_position
