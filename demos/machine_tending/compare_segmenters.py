"""Every machine-tending demonstration learnt twice: cut by its events, and without them by the TCP's motion.

Each recording is grounded and learnt as recorded (`--segmenter events`), then copied without its
`/demo/events` topic, as a real recording rarely has one, grounded and learnt at the default
settings (the `kinematic` segmenter, chosen because the trace has no start/stop events). The
two must give the same action model (parameters, preconditions, effects, object and place
target) and the same waypoints (kinds, references, gripper commands), each within 5 mm and 2°
of the event-based one (the object's final pose too). Exit 0 when every skill does.

    python demos/machine_tending/compare_segmenters.py [DEMO_DIR] [--skills S ...]

DEMO_DIR (default out/machine_tending/demos, as `make demo` leaves it) is where the recordings
are; the missing ones are recorded there first (from scripts/, as `symbolctl sim record` does).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

import skill_lists  # noqa: E402

from symbolctl.commands.record import record  # noqa: E402
from symbolctl.formats.config import Config, load_config  # noqa: E402
from symbolctl.formats.skills import Skill, Waypoint  # noqa: E402
from symbolctl.geometry import so3  # noqa: E402
from symbolctl.grounding.ground import ground_log  # noqa: E402
from symbolctl.learning.learn import learn_skill, tool_entity  # noqa: E402
from symbolctl.learning.segment import segment  # noqa: E402
from symbolctl.sim.model import default_cell_path  # noqa: E402

CONFIG = ROOT / "configs/machine_tending.yaml"
EVENTS_TOPIC = "/demo/events"
TOLERANCE_MM = 5.0
TOLERANCE_DEG = 2.0


def without_topic(source: Path, destination: Path, topic: str = EVENTS_TOPIC) -> Path:
    """Copy the MCAP `source` to `destination` without `topic` (its channel and messages)."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with open(source, "rb") as f, open(destination, "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None, source
        w = Writer(out)
        w.start(profile=reader.get_header().profile, library="compare_segmenters")
        schemas = {i: w.register_schema(s.name, s.encoding, s.data) for i, s in sorted(summary.schemas.items())}
        channels = {i: w.register_channel(c.topic, c.message_encoding, schemas.get(c.schema_id, 0), c.metadata)
                    for i, c in sorted(summary.channels.items()) if c.topic != topic}
        for _, channel, message in reader.iter_messages(log_time_order=False):
            if channel.id in channels:
                w.add_message(channels[channel.id], message.log_time, message.data, message.publish_time,
                              message.sequence)
        for meta in reader.iter_metadata():
            w.add_metadata(meta.name, meta.metadata)
        w.finish()
    return destination


def learn_both(recording: Path, config: Config, workdir: Path) -> tuple[Skill, list[Skill]]:
    """The skill learnt from `recording` by its events, and the skills learnt from it without them."""
    by_events = [learn_skill(s, config) for s in segment(ground_log([recording], config))]
    assert len(by_events) == 1, recording
    bare = without_topic(recording, workdir / recording.name)
    kinematic = [learn_skill(s, config) for s in segment(ground_log([bare], config), tool=tool_entity(config))]
    return by_events[0], kinematic


def model(skill: Skill) -> tuple:
    a = skill.action
    return a.parameters, a.precondition, a.add, a.delete, skill.object, skill.place_target


def _stored(skill: Skill) -> list[Waypoint]:
    return [*skill.waypoints, *([skill.object_final] if skill.object_final else [])]


def waypoint_differences(reference: Skill, other: Skill) -> tuple[float, float] | None:
    """The largest position (mm) and angle (deg) differences between the stored poses of two skills, or
    None when their waypoints differ in number, kind, reference or gripper command."""
    a, b = _stored(reference), _stored(other)
    if [(w.kind, w.reference, w.gripper) for w in a] != [(w.kind, w.reference, w.gripper) for w in b]:
        return None
    mm = np.linalg.norm(np.subtract([w.position for w in a], [w.position for w in b]), axis=1) * 1000
    turn = so3.multiply(so3.conjugate(np.array([w.orientation for w in a])), np.array([w.orientation for w in b]))
    return float(mm.max()), float(np.rad2deg(so3.angle(turn)).max())


def compare(skills: Sequence[str], demo_dir: Path) -> list[dict]:
    """One row per skill: is the model the same, how far apart are the waypoints."""
    missing = [s for s in skills if not (demo_dir / f"{s}.mcap").exists()]
    if missing:
        demo_dir.mkdir(parents=True, exist_ok=True)
        for skill in missing:
            record([skill_lists.script(skill)], demo_dir / f"{skill}.mcap", default_cell_path())
    config = load_config(CONFIG)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for skill in skills:
            by_events, kinematic = learn_both(demo_dir / f"{skill}.mcap", config, Path(tmp))
            same = len(kinematic) == 1 and model(kinematic[0]) == model(by_events)
            apart = waypoint_differences(by_events, kinematic[0]) if same else None
            rows.append({"skill": skill, "segments": len(kinematic), "same_model": same,
                         "waypoints": len(by_events.waypoints), "mm": apart and apart[0], "deg": apart and apart[1]})
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("demo_dir", nargs="?", type=Path, default=ROOT / "out/machine_tending/demos")
    parser.add_argument("--skills", nargs="+", default=list(skill_lists.SKILLS))
    args = parser.parse_args(argv)
    rows = compare(args.skills, args.demo_dir)
    print(f"{'skill':16} {'segments':>8} {'same model':>10} {'waypoints':>9} {'max mm':>7} {'max deg':>7}")
    for r in rows:
        mm, deg = ("-", "-") if r["mm"] is None else (f"{r['mm']:.2f}", f"{r['deg']:.2f}")
        print(f"{r['skill']:16} {r['segments']:>8} {str(r['same_model']):>10} {r['waypoints']:>9} {mm:>7} {deg:>7}")
    ok = [r for r in rows if r["mm"] is not None and r["mm"] <= TOLERANCE_MM and r["deg"] <= TOLERANCE_DEG]
    measured = [r for r in rows if r["mm"] is not None]
    worst = (f"; waypoints at most {max(r['mm'] for r in measured):.2f} mm / {max(r['deg'] for r in measured):.2f} "
             "deg from the event-based ones" if measured else "")
    print(f"{len(ok)}/{len(rows)} skills learnt without events as with them (within {TOLERANCE_MM:g} mm / "
          f"{TOLERANCE_DEG:g} deg){worst}")
    return 0 if len(ok) == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
