"""The tuning report: is each relation's partition fine enough for the labelled examples, with margin?

For every relation of a config it lists the symbols and bin boundaries; with labelled example
scenes it grounds each example, names the differently labelled examples that share a symbol (a
tuning error), measures each example's margin to the nearest bin boundary (mm, degrees) and to the
180° flip, and sweeps the bin count to suggest the one that separates the labels with the largest
margin.

The examples are read from an examples file (`symbolctl.formats.examples`).
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from symbolctl.errors import ConfigError
from symbolctl.formats.config import Config, Relation
from symbolctl.formats.examples import Example
from symbolctl.geometry import so3
from symbolctl.symbols import relations as symbols
from symbolctl.symbols.partitions import get_partition

MAX_SWEEP_BINS = 12


@dataclass
class ExampleResult:
    name: str
    label: str
    position_symbol: int
    orientation_symbol: int
    atoms: list[str]
    position_margin_mm: float | None
    orientation_margin_deg: float | None
    flip_margin_deg: float | None
    warnings: list[str] = field(default_factory=list)


@dataclass
class SweepRow:
    bins: int
    separated: bool
    margin: float | None


@dataclass
class Suggestion:
    family: str
    unit: str
    current: int
    suggested: int | None
    rows: list[SweepRow]


@dataclass
class RelationReport:
    reference: str
    target: str
    threshold_m: float
    position_bins: int
    orientation_bins: int
    position_symbols: int
    orientation_symbols: int
    position_boundaries_m: list[float]
    orientation_boundaries: list[float]
    orientation_boundaries_deg: list[float]
    examples: list[ExampleResult]
    collisions: list[str]
    splits: list[str]
    suggestions: list[Suggestion]
    declared: str | None = None  # the relation by type this pair was expanded from


@dataclass
class TuningReport:
    config: str
    partition: str
    tolerance_mm: float
    tolerance_deg: float
    relations: list[RelationReport]

    @property
    def errors(self) -> list[str]:
        return [c for r in self.relations for c in r.collisions + r.splits]

    @property
    def warnings(self) -> list[str]:
        return [w for r in self.relations for e in r.examples for w in e.warnings]

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["errors"] = self.errors
        out["warnings"] = self.warnings
        return out


def axis_angles_deg(partition: str, boundaries: np.ndarray) -> np.ndarray:
    """For each cube coordinate b, the signed angle of the rotation about x whose coordinate is b.

    Cube coordinates are not angles (and not the same for every partition): this gives each
    boundary a meaning a person can check with a protractor.
    """
    part = get_partition(partition)
    b = np.asarray(boundaries, dtype=np.float64)
    lo = np.full(b.shape, -np.pi)
    hi = np.full(b.shape, np.pi)
    for _ in range(60):
        mid = (lo + hi) / 2
        c = part.to_cube(so3.from_axis_angle(np.array([1.0, 0.0, 0.0]), mid).reshape(-1, 4))[:, 0]
        below = c < b
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return np.rad2deg((lo + hi) / 2)


def example_relative_pose(example: Example, relation: Relation) -> tuple[np.ndarray, np.ndarray]:
    """The target's pose in the reference frame in one example scene: ((1, 3), (1, 4))."""
    p_ref, q_ref = example.scene[relation.reference]
    p_t, q_t = example.scene[relation.target]
    p, q = symbols.relative_pose(p_ref[None], q_ref[None], p_t[None], q_t[None])
    return p.reshape(1, 3), q.reshape(1, 4)


def _atoms(relation: Relation, pos: int, ori: int) -> list[str]:
    return [f"{name}({a},{b})" for name, a, b in symbols.relation_atoms(relation, pos, ori)]


def _ground(relation: Relation, p: np.ndarray, q: np.ndarray, partition: str) -> tuple[int, int]:
    pos = int(symbols.position_symbol(p, relation.threshold, relation.position_bins)[0])
    ori = int(symbols.orientation_symbol(q, relation.orientation_bins, partition)[0]) if pos >= 0 else -1
    return pos, ori


def _separation(labels: list[str], keys: list[tuple]) -> tuple[list[str], list[str]]:
    by_key: dict[tuple, list[str]] = defaultdict(list)
    by_label: dict[str, set[tuple]] = defaultdict(set)
    for label, key in zip(labels, keys):
        if label not in by_key[key]:
            by_key[key].append(label)
        by_label[label].add(key)
    collisions = [labs for labs in by_key.values() if len(labs) > 1]
    splits = [label for label, ks in by_label.items() if len(ks) > 1]
    return [", ".join(c) for c in collisions], splits


