"""All 20 shipped machine-tending demonstrations, recorded as `make demo` records them, converted by rosbags' writers
into every bag format of tests/test_bags.py (which does two of them), each grounded as `symbolctl ground` grounds it
and compared with the MCAP's trace byte for byte except `sources`. Run by hand (about 2 minutes):

    .venv/bin/python -W ignore tests/bag_demos.py
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "demos/machine_tending"))

import skill_lists  # noqa: E402
from test_bags import FORMATS  # noqa: E402

from symbolctl.commands.ground import ground  # noqa: E402
from symbolctl.commands.record import record  # noqa: E402
from symbolctl.formats.config import load_config  # noqa: E402
from symbolctl.sim.model import default_cell_path  # noqa: E402


def _lines(path: Path) -> tuple[dict, list[bytes]]:
    lines = path.read_bytes().split(b"\n")
    header = json.loads(lines[0])
    header.pop("sources")
    return header, lines[1:]


def main() -> int:
    config = load_config(ROOT / "configs/machine_tending.yaml")
    root = Path(tempfile.mkdtemp(prefix="bag_demos_"))
    different = 0
    try:
        record([skill_lists.script(s) for s in skill_lists.SKILLS], root, default_cell_path())
        for skill in skill_lists.SKILLS:
            d = root / skill
            d.mkdir()
            src = root / f"{skill}.mcap"
            ground([src], config, output=d / "mcap.jsonl")
            want = _lines(d / "mcap.jsonl")
            results = []
            for name, make in FORMATS.items():
                out = d / f"{name}.jsonl"
                ground([make(src, d)], config, output=out)
                same = _lines(out) == want
                different += not same
                results.append(f"{name} {'same' if same else 'DIFFERENT'}")
            print(f"{skill} ({len(want[1])} lines): {', '.join(results)}", flush=True)
    finally:
        shutil.rmtree(root)
    print(f"{len(skill_lists.SKILLS) * len(FORMATS) - different} of {len(skill_lists.SKILLS) * len(FORMATS)} "
          "traces the same as the MCAP's")
    return 1 if different else 0


if __name__ == "__main__":
    sys.exit(main())
