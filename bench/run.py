"""Run every benchmark in turn (`make bench`; `make bench-quick` passes --quick to each).

Each benchmark prints its figures with ratios against a baseline measured in the same run.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCHMARKS = ("bench_symbols.py", "bench_uniformity.py", "bench_ground.py", "bench_plan.py", "bench_ik.py",
              "bench_collision.py", "bench_motion.py", "bench_physics.py")


def main() -> int:
    extra = sys.argv[1:]
    failed = []
    for name in BENCHMARKS:
        print(f"\n=== {name} {' '.join(extra)}".rstrip(), flush=True)
        t = time.perf_counter()
        code = subprocess.call([sys.executable, str(HERE / name), *extra])
        print(f"--- {name}: {time.perf_counter() - t:.0f} s" + (f", exit {code}" if code else ""), flush=True)
        if code:
            failed.append(name)
    if failed:
        print(f"failed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
