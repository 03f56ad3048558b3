"""The names of the symbols' predicates: spelt here, and parsed here, for every module.

`isInRelativePosition_<k>(ref, target)` and `isInRelativeOrientation_<k>(ref, target)` with k the
flat bin index (DESIGN.md), and `isA<Type>(entity)` for entity types (the paper's Fig. 8).
"""

from __future__ import annotations

import re

POSITION_FAMILY = "isInRelativePosition"
ORIENTATION_FAMILY = "isInRelativeOrientation"
FAMILIES = {"position": POSITION_FAMILY, "orientation": ORIENTATION_FAMILY}

_SYMBOL = re.compile(rf"({POSITION_FAMILY}|{ORIENTATION_FAMILY})_(\d+)\Z")


def position_predicate(k: int) -> str:
    return f"{POSITION_FAMILY}_{k}"


def orientation_predicate(k: int) -> str:
    return f"{ORIENTATION_FAMILY}_{k}"


TYPE_PREFIX = "isA"


def type_predicate(type_name: str) -> str:
    return f"{TYPE_PREFIX}{type_name}"


def is_type_predicate(predicate: str) -> bool:
    return predicate.startswith(TYPE_PREFIX) and len(predicate) > len(TYPE_PREFIX)


def symbol_family(predicate: str) -> tuple[str, int] | None:
    """`("isInRelativeOrientation", 16)` for `isInRelativeOrientation_16`; None for any other predicate."""
    m = _SYMBOL.match(predicate)
    return (m.group(1), int(m.group(2))) if m else None
