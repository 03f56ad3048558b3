"""The paper's Table 2 protocol: how evenly Haar-random rotations activate a partition's symbols.

For each named orientation partition, `samples` Haar-uniform rotations are binned into its
`bins³` symbols and the activation counts summarised by their population standard deviation,
empty symbols counted (the paper: 10^8 rotations, 10^6 symbols, mean 100). A perfectly even
partition still shows multinomial noise, `√(mean·(1 − 1/bins³)) ≈ √mean`: the Poisson floor.

The counting runs in a fused numba kernel (`symbolctl.symbols.uniformity_kernel`, imported on first
use), chunk by chunk, so memory stays at a few histograms whatever `samples` is. Sample i of a
run depends only on (seed, i), so the counts are the same for any chunk size and thread count,
and every partition of a run sees the same rotations.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from symbolctl.symbols.partitions import get_partition

DEFAULT_CHUNK = 1 << 22
"""Samples per kernel call: ~0.2 s of work, so progress moves and Ctrl-C is honoured."""

MAX_HISTOGRAM_BYTES = 1 << 30

@dataclass(frozen=True)
class UniformityResult:
    """One row of Table 2.

    Attributes:
        partition: partition name (`symbolctl.symbols.partitions.PARTITIONS`).
        bins: bins per axis; the partition has bins³ symbols.
        samples: number of Haar-random rotations.
        seed: the sampling seed (same seed, same rotations).
        std: population standard deviation (ddof = 0) of the activation counts over all bins³
            symbols, never-activated ones counted as 0.
        mean: mean count, samples / bins³.
        min: smallest count.
        max: largest count.
        empty: number of symbols never activated.
        paper: the paper's std for this partition, or None.
        seconds: wall time of the counting.
        counts: the activation count of every symbol (flat index), for plots; not compared.
    """

    partition: str
    bins: int
    samples: int
    seed: int
    std: float
    mean: float
    min: int
    max: int
    empty: int
    paper: float | None
    seconds: float
    counts: np.ndarray | None = field(default=None, compare=False, repr=False)

    @property
    def poisson_floor(self) -> float:
        """The std a perfectly even partition would show by sampling noise alone."""
        return float(np.sqrt(self.mean * (1.0 - 1.0 / self.bins**3)))

    def to_dict(self) -> dict[str, Any]:
        """The summary as plain JSON-able values (no counts)."""
        return {
            "partition": self.partition, "bins": self.bins, "samples": self.samples, "seed": self.seed,
            "std": self.std, "mean": self.mean, "min": self.min, "max": self.max, "empty": self.empty,
            "paper": self.paper, "poisson_floor": self.poisson_floor, "seconds": self.seconds,
        }


def _check(bins: int, samples: int) -> None:
    if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or bins < 1:
        raise ValueError(f"bins must be an integer ≥ 1, got {bins!r}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ValueError(f"samples must be an integer ≥ 1, got {samples!r}")


def activation_counts(partition: str, bins: int = 100, samples: int = 10**8, seed: int = 0,
                      progress: Callable[[int], None] | None = None,
                      chunk: int = DEFAULT_CHUNK) -> np.ndarray:
    """How often each of a partition's bins³ symbols is activated by `samples` Haar rotations.

    Args:
        partition: partition name.
        bins: bins per axis.
        samples: number of Haar-random rotations (samples 0 … samples − 1 of the seed's stream).
        seed: stream seed.
        progress: called after each chunk with the number of samples just counted.
        chunk: samples per kernel call (1 … 2^31 − 1); does not change the result.

    Returns:
        int64 array of bins³ counts indexed by flat symbol `(ix·n + iy)·n + iz`.

    Raises:
        ValueError: unknown partition, bins or samples < 1, or a histogram above 1 GiB.
    """
    import numba

    from symbolctl.symbols import uniformity_kernel as kernel

    part = get_partition(partition)
    _check(bins, samples)
    bins, samples = int(bins), int(samples)
    if not 1 <= chunk < 2**31:
        raise ValueError(f"chunk must be in 1 … 2^31 − 1 (int32 rows), got {chunk}")
    n_symbols = bins**3
    blocks = numba.get_num_threads()
    if (blocks * 4 + 8) * n_symbols > MAX_HISTOGRAM_BYTES:
        raise ValueError(f"{bins} bins per axis need {(blocks * 4 + 8) * n_symbols / 2**30:.1f} GiB of "
                         f"histograms; at most {MAX_HISTOGRAM_BYTES / 2**30:.0f} GiB")
    key = kernel.seed_key(seed)
    b = kernel.binning(part.boundaries(bins))
    kind = kernel.KIND_OF_PARTITION.get(partition)
    totals = np.zeros(n_symbols, dtype=np.int64)
    rows = np.zeros((blocks, n_symbols), dtype=np.int32)
    for start in range(0, samples, chunk):
        count = min(chunk, samples - start)
        if kind is None:
            from symbolctl.symbols.relations import orientation_symbol

            q = kernel.haar_quaternions(key, start, count)
            totals += np.bincount(orientation_symbol(q, bins, partition), minlength=n_symbols)
        else:
            rows.fill(0)
            kernel.count_haar(rows, key, start, count, kind, *b.args())
            totals += rows.sum(axis=0, dtype=np.int64)
        if progress is not None:
            progress(count)
    return totals


def summarise(partition: str, bins: int, samples: int, seed: int, counts: np.ndarray,
              seconds: float) -> UniformityResult:
    """The Table 2 row of a partition's activation counts."""
    counts = np.asarray(counts)
    return UniformityResult(
        partition=partition, bins=int(bins), samples=int(samples), seed=int(seed),
        std=float(counts.std()), mean=float(samples / bins**3), min=int(counts.min()),
        max=int(counts.max()), empty=int(np.count_nonzero(counts == 0)),
        paper=get_partition(partition).paper_std, seconds=float(seconds), counts=counts)


def evaluate_uniformity(partitions: Sequence[str], bins: int = 100, samples: int = 10**8, seed: int = 0,
                        progress: Callable[[int], None] | None = None,
                        keep_counts: bool = True) -> list[UniformityResult]:
    """Table 2 for each partition, all over the same `samples` Haar rotations of `seed`.

    Args:
        partitions: partition names, in the order of the result.
        bins: bins per axis (the paper: 100, i.e. 10^6 symbols).
        samples: Haar-random rotations per partition (the paper: 10^8).
        seed: sampling seed.
        progress: called with the number of samples just counted; the total over the run is
            `samples · len(partitions)`.
        keep_counts: keep each partition's bins³ counts in its result (8 MB at 100 bins), as
            `plot_uniformity` needs; False drops them once summarised.

    Returns:
        One `UniformityResult` per partition.

    Raises:
        ValueError: an unknown partition name, bins or samples < 1.
    """
    for name in partitions:
        get_partition(name)
    _check(bins, samples)
    results = []
    for name in partitions:
        t0 = time.perf_counter()
        counts = activation_counts(name, bins, samples, seed, progress)
        result = summarise(name, bins, samples, seed, counts, time.perf_counter() - t0)
        results.append(result if keep_counts else dataclasses.replace(result, counts=None))
    return results


def plot_uniformity(results: Sequence[UniformityResult], path: str | os.PathLike[str]) -> None:
    """A PNG with one activation histogram per partition, written atomically.

    x: activation count of a symbol; y: number of symbols with that count (log scale, so the
    empty symbols of `sphere-grid` and the tails show). A solid line marks the mean, a shaded
    band mean ± the Poisson floor (the spread of a perfectly even partition).

    Args:
        results: rows from `evaluate_uniformity` (they carry their counts).
        path: the PNG to write.

    Raises:
        ValueError: no results, or a result without counts.
    """
    if not results:
        raise ValueError("no uniformity results to plot")
    if any(r.counts is None for r in results):
        raise ValueError("a uniformity result has no counts to plot")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from symbolctl.tuning.plots import save_figure

    fig, axes = plt.subplots(len(results), 1, figsize=(9, 2.6 * len(results)), squeeze=False)
    for ax, r in zip(axes[:, 0], results):
        freq = np.bincount(r.counts)
        x = np.nonzero(freq)[0]
        ax.bar(x, freq[x], width=1.0, color="tab:blue", linewidth=0)
        ax.set_yscale("log")
        ax.axvline(r.mean, color="black", linewidth=1, label=f"mean {r.mean:g}")
        ax.axvspan(r.mean - r.poisson_floor, r.mean + r.poisson_floor, color="tab:green", alpha=0.2,
                   label="mean ± Poisson floor")
        ax.legend(loc="upper right", fontsize=8)
        paper = f", paper {r.paper:.2f}" if r.paper is not None else ""
        ax.set_title(f"{r.partition}: std {r.std:.2f}{paper} (Poisson floor {r.poisson_floor:.2f}); "
                     f"{r.empty} empty of {r.bins**3}", fontsize=10)
        ax.set_ylabel("symbols")
    axes[-1, 0].set_xlabel(f"activations per symbol ({results[0].samples:.3g} Haar rotations)")
    fig.tight_layout()
    try:
        save_figure(fig, path)
    finally:
        plt.close(fig)
