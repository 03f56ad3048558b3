"""Output: JSON for scripts, and for people tables and progress bars (rich), quiet and plain when piped.

rich is imported only when something is drawn: a `--json` run, or plain text on a pipe, never loads it.
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rich.console import Console


def print_json(data: Any) -> None:
    """`data` as indented JSON on stdout, keys in insertion order."""
    sys.stdout.write(json.dumps(data, indent=2, sort_keys=False) + "\n")


def console(stderr: bool = False) -> Console:
    """A console that draws on a terminal and prints plain, wide text when piped."""
    stream = sys.stderr if stderr else sys.stdout
    if stream.isatty():
        from rich.console import Console

        return Console(file=stream)
    return PlainConsole(stream)  # type: ignore[return-value]


_PIPE_WIDTH = 160
# Text rich's piped console prints as it is: printable ASCII without markup ("["), emoji codes (":x:"), or
# lines that end in a space or run wider than the console.
_AS_IS = re.compile(r"(?:[ -Z\\-~]|\n)*")
_EMOJI_CODE = re.compile(r":\S*:")


class PlainConsole:
    """The console on a pipe: plain wide text (160 columns, no colour). Text it would print as it is, it
    writes itself, without importing rich; anything else (a table) is drawn by rich's console."""

    is_terminal = False

    def __init__(self, stream: Any) -> None:
        self._stream = stream
        self._rich: Console | None = None

    def print(self, *objects: Any, **options: Any) -> None:
        """As rich's `Console.print` (text that prints as it is, with any of its options, prints the same)."""
        if all(isinstance(o, str) for o in objects):
            text = " ".join(objects)
            lines = text.split("\n")
            if (_AS_IS.fullmatch(text) and not _EMOJI_CODE.search(text)
                    and all(len(line) <= _PIPE_WIDTH and not line.endswith(" ") for line in lines)):
                self._stream.write(text + "\n")
                self._stream.flush()
                return
        if self._rich is None:
            from rich.console import Console

            self._rich = Console(file=self._stream, width=_PIPE_WIDTH, no_color=True, highlight=False,
                                 soft_wrap=False)
        self._rich.print(*objects, **options)


@contextmanager
def progress_bar(description: str, total: int) -> Iterator[Callable[[int], None]]:
    """Yield `advance(n)`; draws a bar on stderr only when it is a terminal."""
    if not sys.stderr.isatty():
        yield lambda n: None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
               TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=Console(file=sys.stderr), transient=True) as progress:
        task = progress.add_task(description, total=total)
        yield lambda n: progress.advance(task, n)


def _table() -> Any:
    from rich.table import Table

    return Table(show_edge=False, pad_edge=False, box=None)


def _fmt(values: list[float], digits: int = 3) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


def print_tuning_report(report: Any, out: Console) -> None:
    out.print(f"Tuning report for config '{report.config}' (orientation partition: {report.partition})")
    for rel in report.relations:
        out.print()
        expanded = f" [from {rel.declared}]" if rel.declared else ""
        out.print(f"({rel.reference}, {rel.target}){expanded}: threshold {rel.threshold_m:g} m, "
                  f"{rel.position_bins}/axis position bins ({rel.position_symbols} symbols), "
                  f"{rel.orientation_bins}/axis orientation bins ({rel.orientation_symbols} symbols)")
        out.print(f"  position boundaries (m): {_fmt(rel.position_boundaries_m)}")
        if rel.orientation_bins > 1:
            out.print(f"  orientation boundaries (cube): {_fmt(rel.orientation_boundaries)}")
            out.print(f"  orientation boundaries (deg about an axis): {_fmt(rel.orientation_boundaries_deg, 2)}")
        if rel.examples:
            table = _table()
            for col in ("example", "symbols", "pos margin mm", "ori margin deg", "to 180° flip deg"):
                table.add_column(col)
            for ex in rel.examples:
                table.add_row(ex.name if ex.label == ex.name else f"{ex.name} [{ex.label}]",
                              " ".join(ex.atoms) or "(none active)",
                              f"{ex.position_margin_mm:.1f}",
                              "-" if ex.orientation_margin_deg is None else f"{ex.orientation_margin_deg:.2f}",
                              "-" if ex.flip_margin_deg is None else f"{ex.flip_margin_deg:.1f}")
            out.print(table)
        for msg in rel.collisions + rel.splits:
            out.print(f"  ERROR {msg}")
        for ex in rel.examples:
            for w in ex.warnings:
                out.print(f"  warning {w}")
        for s in rel.suggestions:
            sweep = ", ".join(f"{r.bins}:{'-' if r.margin is None else f'{r.margin:g}'}" for r in s.rows)
            verdict = (f"suggested {s.suggested} bins/axis" if s.suggested is not None
                       else "no bin count up to the sweep separates the labels")
            current = " (the current setting)" if s.suggested == s.current else f" (now {s.current})"
            out.print(f"  {s.family} bins sweep, min margin {s.unit} where the labels separate: {sweep}")
            out.print(f"  {verdict}{current if s.suggested is not None else ''}")
    out.print()
    errors, warnings = report.errors, report.warnings
    out.print(f"{len(errors)} tuning error(s), {len(warnings)} warning(s) "
              f"(tolerance {report.tolerance_mm:g} mm / {report.tolerance_deg:g} deg)")


def plural(count: int, noun: str) -> str:
    """`count` and `noun`, plural unless one: "1 step", "3 steps"."""
    return f"{count} {noun}{'' if count == 1 else 's'}"


def print_rows(out: Console, rows: list[dict[str, Any]], columns: list[str]) -> None:
    """A plain table of dict rows."""
    table = _table()
    for col in columns:
        table.add_column(col)
    for row in rows:
        table.add_row(*(", ".join(map(str, v)) if isinstance(v, (list, tuple)) else str(v) for v in
                        (row.get(c, "") for c in columns)))
    out.print(table)


def print_uniformity(results: list[Any], out: Console) -> None:
    """The paper's Table 2: std of activation counts per partition (lower is more uniform)."""
    if not results:
        return
    r0 = results[0]
    out.print(f"Uniformity of orientation partitions: {r0.samples:,} Haar-random rotations (seed {r0.seed}), "
              f"{r0.bins}^3 = {r0.bins ** 3:,} symbols, mean {r0.mean:g} activations per symbol")
    table = _table()
    for col, justify in (("partition", "left"), ("std", "right"), ("paper", "right"), ("min", "right"),
                         ("max", "right"), ("empty", "right"), ("seconds", "right")):
        table.add_column(col, justify=justify)
    paper_protocol = r0.bins == 100 and r0.samples == 10**8  # the paper's figures are for this size only
    for r in results:
        paper = "-" if r.paper is None or not paper_protocol else f"{r.paper:.2f}"
        table.add_row(r.partition, f"{r.std:.2f}", paper, str(r.min), str(r.max), f"{r.empty:,}", f"{r.seconds:.1f}")
    out.print(table)
    if not paper_protocol:
        out.print("(the paper's figures are for 100 bins per axis and 10^8 rotations: the defaults)")
    out.print(f"Poisson floor (a perfectly even partition, sampling noise only): {r0.poisson_floor:.2f}")
