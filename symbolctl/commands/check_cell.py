"""`symbolctl sim check`: a cell read and checked, and how stably each object rests in each of its stable poses."""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from symbolctl.formats.cell_yaml import load_cell


@dataclass(frozen=True)
class PoseMargin:
    """One stable pose: the face it rests on (`Support.kind`), how far inside it the centre of mass
    projects (mm), and the face's polygon (mm)."""

    name: str
    rests_on: str
    margin_mm: float
    support_polygon_mm: list[list[float]]


@dataclass(frozen=True)
class ObjectMargins:
    """One object: its centre of mass (mm, box axes; "given" or "the solid's centroid"), the least margin
    it needs (mm), its stable poses and the notes on the computed ones dropped."""

    name: str
    centre_of_mass_mm: list[float]
    centre_of_mass: str
    min_stability_mm: float
    stable_poses: list[PoseMargin]
    notes: list[str]

    @property
    def least(self) -> PoseMargin:
        """The stable pose with the least margin."""
        return min(self.stable_poses, key=lambda p: p.margin_mm)


@dataclass(frozen=True)
class CellCheck:
    """A checked cell: its path and each object's margins."""

    cell: str
    objects: list[ObjectMargins]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def check_cell(cell: str | os.PathLike[str]) -> CellCheck:
    """Read and check a cell (a given stable pose under its object's `min_stability_mm` is a `ConfigError`),
    and measure each object's stable poses."""
    loaded = load_cell(cell)
    objects = []
    for obj in loaded.objects:
        poses = []
        for pose in obj.stable_poses:
            support = obj.support(pose)
            poses.append(PoseMargin(pose.name, support.kind, round(support.margin * 1000, 2),
                                    np.round(support.polygon * 1000, 3).tolist()))
        objects.append(ObjectMargins(obj.name, (np.round(obj.centre_of_mass * 1000, 3) + 0.0).tolist(),  # no -0.0
                                     "given" if obj.com_given else "the solid's centroid",
                                     round(obj.min_stability * 1000, 3), poses, list(obj.notes)))
    return CellCheck(str(Path(cell)), objects)
