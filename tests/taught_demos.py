"""The sha256 of each machine-tending demonstration as `make demo` records it from its script, and the library
versions it was recorded under (tests/data/taught_demos.json).

The bytes depend on the simulator and the writers: MuJoCo's kinematics (a new MuJoCo moves the last bits of the
links' poses), numpy, mcap and mcap-ros2-support (the MCAP header names their versions) and zstandard (the chunks'
compression). uv.lock pins all of them, so `make test` records the same bytes on every machine; after `make lock`
upgrades them, `make repin` (this module, with --write) records the demonstrations again and pins the new hashes.

    python tests/taught_demos.py --write    # what `make repin` runs
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PINS = ROOT / "tests/data/taught_demos.json"
# The distributions whose versions change the recorded bytes.
RECORDING_LIBRARIES = ("mujoco", "numpy", "mcap", "mcap-ros2-support", "zstandard")

sys.path.insert(0, str(ROOT / "demos/machine_tending"))
import skill_lists  # noqa: E402


def versions() -> dict[str, str]:
    """The installed version of each library the recordings depend on."""
    return {name: metadata.version(name) for name in RECORDING_LIBRARIES}


def digests(demos: Path) -> dict[str, str]:
    """sha256 of each skill's recording in `demos`."""
    return {s: hashlib.sha256((demos / f"{s}.mcap").read_bytes()).hexdigest() for s in skill_lists.SKILLS}


def pinned() -> dict:
    """{"versions": {...}, "sha256": {...}} as committed."""
    return json.loads(PINS.read_text())


def mismatch_message(got: dict[str, str]) -> str:
    """Why the recordings differ from the pins, and what to do about it."""
    pins = pinned()
    differ = sorted(s for s in pins["sha256"] if got.get(s) != pins["sha256"][s])
    now = versions()

    def listed(v: dict[str, str]) -> str:
        return ", ".join(f"{k} {v[k]}" for k in RECORDING_LIBRARIES)

    head = (f"{len(differ)} of {len(pins['sha256'])} recorded demonstrations differ from {PINS.relative_to(ROOT)} "
            f"({', '.join(differ[:3])}{', ...' if len(differ) > 3 else ''}). Pinned under {listed(pins['versions'])}; "
            f"recorded now under {listed(now)}.")
    if now != pins["versions"]:
        return (head + " The libraries differ: after an upgrade (make lock) run `make repin`, then `make demo` "
                "and check that `git diff domains/` is empty (the learnt models must not change).")
    return head + (" The libraries are the same, so the recording itself changed (a script, the cell, the simulator "
                   "or the recorder): if that was intended, run `make repin`.")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--write", action="store_true", help=f"record and write {PINS.relative_to(ROOT)}")
    args = parser.parse_args()
    from symbolctl.commands.record import record
    from symbolctl.sim.model import default_cell_path

    with tempfile.TemporaryDirectory() as tmp:
        record([skill_lists.script(s) for s in skill_lists.SKILLS], Path(tmp), default_cell_path())
        got = digests(Path(tmp))
    pins = {"versions": versions(), "sha256": got}
    if args.write:
        PINS.write_text(json.dumps(pins, indent=2, sort_keys=True) + "\n")
        libraries = ", ".join(f"{k} {v}" for k, v in pins["versions"].items())
        print(f"wrote {PINS.relative_to(ROOT)} ({len(got)} demonstrations, {libraries})")
    elif PINS.exists() and got != pinned()["sha256"]:
        sys.exit(mismatch_message(got))
    else:
        print("the recordings match the pins")


if __name__ == "__main__":
    main()
