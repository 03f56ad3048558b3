"""The one set of rules for the values of the files people write: cells, scripts, scenes, configs, goals,
and for what symbolctl reads back (skill libraries, plans), URDFs and JSON messages.

Every number is finite and within a physical range (docs/formats.md, "Limits"), so that no value can make
the geometry overflow (a box of 1e300 m), hide a collision (a fixture of 1e160 m, whose distances
square to infinity) or make the simulator run for ever (`wait: 1e9`):

| what                      | range                                    |
|---------------------------|------------------------------------------|
| a length, a position      | within ±1 km (`MAX_LENGTH_M`)            |
| a box's side, a radius    | 0.1 mm to 1 km (`MIN_SIZE_M`)            |
| an angle (degrees)        | within ±360° (`MAX_ANGLE_DEG`)           |
| a duration                | 0 to 1 h (`MAX_DURATION_S`), also a script's total |
| a script                  | at most 10^5 steps (`MAX_SCRIPT_STEPS`)  |
| a YAML file, a URDF       | 10 MB (`inputs.MAX_FILE_BYTES`); YAML: 300,000 values (`inputs.MAX_NODES`) |

`Values` checks the values of one YAML document, each error naming its file, line and key
(`YamlDoc.error`); `problem_with` is the same rule for a value without a document (a URDF
attribute, a JSON message's field). Every reader of a YAML format shares its three rules:

- a number is finite and in the range of its unit (above);
- a quaternion x y z w is four such numbers of norm 1 within `QUATERNION_TOLERANCE` (`Values.quaternion`);
- a mapping has only the keys its format allows (`check_keys`: "unknown key 'x'; allowed: a, b, c").
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from symbolctl.geometry.pose import Pose
from symbolctl.inputs import KeyPath, YamlDoc

MAX_LENGTH_M = 1000.0
MIN_SIZE_M = 1e-4
MAX_ANGLE_DEG = 360.0
MAX_DURATION_S = 3600.0
MAX_SCRIPT_STEPS = 100_000
# How far from 1 a written quaternion's norm may be. The files symbolctl writes round to 6 decimals (their
# norms are within 1e-6 of 1) and a hand-written one to 3 or 4; a norm off by more is a typo, not a rotation.
QUATERNION_TOLERANCE = 1e-3
# The unit of a number: its name in messages, and its range (lo, hi).
UNITS: dict[str, tuple[str, float, float]] = {
    "m": ("m", -MAX_LENGTH_M, MAX_LENGTH_M),
    "size": ("m", MIN_SIZE_M, MAX_LENGTH_M),
    "mm": ("mm", 0.0, MAX_LENGTH_M * 1000),
    "deg": ("degrees", -MAX_ANGLE_DEG, MAX_ANGLE_DEG),
    "rad": ("rad", -math.radians(MAX_ANGLE_DEG), math.radians(MAX_ANGLE_DEG)),
    "s": ("s", 0.0, MAX_DURATION_S),
    "fraction": ("", 0.0, 1.0),
    "quaternion": ("", -MAX_LENGTH_M, MAX_LENGTH_M),  # its norm is then checked (QUATERNION_TOLERANCE)
}


def is_number(value: Any) -> bool:
    """A YAML or JSON number: an int or a float, never a boolean (`true` is not 1)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def range_text(unit: str) -> str:
    name, lo, hi = UNITS[unit]
    suffix = f" {name}" if name else ""
    if lo == -hi:
        return f"within ±{hi:g}{suffix}"
    return f"from {lo:g} to {hi:g}{suffix}"


def problem_with(value: Any, unit: str) -> str | None:
    """What is wrong with `value` as a number in `unit` (a key of `UNITS`), or None when it is fine."""
    if not is_number(value):
        return f"expected a number, got {value!r}"
    _, lo, hi = UNITS[unit]
    try:
        x = float(value)
    except OverflowError:  # an integer of 400 digits
        x = math.inf
    if not math.isfinite(x):
        return f"expected a finite number, got {value!r}"
    if not lo <= x <= hi:
        return f"expected a number {range_text(unit)}, got {value!r}"
    return None


