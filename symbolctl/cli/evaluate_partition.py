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
    from symbolctl.commands.tune import tune
    from symbolctl.errors import OptionError
    from symbolctl.formats.config import load_config

    try:
        result = tune(None if config is None else load_config(config), examples=examples, tolerance_mm=tolerance_mm,
                      tolerance_deg=tolerance_deg, uniformity=uniformity, partitions=partition, bins=bins,
                      samples=samples, seed=seed, plot=plot, progress=display.progress_bar)
    except OptionError as exc:
        raise typer.BadParameter(str(exc), param_hint=exc.option) from None
    if as_json:
        display.print_json(result.to_dict())
    elif result.uniformity is not None:
        display.print_uniformity(result.uniformity, display.console())
    else:
        display.print_tuning_report(result.report, display.console())
    if result.errors:
        raise typer.Exit(1)
