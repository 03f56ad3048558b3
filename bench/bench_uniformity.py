"""Table 2 counting speed: one partition over 10^8 Haar rotations, fused kernel vs plain numpy.

    .venv/bin/python bench/bench_uniformity.py [--quick] [--repeats N] [--partition NAME]

The baseline is the obvious numpy pipeline, chunked to bound memory: Gaussian quaternions →
`so3.rotation_vector` → `so3.radial_stretch` → `searchsorted` → `bincount`. The fused kernel is
`symbolctl.tuning.uniformity.activation_counts`. Both count the same partition (default the paper's
`stretched-adjusted`, 100 bins per axis) in the same run; the figures are medians over repeats
(the machine is shared, so single times are noise). Issue 2 asks for ≤ 10 s at 10^8.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from symbolctl.geometry import so3
from symbolctl.symbols import relations as symbols
from symbolctl.symbols.partitions import get_partition
from symbolctl.tuning.uniformity import activation_counts

BASELINE_CHUNK = 1 << 20


def numpy_baseline(partition: str, bins: int, samples: int, seed: int) -> np.ndarray:
    """Counts by the plain numpy pipeline (a stretched partition), chunked."""
    part = get_partition(partition)
    interior = part.boundaries(bins)[1:-1]
    rng = np.random.default_rng(seed)
    counts = np.zeros(bins**3, dtype=np.int64)
    for start in range(0, samples, BASELINE_CHUNK):
        q = so3.haar_random(rng, min(BASELINE_CHUNK, samples - start))
        c = so3.radial_stretch(so3.rotation_vector(q))
        i = np.minimum(np.searchsorted(interior, c, side="right"), bins - 1)
        counts += np.bincount(symbols.flat_index(i[:, 0], i[:, 1], i[:, 2], bins), minlength=bins**3)
    return counts


def _time(fn) -> tuple[float, np.ndarray]:
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10^7 rotations instead of 10^8")
    ap.add_argument("--repeats", type=int, default=None, help="timed repeats (default 3, quick 5)")
    ap.add_argument("--partition", default="stretched-adjusted")
    ap.add_argument("--bins", type=int, default=100)
    args = ap.parse_args()
    samples = 10**7 if args.quick else 10**8
    repeats = args.repeats or (5 if args.quick else 3)
    if args.partition not in ("stretched-uniform", "stretched-adjusted", "haar-percentile"):
        ap.error("the numpy baseline is the radially stretched pipeline: pick a stretched partition")

    activation_counts(args.partition, args.bins, 1000)  # JIT compile / load the cache, untimed
    fused, base = [], []
    for _ in range(repeats):
        t, counts = _time(lambda: activation_counts(args.partition, args.bins, samples, seed=0))
        fused.append(t)
        t, base_counts = _time(lambda: numpy_baseline(args.partition, args.bins, samples, seed=0))
        base.append(t)
        assert counts.sum() == base_counts.sum() == samples
    # Different samplers (counter-based Marsaglia vs numpy Gaussians): compare the statistic.
    std_fused, std_base = float(counts.std()), float(base_counts.std())
    # Same law, independent samples: the two stds differ by noise only (sd ≈ 0.02 at 1e8).
    if abs(std_fused - std_base) > 0.05 * std_base:
        raise SystemExit(f"fused std {std_fused:.2f} disagrees with numpy's {std_base:.2f}: kernel broken")
    f, b = statistics.median(fused), statistics.median(base)
    print(f"partition {args.partition}, {args.bins}^3 symbols, {samples:.0e} Haar rotations, "
          f"median of {repeats}")
    print(f"  fused numba kernel : {f:7.2f} s  ({f / samples * 1e9:6.1f} ns/rotation)  std {std_fused:.2f}"
          f"   runs {', '.join(f'{x:.2f}' for x in fused)}")
    print(f"  plain numpy        : {b:7.2f} s  ({b / samples * 1e9:6.1f} ns/rotation)  std {std_base:.2f}"
          f"   runs {', '.join(f'{x:.2f}' for x in base)}")
    print(f"  speed-up           : {b / f:7.2f}x   (target: fused <= 10 s at 1e8)")


if __name__ == "__main__":
    main()