def check_keys(doc: YamlDoc, at: KeyPath, value: Mapping[Any, Any], allowed: Iterable[str],
               required: Iterable[str] = ()) -> None:
    """The one rule for a mapping's keys: the first key (in file order) not `allowed`, then the first `required`
    one missing, is a `ConfigError` naming the file and line."""
    allowed = set(allowed)
    for key in value:
        if key not in allowed:
            raise doc.error(at + (key,), f"unknown key {key!r}; allowed: {', '.join(sorted(allowed))}")
    for key in sorted(required):
        if key not in value:
            raise doc.error(at, f"missing field {key!r}")


class Values:
    """Checks the values of one YAML document; every error is a `ConfigError` naming its line."""

    def __init__(self, doc: YamlDoc) -> None:
        self.doc = doc

    def mapping(self, at: KeyPath, value: Any, allowed: Iterable[str], required: Iterable[str] = ()
                ) -> dict[str, Any]:
        """A mapping with only `allowed` keys and every `required` key (`check_keys`)."""
        allowed = set(allowed)
        if not isinstance(value, dict):
            raise self.doc.error(at, f"expected a mapping with {', '.join(sorted(allowed))}")
        check_keys(self.doc, at, value, allowed, required)
        return value

    def vector(self, at: KeyPath, value: Any, n: int, unit: str = "m", what: str | None = None,
               positive: bool = False) -> np.ndarray:
        """`n` finite numbers, each in the range of `unit` (and with `positive`, above 0)."""
        if not isinstance(value, list) or len(value) != n or not all(is_number(v) for v in value):
            raise self.doc.error(at, f"expected {what or f'a list of {n} numbers'}, got {_short(value)}")
        if any(problem_with(v, unit) is not None or (positive and not v > 0) for v in value):
            above = " and above 0" if positive else ""
            raise self.doc.error(at, f"expected {what or f'{n} numbers'}, each finite{above} and {range_text(unit)}; "
                                 f"got {_short(value)}")
        return np.asarray(value, dtype=np.float64)

    def number(self, at: KeyPath, value: Any, unit: str = "m", positive: bool = False) -> float:
        """A finite number in the range of `unit` (and with `positive`, above 0)."""
        problem = problem_with(value, unit)
        if problem is None and positive and not value > 0:
            problem = f"expected a number above 0, got {value!r}"
        if problem is not None:
            raise self.doc.error(at, problem)
        return float(value)

    def quaternion(self, at: KeyPath, value: Any, normalise: bool = True) -> np.ndarray:
        """Four numbers x y z w of norm 1 within `QUATERNION_TOLERANCE`: normalised, or with `normalise=False`
        as written (a skill library's waypoints, a script's moves: their values are kept bit for bit)."""
        q = self.vector(at, value, 4, "quaternion", "a quaternion [x, y, z, w]")
        norm = float(np.linalg.norm(q))  # no overflow: each number is within ±1 km's range
        if norm < 1e-9:
            raise self.doc.error(at, "zero quaternion: not a rotation")
        if abs(norm - 1) > QUATERNION_TOLERANCE:
            raise self.doc.error(at, f"quaternion (x y z w) has norm {norm:.4f}, expected 1 "
                                 f"(within {QUATERNION_TOLERANCE:g})")
        return q / norm if normalise else q

    def position(self, at: KeyPath, value: Any) -> np.ndarray:
        """A point or offset [x, y, z], each a length (within ±1 km)."""
        return self.vector(at, value, 3, "m", "[x, y, z] in metres")

    def pose(self, at: KeyPath, data: Mapping[str, Any], required: bool = False) -> Pose:
        """The `position` and `orientation` of a mapping (a scene's entity, a cell's fixture): with
        `required` both must be given, else they default to 0 and the identity."""
        if required:
            self.mapping(at, data, ("position", "orientation"), ("position", "orientation"))
        p = self.position(at + ("position",), data["position"]) if "position" in data else np.zeros(3)
        q = self.quaternion(at + ("orientation",), data["orientation"]) if "orientation" in data else \
            np.array([0.0, 0.0, 0.0, 1.0])
        return Pose(p, q)

    def unit(self, at: KeyPath, value: Any) -> np.ndarray:
        """A direction: three numbers, not all zero, normalised."""
        v = self.vector(at, value, 3)
        norm = np.linalg.norm(v)
        if norm < 1e-9:
            raise self.doc.error(at, "expected a non-zero direction")
        return v / norm

    def name(self, at: KeyPath, value: Any) -> str:
        if not isinstance(value, str) or not value.strip() or value != value.strip():
            raise self.doc.error(at, f"expected a name, got {_short(value)}")
        return value


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
