"""The machine-tending demonstrations: which skills there are, which the paper's Tests 3 and 4 leave out.

Each skill is one demonstration script, `scripts/<skill>.yaml` (recorded with `symbolctl sim record`):
the arm starts at the scan pose, `start <skill>`, moves through the taught waypoints (a `waypoint`
event at each, `grasp` / `release` at the gripper actions), returns to the scan pose, `stop`.
Skills: the reorientations of `REORIENTATIONS` (a graph like the paper's Fig. 7: not fully
connected, some poses need an intermediate one, every pose reaches Pose 0), `open_door`,
`close_door`, `load`. Each script carries its camera-noise seed, `skill_seed(0, skill)`, so a skill
recorded alone is byte-identical to the same skill recorded with the whole set.
"""

from __future__ import annotations

import zlib
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parent / "scripts"

# (from, to) stable-pose indices. Single-step reorientations turn the block by at most 135°
# (the gripper cannot come from below the stand); 1 → 0, 5 → 0 and 8 → 0 need an intermediate pose.
REORIENTATIONS: tuple[tuple[int, int], ...] = (
    (0, 6), (6, 0), (6, 2), (2, 6), (2, 0), (8, 2), (1, 8), (6, 1), (1, 3),
    (3, 0), (0, 4), (4, 0), (4, 2), (0, 7), (7, 0), (7, 5), (5, 7),
)
TEST3_MISSING = ("reorient_p1_p3", "reorient_p8_p2")  # without them Pose 1 and Pose 8 cannot reach Pose 0
TEST3_BRIDGE = "reorient_p8_p2"                      # adding it back bridges the two parts
TEST4_SHORTCUT = "reorient_p4_p0"                    # without it Pose 4 goes 4 → 2 → 0


def reorientation_name(a: int, b: int) -> str:
    return f"reorient_p{a}_p{b}"


SKILLS: tuple[str, ...] = tuple(reorientation_name(a, b) for a, b in REORIENTATIONS) + (
    "open_door", "close_door", "load")


def script(skill: str) -> Path:
    """The demonstration script of `skill`."""
    return SCRIPTS / f"{skill}.yaml"


def skill_seed(seed: int, skill: str) -> int:
    """The camera-noise seed of a skill's demonstration, from a base seed and the skill's name (the
    scripts carry `skill_seed(0, skill)`)."""
    return (seed * 1_000_003 + zlib.crc32(skill.encode())) % 2**32
