"""`symbolctl evaluate-partition`: the tuning report of a config, or the uniformity of partitions."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

NAME = "evaluate-partition"
EPILOG = ("Examples:\n\n"
          "  symbolctl evaluate-partition configs/machine_tending.yaml --examples configs/machine_tending.examples.yaml"
          "\n\n"
          "  symbolctl evaluate-partition --uniformity --samples 10000000 --partition cubochoric --json")


def command(
    config: Annotated[Path | None, typer.Argument(help="Relations config (YAML) to report on.",
                                                  show_default=False)] = None,
    examples: Annotated[Path | None, typer.Option("--examples", help="Labelled example scenes (YAML).")] = None,
    tolerance_mm: Annotated[float, typer.Option("--tolerance-mm", help="Warn when an example is closer to a "
                                                "position bin boundary than this.")] = 2.0,
    tolerance_deg: Annotated[float, typer.Option("--tolerance-deg", help="Warn when an example is closer to an "
                                                 "orientation bin boundary (or to the 180 deg flip) than this.")] = 2.0,
    uniformity: Annotated[bool, typer.Option("--uniformity", help="Run the paper's Table 2 protocol instead: "
                                             "activation counts of Haar-random rotations.")] = False,
    bins: Annotated[int, typer.Option("--bins", min=1, help="--uniformity: bins per axis "
                                      "(100 = 10^6 symbols).")] = 100,
    samples: Annotated[int, typer.Option("--samples", min=1, help="--uniformity: number of random "
                                         "rotations.")] = 10**8,
    partition: Annotated[list[str] | None, typer.Option("--partition", help="--uniformity: partition to "
                                                        "evaluate (repeatable; default all five).")] = None,
    seed: Annotated[int, typer.Option("--seed", help="--uniformity: random seed.")] = 0,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a PNG: the partition with the examples, "
                                              "or with --uniformity the activation histograms.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
) -> None:
    """Is a partition fine enough? The tuning report of a config, or the uniformity of a partition.

    With CONFIG: per relation the symbols and bin boundaries; with --examples the symbol each
    labelled example activates, labels that share a symbol (errors), margins to the nearest bin
    boundary and to the 180 deg flip, and the suggested bin count. Exit 1 on a tuning error.
    With --uniformity: the paper's Table 2 (std of activation counts; lower is more uniform).
    """
    from symbolctl.cli import display
    from symbolctl.files import check_outputs

    check_outputs([plot], [config, examples])
    if uniformity:
        from symbolctl.symbols.partitions import PARTITIONS, get_partition
        from symbolctl.tuning.uniformity import evaluate_uniformity, plot_uniformity

        names = partition or list(PARTITIONS)
        for name in names:
            try:
                get_partition(name)
            except ValueError as exc:
                raise typer.BadParameter(str(exc), param_hint="--partition") from None
        with display.progress_bar(f"{samples:,} rotations x {len(names)} partitions", samples * len(names)) as advance:
            try:
                results = evaluate_uniformity(names, bins=bins, samples=samples, seed=seed, progress=advance,
                                              keep_counts=plot is not None)
            except ValueError as exc:  # e.g. more bins than the histograms can hold
                raise typer.BadParameter(str(exc), param_hint="--bins/--samples") from None
        if plot is not None:
            plot_uniformity(results, plot)
        if as_json:
            display.print_json([r.to_dict() for r in results])
        else:
            display.print_uniformity(results, display.console())
        return

    if config is None:
        raise typer.BadParameter("give a CONFIG file, or --uniformity", param_hint="CONFIG")
    from symbolctl.formats.config import load_config
    from symbolctl.formats.examples import load_examples
    from symbolctl.tuning.report import tuning_report

    cfg = load_config(config)
    example_list = load_examples(examples, cfg) if examples is not None else []
    report = tuning_report(cfg, example_list, tolerance_mm=tolerance_mm, tolerance_deg=tolerance_deg)
    if plot is not None:
        if not example_list:
            raise typer.BadParameter("--plot needs --examples", param_hint="--plot")
        from symbolctl.tuning.plots import plot_tuning

        plot_tuning(cfg, example_list, plot)
    if as_json:
        display.print_json(report.to_dict())
    else:
        display.print_tuning_report(report, display.console())
    if report.errors:
        raise typer.Exit(1)
