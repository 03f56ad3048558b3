"""Fast Downward's search configurations: the wheel's `downward` binary, its driver's aliases as
`downward` options, and which searches return optimal plans."""

from __future__ import annotations

import importlib
import importlib.util
import re
import sys
from pathlib import Path
from types import ModuleType

from symbolctl.errors import ConfigError, PlanningError

# seq-opt-lmcut's search, logging less: `downward` prefixes each log line with its peak memory, read from
# /proc/self/status, and this process wakes for each line; the plan and its cost line are printed all the same.
DEFAULT_SEARCH = "astar(lmcut(verbosity=silent),verbosity=silent)"
DEFAULT_ALIAS = "seq-opt-lmcut"

# Heuristics that are admissible, so A* with them returns optimal plans.
_ADMISSIBLE = ("lmcut", "blind", "hmax", "ipdb", "cpdbs", "pdb", "zopdbs", "merge_and_shrink",
               "cegar", "cartesian", "operatorcounting", "hm", "landmark_cost_partitioning")


def fast_downward_dir() -> Path:
    """The `downward` directory of the up-fast-downward wheel, found without importing the
    package (its `__init__` imports unified-planning)."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise PlanningError("Fast Downward not found: install the up-fast-downward package")
    return Path(list(spec.submodule_search_locations)[0]) / "downward"


def downward_binary() -> Path:
    """The wheel's prebuilt search binary."""
    return fast_downward_dir() / "builds" / "release" / "bin" / "downward"


def _driver_aliases() -> ModuleType:
    """The wheel's `driver/aliases.py`, loaded under a private package name (loading the driver
    as `up_fast_downward.downward.driver` would run `up_fast_downward/__init__`)."""
    package = "_symbolctl_fd_driver"
    if package + ".aliases" not in sys.modules:
        driver = fast_downward_dir() / "driver"
        spec = importlib.util.spec_from_file_location(
            package, driver / "__init__.py", submodule_search_locations=[str(driver)])
        if spec is None or spec.loader is None:
            raise PlanningError(f"cannot load the Fast Downward driver from {driver}")
        module = importlib.util.module_from_spec(spec)
        sys.modules[package] = module
        spec.loader.exec_module(module)
    return importlib.import_module(package + ".aliases")


def alias_names() -> list[str]:
    """The Fast Downward aliases `Planner(alias=…)` accepts (portfolios need the driver: not
    supported)."""
    return sorted(_driver_aliases().ALIASES)


def alias_search_options(alias: str) -> list[str]:
    """The `downward` command-line options of a driver alias, as the driver builds them."""
    aliases = _driver_aliases()
    if alias not in aliases.ALIASES:
        if alias in aliases.PORTFOLIOS:
            raise ConfigError(f"Fast Downward alias {alias!r} is a portfolio, which needs the "
                              "driver; use one of: " + ", ".join(alias_names()))
        raise ConfigError(f"unknown Fast Downward alias {alias!r}; known: "
                          + ", ".join(alias_names()))
    return [x.replace(" ", "").replace("\n", "") for x in aliases.ALIASES[alias]]


def is_optimal(search: str) -> bool:
    """Whether a raw `--search` string is A* with an admissible heuristic (so its plans are shortest)."""
    m = re.fullmatch(r"astar\((\w+)\(.*", search.replace(" ", ""))
    if m and m.group(1) in _ADMISSIBLE:
        return True
    # `let(h, admissible(...), astar(h ...))`, as in seq-opt-bjolp.
    m = re.fullmatch(r"let\(\w+,(\w+)\(.*astar\(.*", search.replace(" ", ""))
    return bool(m and m.group(1) in _ADMISSIBLE)


def search_config(alias: str | None, search: str | None) -> tuple[list[str], bool, str]:
    """The `downward` options of an alias (default `DEFAULT_ALIAS`) or a raw `--search` string, whether
    its plans are optimal, and the planner's name as results show it."""
    if search is not None:
        return ["--search", search], is_optimal(search), f"fast-downward --search {search}"
    alias = alias or DEFAULT_ALIAS
    options = ["--search", DEFAULT_SEARCH] if alias == DEFAULT_ALIAS else alias_search_options(alias)
    return options, alias.startswith("seq-opt"), f"fast-downward {alias}"
