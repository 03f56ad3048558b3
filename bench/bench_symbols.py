"""Grounding cost per pose pair in batch: the fused kernel vs the numpy API, same pairs, same run.

One relation (3 position bins, 5 orientation bins, 0.7 m) over N random pose pairs, for every
orientation partition; the numpy path is `symbols.relation_symbols` forced below the kernel's
batch size. Target: ≤ 100 ns per pair. Medians of repeats.

    .venv/bin/python bench/bench_symbols.py [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import symbolctl.symbols.relations as symbols
from symbolctl.formats.config import Relation
from symbolctl.geometry import so3
from symbolctl.symbols.partitions import PARTITIONS


def median_s(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    n = 10**5 if args.quick else 10**6
    repeats = 3 if args.quick else 5
    rng = np.random.default_rng(0)
    # Pairs within the 0.7 m threshold, so every pair gets an orientation symbol (the costly path).
    p_ref, p_t = rng.uniform(-0.35, 0.35, (n, 3)), rng.uniform(-0.35, 0.35, (n, 3))
    q_ref, q_t = so3.haar_random(rng, n), so3.haar_random(rng, n)
    relation = Relation("A", "B", 0.7, 3, 5)
    kernel_batch = symbols.KERNEL_MIN_BATCH
    print(f"one relation (3 position / 5 orientation bins) over {n:,} pose pairs; median of {repeats}")
    print(f"{'partition':20s} {'kernel ns/pair':>15s} {'numpy ns/pair':>14s} {'ratio':>7s}")
    worst = 0.0
    for name in PARTITIONS:
        def run(name: str = name) -> symbols.RelationSymbols:
            return symbols.relation_symbols(relation, p_ref, q_ref, p_t, q_t, name)

        symbols.KERNEL_MIN_BATCH = kernel_batch
        fast = run()  # compiles (or loads the cache) outside the timing
        t_kernel = median_s(run, repeats)
        symbols.KERNEL_MIN_BATCH = n + 1
        reference = run()
        t_numpy = median_s(run, max(1, repeats // 2))
        symbols.KERNEL_MIN_BATCH = kernel_batch
        assert np.array_equal(fast.position, reference.position)
        assert np.array_equal(fast.orientation, reference.orientation)
        ns_k, ns_n = t_kernel / n * 1e9, t_numpy / n * 1e9
        if name == "stretched-adjusted":
            worst = ns_k
        print(f"{name:20s} {ns_k:15.1f} {ns_n:14.1f} {ns_n / ns_k:6.1f}x")
    print(f"target: <= 100 ns per pair for the default partition (stretched-adjusted): "
          f"{'met' if worst <= 100 else 'NOT met'} ({worst:.1f} ns)")


if __name__ == "__main__":
    main()
