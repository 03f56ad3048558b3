"""`symbolctl evaluate-partition`: the tuning report of a config, or the uniformity of partitions (the
paper's Table 2), with the pictures of either."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from symbolctl.commands import ProgressBar, no_progress
from symbolctl.errors import OptionError
from symbolctl.files import check_outputs
from symbolctl.formats.config import Config

if TYPE_CHECKING:
    from symbolctl.tuning.report import TuningReport
    from symbolctl.tuning.uniformity import UniformityResult


@dataclass
class TuneResult:
    """The tuning report of a config (`report`), or with `uniformity` one Table 2 row per partition."""

    report: TuningReport | None = None
    uniformity: list[UniformityResult] | None = None

    @property
    def errors(self) -> list[str]:
        """The tuning errors (differently labelled examples that share a symbol, or one label split)."""
        return [] if self.report is None else self.report.errors

    def to_dict(self) -> dict[str, Any] | list[dict[str, Any]]:
        if self.uniformity is not None:
            return [r.to_dict() for r in self.uniformity]
        assert self.report is not None
        return self.report.to_dict()


def tune(config: Config | None = None, *, examples: Path | None = None, tolerance_mm: float = 2.0,
         tolerance_deg: float = 2.0, uniformity: bool = False, partitions: Sequence[str] | None = None,
         bins: int = 100, samples: int = 10**8, seed: int = 0, plot: Path | None = None,
         progress: ProgressBar = no_progress) -> TuneResult:
    """The tuning report of `config`, or with `uniformity` the paper's Table 2 protocol.

    Args:
        examples: labelled example scenes (`formats.examples`) the report grounds and measures.
        tolerance_mm, tolerance_deg: warn when an example is closer than this to a bin boundary (or
            to the 180° flip).
        uniformity: instead, count the activations of `samples` Haar-random rotations (`seed`) over
            `bins`³ symbols of each of `partitions` (default: all of them), drawing `progress`.
        plot: also write a PNG: the partition with the examples (which the report then needs), or
            the activation histograms.

    Raises:
        OptionError: an unknown partition, a bin count too large, no config without `uniformity`, or
            a plot of the report without examples.
    """
    check_outputs([plot], [None if config is None else config.path, examples])
    if uniformity:
        return TuneResult(uniformity=_uniformity(partitions, bins, samples, seed, plot, progress))
    if config is None:
        raise OptionError("CONFIG", "give a CONFIG file, or --uniformity")
    from symbolctl.formats.examples import load_examples
    from symbolctl.tuning.report import tuning_report

    example_list = load_examples(examples, config) if examples is not None else []
    report = tuning_report(config, example_list, tolerance_mm=tolerance_mm, tolerance_deg=tolerance_deg)
    if plot is not None:
        if not example_list:
            raise OptionError("--plot", "--plot needs --examples")
        from symbolctl.tuning.plots import plot_tuning

        plot_tuning(config, example_list, plot)
    return TuneResult(report=report)


def _uniformity(partitions: Sequence[str] | None, bins: int, samples: int, seed: int, plot: Path | None,
                progress: ProgressBar) -> list[UniformityResult]:
    from symbolctl.symbols.partitions import PARTITIONS, get_partition
    from symbolctl.tuning.uniformity import evaluate_uniformity, plot_uniformity

    names = list(partitions or PARTITIONS)
    for name in names:
        try:
            get_partition(name)
        except ValueError as exc:
            raise OptionError("--partition", str(exc)) from None
    with progress(f"{samples:,} rotations x {len(names)} partitions", samples * len(names)) as advance:
        try:
            results = evaluate_uniformity(names, bins=bins, samples=samples, seed=seed, progress=advance,
                                          keep_counts=plot is not None)
        except ValueError as exc:  # e.g. more bins than the histograms can hold
            raise OptionError("--bins/--samples", str(exc)) from None
    if plot is not None:
        plot_uniformity(results, plot)
    return results
