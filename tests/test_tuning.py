"""The tuning report: the 9 stable poses and the door separate with margin; errors are named."""

from __future__ import annotations

from pathlib import Path

import pytest

from symbolctl.errors import ConfigError
from symbolctl.formats.config import load_config
from symbolctl.formats.examples import load_examples
from symbolctl.tuning.report import tuning_report

ROOT = Path(__file__).resolve().parents[1]


def test_machine_tending_examples_are_separated_with_margin(machine_config_path, machine_examples_path) -> None:
    config = load_config(machine_config_path)
    report = tuning_report(config, load_examples(machine_examples_path, config))
    assert report.errors == [] and report.warnings == []
    gripper = report.relations[0]
    assert [e.name for e in gripper.examples] == [f"Pose {i}" for i in range(9)]
    assert len({e.orientation_symbol for e in gripper.examples}) == 9
    assert min(e.orientation_margin_deg for e in gripper.examples) > 5.0
    assert min(e.flip_margin_deg for e in gripper.examples) > 10.0
    assert gripper.suggestions[0].suggested == 5
    door = report.relations[1]
    assert {e.name: e.atoms for e in door.examples} == {
        "door closed": ["isInRelativePosition_42(WRF,MachineDoor)"],
        "door open": ["isInRelativePosition_46(WRF,MachineDoor)"],
    }
    assert min(e.position_margin_mm for e in door.examples) == pytest.approx(200.0)


def test_too_coarse_partition_is_a_named_tuning_error(tmp_path, machine_config_path, machine_examples_path) -> None:
    text = machine_config_path.read_text().replace("position_bins: 1, orientation_bins: 5",
                                                   "position_bins: 1, orientation_bins: 2")
    path = tmp_path / "coarse.yaml"
    path.write_text(text)
    config = load_config(path)
    report = tuning_report(config, load_examples(machine_examples_path, config))
    assert any("differently labelled examples share a symbol" in e and "Pose" in e for e in report.errors)
    sweep = report.relations[0].suggestions[0]
    assert sweep.current == 2 and sweep.suggested == 5


def test_example_near_a_boundary_warns(tmp_path, machine_config_path) -> None:
    config = load_config(machine_config_path)
    path = tmp_path / "ex.yaml"
    # +90 deg about x: 1.7 deg from a 5-bin boundary.
    path.write_text("""examples:
  - name: tilted
    relation: [Gripper, Workpiece]
    scene:
      Gripper: {position: [0, 0, 0], orientation: [0, 0, 0, 1]}
      Workpiece: {position: [0, 0, 0.1], orientation: [0.7071068, 0, 0, 0.7071068]}
""")
    report = tuning_report(config, load_examples(path, config))
    assert len(report.warnings) == 1 and "from an orientation bin boundary" in report.warnings[0]


@pytest.mark.parametrize(("body", "needle"), [
    ("examples: []", "must be a non-empty list"),
    ("examples:\n  - {name: a, relation: [Gripper, MachineDoor], scene: {Gripper: {position: [0, 0, 0], "
     "orientation: [0, 0, 0, 1]}}}", "is not a relation of the config"),
    ("examples:\n  - {name: a, relation: [Gripper, Workpiece], scene: {Gripper: {position: [0, 0, 0], "
     "orientation: [0, 0, 0, 0]}, Workpiece: {position: [0, 0, 0], orientation: [0, 0, 0, 1]}}}",
     "zero quaternion"),
    ("examples:\n  - {name: a, relation: [Gripper, Workpiece], scene: {Gripper: {position: [0, 0, .nan], "
     "orientation: [0, 0, 0, 1]}, Workpiece: {position: [0, 0, 0], orientation: [0, 0, 0, 1]}}}",
     "each finite"),
    ("examples:\n  - {name: a, relation: [Gripper, Workpiece], scene: {Gripper: {position: [0, 0, 0], "
     "orientation: [0, 0, 0, 1]}}}", "the scene has no pose for 'Workpiece'"),
    ("examples:\n  - {name: a, relation: [Gripper, Workpiece], scene: {Robot: {position: [0, 0, 0], "
     "orientation: [0, 0, 0, 1]}}}", "unknown entity 'Robot'"),
])
def test_bad_examples_file(tmp_path, machine_config_path, body: str, needle: str) -> None:
    config = load_config(machine_config_path)
    path = tmp_path / "ex.yaml"
    path.write_text(body + "\n")
    with pytest.raises(ConfigError, match=needle) as info:
        load_examples(path, config)
    assert str(info.value).startswith(f"{path}:")


def test_committed_examples_are_what_the_cell_gives() -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_examples", ROOT / "demos/machine_tending/make_examples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert (ROOT / "configs/machine_tending.examples.yaml").read_text() == module.render()
