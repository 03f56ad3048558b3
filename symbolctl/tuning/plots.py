"""Pictures: partitions with their examples (cf. the paper's Fig. 1 and 2). matplotlib, imported lazily."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from symbolctl.files import atomic_path
from symbolctl.formats.config import Config
from symbolctl.symbols import relations as symbols
from symbolctl.symbols.partitions import get_partition
from symbolctl.tuning.report import example_relative_pose

_PAIRS = ((0, 1), (0, 2), (1, 2))
_AXES = "xyz"


def pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | os.PathLike[str]) -> None:
    """Save a figure as PNG atomically (no partial file), with fixed metadata for reproducibility."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110, metadata={"Software": None})


def plot_tuning(config: Config, examples: list[Any], path: str | os.PathLike[str]) -> None:
    """One row per relation with examples: the examples in the partition, three axis-pair projections.

    Orientation rows show the partition's cube coordinates (for the stretched partitions, the
    radially stretched rotation vector, rad); position rows the relative position (m) inside
    the threshold cube. Lines are bin boundaries.
    """
    plt = pyplot()
    rows = []
    part = get_partition(config.orientation_partition)
    for rel in config.relations:
        mine = [e for e in examples if e.relation == (rel.reference, rel.target)]
        if not mine:
            continue
        rel_poses = [example_relative_pose(e, rel) for e in mine]
        if rel.emits_orientation:
            coords = np.concatenate([part.to_cube(q) for _, q in rel_poses])
            rows.append((rel, "orientation", coords, part.boundaries(rel.orientation_bins), mine))
        if rel.position_bins > 1 or not rel.emits_orientation:
            coords = np.concatenate([p for p, _ in rel_poses])
            rows.append((rel, "position", coords, symbols.position_boundaries(rel.threshold, rel.position_bins),
                         mine))
    if not rows:
        raise ValueError("no relation has examples to plot")
    fig, axes = plt.subplots(len(rows), 3, figsize=(13, 4.2 * len(rows)), squeeze=False)
    colors = plt.get_cmap("tab10")
    for r, (rel, family, coords, bounds, mine) in enumerate(rows):
        labels = sorted({e.label for e in mine}, key=[e.label for e in mine].index)
        for c, (i, j) in enumerate(_PAIRS):
            ax = axes[r][c]
            for b in bounds:
                ax.axvline(b, color="0.75", lw=0.8)
                ax.axhline(b, color="0.75", lw=0.8)
            if family == "orientation" and part.name != "cubochoric":
                ax.add_patch(plt.Rectangle((-np.pi, -np.pi), 2 * np.pi, 2 * np.pi, fill=False, lw=1.2))
            for k, e in enumerate(mine):
                color = colors(labels.index(e.label) % 10)
                ax.plot(coords[k, i], coords[k, j], "o", color=color, ms=7)
                ax.annotate(e.name, (coords[k, i], coords[k, j]), textcoords="offset points", xytext=(5, 4),
                            fontsize=8)
            lim = bounds[-1] * 1.05
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_aspect("equal")
            unit = "m" if family == "position" else ("cube" if part.name == "cubochoric" else "rad")
            ax.set_xlabel(f"{_AXES[i]} ({unit})")
            ax.set_ylabel(f"{_AXES[j]} ({unit})")
        n = rel.orientation_bins if family == "orientation" else rel.position_bins
        detail = part.name if family == "orientation" else f"ρ = {rel.threshold:g} m"
        what = f"{family}, {n} bins/axis, {detail}"
        axes[r][0].set_title(f"({rel.reference}, {rel.target}): {what}", loc="left", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