def evaluate_relation(relation: Relation, examples: list[Example], partition: str, tolerance_mm: float,
                      tolerance_deg: float) -> RelationReport:
    part = get_partition(partition)
    ori_bounds = part.boundaries(relation.orientation_bins)
    results = []
    rel_poses = [example_relative_pose(e, relation) for e in examples]
    keys = []
    for example, (p, q) in zip(examples, rel_poses):
        pos, ori = _ground(relation, p, q, partition)
        pos_margin = float(symbols.position_margin(p, relation.threshold, relation.position_bins)[0]) * 1000
        ori_margin = flip = None
        warnings = []
        if pos >= 0 and relation.emits_orientation:
            ori_margin = float(symbols.orientation_margin_deg(q, relation.orientation_bins, partition)[0])
            flip = float(np.rad2deg(np.pi - so3.angle(q)[0]))
        where = f"{example.name} in ({relation.reference}, {relation.target})"
        if pos_margin < tolerance_mm and (relation.emits_position or pos < 0):
            warnings.append(f"{where}: {pos_margin:.1f} mm from a position bin boundary (< {tolerance_mm:g} mm)")
        if ori_margin is not None and ori_margin < tolerance_deg:
            warnings.append(f"{where}: {ori_margin:.2f} deg from an orientation bin boundary (< {tolerance_deg:g} deg)")
        if flip is not None and flip < tolerance_deg:
            warnings.append(f"{where}: {flip:.2f} deg from the 180 deg flip, where the symbol jumps across the cube")
        atoms = _atoms(relation, pos, ori)
        keys.append(tuple(atoms))
        results.append(ExampleResult(example.name, example.label, pos, ori, atoms, round(pos_margin, 3),
                                     None if ori_margin is None else round(ori_margin, 3),
                                     None if flip is None else round(flip, 3), warnings))
    labels = [e.label for e in examples]
    collisions, splits = _separation(labels, keys)
    where = f"({relation.reference}, {relation.target})"
    collision_msgs = [f"{where}: differently labelled examples share a symbol: {c}" for c in collisions]
    split_msgs = [f"{where}: examples labelled {s!r} fall in different symbols" for s in splits]
    suggestions = _suggest(relation, examples, rel_poses, partition) if len(set(labels)) > 1 else []
    return RelationReport(
        reference=relation.reference, target=relation.target, threshold_m=relation.threshold,
        position_bins=relation.position_bins, orientation_bins=relation.orientation_bins,
        position_symbols=relation.position_bins ** 3, orientation_symbols=relation.orientation_bins ** 3,
        position_boundaries_m=[round(float(v), 6) for v in symbols.position_boundaries(relation.threshold,
                                                                                         relation.position_bins)],
        orientation_boundaries=[round(float(v), 6) for v in ori_bounds],
        orientation_boundaries_deg=[round(float(v), 3) for v in axis_angles_deg(partition, ori_bounds)],
        examples=results, collisions=collision_msgs, splits=split_msgs, suggestions=suggestions,
        declared=relation.declared)


def _suggest(relation: Relation, examples: list[Example], rel_poses: list[tuple[np.ndarray, np.ndarray]],
             partition: str) -> list[Suggestion]:
    labels = [e.label for e in examples]
    out = []
    families = []
    if relation.orientation_bins > 1 or relation.position_bins == 1:
        families.append("orientation")
    if relation.position_bins > 1:
        families.append("position")
    for family in families:
        rows = []
        for n in range(1, max(MAX_SWEEP_BINS, relation.orientation_bins if family == "orientation"
                                else relation.position_bins) + 1):
            trial = Relation(relation.reference, relation.target, relation.threshold,
                             n if family == "position" else relation.position_bins,
                             n if family == "orientation" else relation.orientation_bins)
            keys = [tuple(_atoms(trial, *_ground(trial, p, q, partition))) for p, q in rel_poses]
            collisions, splits = _separation(labels, keys)
            separated = not collisions and not splits
            margin = None
            if separated:
                if family == "orientation":
                    margin = min(float(symbols.orientation_margin_deg(q, n, partition)[0]) for _, q in rel_poses)
                else:
                    margin = min(float(symbols.position_margin(p, relation.threshold, n)[0]) * 1000
                                 for p, _ in rel_poses)
                margin = round(margin, 3)
            rows.append(SweepRow(n, separated, margin))
        good = [r for r in rows if r.separated]
        best = max(good, key=lambda r: (r.margin, -r.bins)).bins if good else None
        out.append(Suggestion(family, "deg" if family == "orientation" else "mm",
                              relation.orientation_bins if family == "orientation" else relation.position_bins,
                              best, rows))
    return out


def tuning_report(config: Config, examples: list[Example] | None = None, tolerance_mm: float = 2.0,
                  tolerance_deg: float = 2.0) -> TuningReport:
    """The report for every relation; examples are matched to relations by (reference, target)."""
    for option, value, unit in (("tolerance-mm", tolerance_mm, "mm"), ("tolerance-deg", tolerance_deg, "degrees")):
        if not (math.isfinite(value) and value >= 0):  # NaN would silence every margin warning
            raise ConfigError(f"--{option} must be a finite number of {unit} >= 0, got {value}")
    examples = examples or []
    reports = []
    for relation in config.relations:
        mine = [e for e in examples if e.relation == (relation.reference, relation.target)]
        reports.append(evaluate_relation(relation, mine, config.orientation_partition, tolerance_mm, tolerance_deg))
    return TuningReport(config=config.name, partition=config.orientation_partition, tolerance_mm=tolerance_mm,
                        tolerance_deg=tolerance_deg, relations=reports)
