"""Run `symbolctl ARGS` in a fresh interpreter and see which modules it imported (the speed tests' import guards)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_reporting_modules(args: list[str], cwd: Path = ROOT) -> tuple[subprocess.CompletedProcess, list[str]]:
    """The finished process (it must exit 0) and the sorted names of every module it imported."""
    code = ("import json, sys\n"
            "from symbolctl.cli import main\n"
            f"sys.argv = ['symbolctl', *{args!r}]\n"
            "try:\n    main()\nexcept SystemExit as exc:\n    assert not exc.code, exc.code\n"
            "print(json.dumps(sorted(sys.modules)), file=sys.stderr)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    return proc, json.loads(proc.stderr.splitlines()[-1])


def imported_of(packages: Iterable[str], modules: list[str]) -> list[str]:
    """Which of `packages` (or their submodules) are among `modules`."""
    return sorted({d for d in packages for m in modules if m == d or m.startswith(d + ".")})
