"""Relation symbols: partitions of relative position and orientation, and their kernels.

The documented API (`orientation_symbol`, `position_symbol`, `relation_symbols`, ...) lives in
`symbols.relations` and is reachable here too; it is imported on first use, so that the config can
import `symbols.partitions` without the relation code (which itself reads the config's types).
"""

from __future__ import annotations

from typing import Any

_API = ("RelationSymbols", "orientation_symbol", "position_symbol", "relation_atoms", "relation_symbols",
        "relative_pose")


def __getattr__(name: str) -> Any:
    if name in _API:
        from symbolctl.symbols import relations

        return getattr(relations, name)
    raise AttributeError(name)
