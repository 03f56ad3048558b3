"""The end table of `make demo`: machine tending, kitting and stacking side by side, from each run's summary.json.

    python demos/summary.py [--out out]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out")
    args = parser.parse_args()
    tending = json.loads((args.out / "machine_tending/summary.json").read_text())
    kitting = json.loads((args.out / "kitting/summary.json").read_text())
    stacking = json.loads((args.out / "stacking/summary.json").read_text())
    rows = [
        ("machine tending", "9 stable poses", tending["rows"],
         f"collisions: {sum(r['collisions'] for r in tending['rows'])}; physics "
         f"{sum(r['physics'] for r in tending['rows'])}/{len(tending['rows'])}; disturbance recovered: "
         f"{tending['perturbed_success']}; Test 3 exit {tending['test3_exit']}, then solved; "
         f"Test 4: {tending['test4_lengths'][0]} -> {tending['test4_lengths'][1]} steps"),
        ("kitting", "12 arrangements", kitting["rows"],
         f"slots with two parts: {sum(bool(r['crowded']) for r in kitting['rows'])}; grasp, lift and release "
         f"within 1 cm of their part and slot: {not any(r['misses'] for r in kitting['rows'])} "
         f"(worst {max(r['worst_mm'] for r in kitting['rows']):.1f} mm)"),
        ("stacking", f"{len(stacking['rows'])} arrangements", stacking["rows"],
         f"pads or blocks with two blocks: {sum(bool(r['doubled']) for r in stacking['rows'])}; collisions: "
         f"{sum(r['collisions'] for r in stacking['rows'])}; the tower within 1 cm: "
         f"{all(r['tower_mm'] <= 10 for r in stacking['rows'])} "
         f"(worst {max(r['tower_mm'] for r in stacking['rows']):.1f} mm); shortest: against the true blocks world"),
    ]
    print("\n== The three tasks")
    print(f"   {'task':16s} {'starts':16s} {'goal reached':>12s} {'shortest':>9s}  checks")
    for task, starts, runs, checks in rows:
        reached = f"{sum(r['success'] for r in runs)}/{len(runs)}"
        shortest = "all" if all(r["shortest"] for r in runs) else "NOT all"
        print(f"   {task:16s} {starts:16s} {reached:>12s} {shortest:>9s}  {checks}")
    return 0 if tending["ok"] and kitting["ok"] and stacking["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
