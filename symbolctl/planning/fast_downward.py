"""Fast Downward as a library call: translate in-process, search with the wheel's `downward` binary.

The driver script (`fast-downward.py`) would start two extra Python interpreters per plan; `replay`
replans after every skill, so here the domain is parsed once, the translator
(`fast_downward.translate`, from the fast-downward-translate package) runs inside this process, and
the only process started per plan is the `downward` search binary, in a temporary directory (it
writes `sas_plan` into its working directory).

Two translators: `"fast-downward"` (the real one, the default) and `"direct"`, which writes the SAS
file straight from our own delete-relaxed grounding (`symbolctl.planning.relaxed`) with one
binary variable per atom. The direct one only handles the untyped STRIPS subset `symbolctl.formats.pddl`
writes, skips invariant synthesis (so heuristics see binary rather than multi-valued variables)
and is compared against the real translator in the tests.

unified-planning is imported only by `plan_with_unified_planning` and `validate_plan`, never on the
`Planner` path (its import alone takes over a second).
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import io
import math
import os
import re
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

from symbolctl.errors import ConfigError, NoPlanError, PlanningError
from symbolctl.formats.pddl import (
    Atom,
    Domain,
    Problem,
    check_problem,
    domain_pddl,
    format_fact,
    parse_domain,
    problem_pddl,
    sorted_atoms,
)
from symbolctl.planning.relaxed import ground_task, unreachable_goals

DEFAULT_SEARCH = "astar(lmcut())"
DEFAULT_ALIAS = "seq-opt-lmcut"
TRANSLATORS = ("direct", "fast-downward")
DEFAULT_TRANSLATOR = "fast-downward"
# Fast Downward's translator tries up to 100,000 invariant candidates by default: on a library of
# 100 stable poses that is 20 s per plan, all in invariant synthesis, for the same plans. 1,000
# keeps the machine-tending domain's full invariants (its mutex groups are found) and bounds the
# rest; a count, unlike the time limit, keeps the output deterministic.
DEFAULT_INVARIANT_CANDIDATES = 1000

# driver/returncodes.py of the wheel, and
# https://www.fast-downward.org/latest/documentation/exit-codes/
_PLAN_FOUND = {0, 1, 2, 3}
_NO_PLAN = {
    10: "the translator proved the task unsolvable",
    11: "the search proved the task unsolvable",
    12: "the search gave up without a plan (incomplete search: not a proof of unsolvability)",
    13: "no plan within the cost bound",
}
_FAILURES = {
    20: "translator out of memory",
    21: "translator out of time",
    22: "search out of memory",
    23: "search out of time",
    24: "search out of memory and time",
    30: "translator critical error",
    31: "translator input error",
    32: "search critical error",
    33: "search input error",
    34: "search unsupported: the configuration does not support this task",
    35: "driver critical error",
    36: "driver input error",
    37: "driver unsupported",
}
# Heuristics that are admissible, so A* with them returns optimal plans.
_ADMISSIBLE = ("lmcut", "blind", "hmax", "ipdb", "cpdbs", "pdb", "zopdbs", "merge_and_shrink",
               "cegar", "cartesian", "operatorcounting", "hm", "landmark_cost_partitioning")

_translate_lock = threading.Lock()


@dataclass(frozen=True)
class PlanResult:
    """A plan and how it was found.

    Attributes:
        actions: the steps as (action name, *arguments), with the domain's and the problem's
            spelling (Fast Downward prints lower case).
        cost: the plan cost (= length: our actions have unit cost).
        optimal: whether the planner configuration guarantees a shortest plan.
        translate_ms, search_ms, total_ms: wall-clock times; total includes writing the problem.
        planner: which planner and configuration.
        raw_plan_text: the plan as the planner printed it.
    """

    actions: list[tuple[str, ...]]
    cost: int
    optimal: bool
    translate_ms: float
    search_ms: float
    total_ms: float
    planner: str
    raw_plan_text: str

    @property
    def length(self) -> int:
        return len(self.actions)


# --- locating Fast Downward ----------------------------------------------------------------------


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


def _is_optimal(search: str) -> bool:
    m = re.fullmatch(r"astar\((\w+)\(.*", search.replace(" ", ""))
    if m and m.group(1) in _ADMISSIBLE:
        return True
    # `let(h, admissible(...), astar(h ...))`, as in seq-opt-bjolp.
    m = re.fullmatch(r"let\(\w+,(\w+)\(.*astar\(.*", search.replace(" ", ""))
    return bool(m and m.group(1) in _ADMISSIBLE)


# --- translating ---------------------------------------------------------------------------------


class _Timeout(Exception):
    pass


@contextlib.contextmanager
def _wall_clock_limit(seconds: float | None):
    """Raise `_Timeout` in this thread after `seconds` (main thread only: signals need it)."""
    if seconds is None or threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_alarm(signum: int, frame: Any) -> None:
        raise _Timeout

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


class _FastDownwardTranslator:
    """The real translator, in-process. It keeps its options and counters in module globals and
    prints progress to stdout, so calls are serialised and stdout is captured."""

    def __init__(self, domain_text: str, invariant_candidates: int = DEFAULT_INVARIANT_CANDIDATES) -> None:
        from fast_downward.translate import main as translate_main
        from fast_downward.translate import normalize, options
        from fast_downward.translate.pddl_parser import lisp_parser, parsing_functions

        self._main = translate_main
        self._normalize = normalize
        self._lisp = lisp_parser
        self._parsing = parsing_functions
        self._options_module = options
        # The translator's defaults, as its command line would set them; never read from sys.argv.
        self._options = options.parse_args(["domain.pddl", "problem.pddl", "--invariant-generation-max-candidates",
                                            str(invariant_candidates)])
        self._domain_lisp = self._parse_lisp(domain_text, "domain")

    def _parse_lisp(self, text: str, what: str) -> list:
        from fast_downward.translate.pddl_parser import ParseError
        try:
            return self._lisp.parse_nested_list(io.StringIO(text))
        except ParseError as exc:
            raise PlanningError(f"translator cannot parse the {what}: {exc}") from None

    def translate(self, problem_text: str, time_limit: float | None) -> str:
        """SAS text of the task, or raise NoPlanError if the translator proves it unsolvable."""
        from fast_downward.translate.pddl_parser import ParseError
        problem_lisp = self._parse_lisp(problem_text, "problem")
        log = io.StringIO()
        with _translate_lock:
            saved = self._options_module.options
            self._options_module.options = self._options
            try:
                with _wall_clock_limit(time_limit), contextlib.redirect_stdout(log):
                    task = self._parsing.parse_task(self._domain_lisp, problem_lisp)
                    self._normalize.normalize(task)
                    sas_task = self._main.pddl_to_sas(task)
                    out = io.StringIO()
                    sas_task.output(out)
            except _Timeout:
                raise PlanningError(f"translator out of time (limit {time_limit:g} s)") from None
            except MemoryError:
                raise PlanningError("translator out of memory") from None
            except ParseError as exc:
                raise PlanningError(f"translator input error: {_one_line(str(exc))}") from None
            except SystemExit as exc:
                raise PlanningError(f"translator failed: {_one_line(str(exc))}") from None
            finally:
                self._options_module.options = saved
        if "Generating unsolvable task" in log.getvalue():
            raise NoPlanError("no plan: " + _NO_PLAN[10])
        return out.getvalue()


class _DirectTranslator:
    """SAS straight from our relaxed grounding: one binary variable per reachable atom that some
    action adds or deletes, or that the goal names; the other reachable atoms are in init and
    never change, so they are dropped (and with them the preconditions on them)."""

    def __init__(self, domain: Domain) -> None:
        self._domain = domain

    def translate(self, objects: Sequence[str], init: frozenset[Atom],
                  goal: frozenset[Atom]) -> str:
        task = ground_task(self._domain, objects, init)
        missing = [g for g in sorted_atoms(goal) if g not in task.reachable]
        if missing:
            raise _unreachable_error(missing)
        changing = {a for g in task.actions for a in g.add | g.delete}
        atoms = sorted_atoms(a for a in task.reachable if a in changing or a in goal)
        index = {a: i for i, a in enumerate(atoms)}
        out = ["begin_version", "3", "end_version", "begin_metric", "0", "end_metric",
               str(len(atoms))]
        for i, a in enumerate(atoms):
            text = f"{a[0]}({', '.join(a[1:])})"
            out += ["begin_variable", f"var{i}", "-1", "2", f"Atom {text}",
                    f"NegatedAtom {text}", "end_variable"]
        out += ["0", "begin_state"]
        out += ["0" if a in init else "1" for a in atoms]
        out += ["end_state", "begin_goal", str(len(goal))]
        out += [f"{index[g]} 0" for g in sorted(goal, key=index.__getitem__)]
        out += ["end_goal"]
        operators = []
        for g in task.actions:
            # A precondition without a variable never changes and was reachable: always true.
            pre = {index[a]: 0 for a in g.pre if a in index}
            # PDDL semantics: when an atom is both added and deleted, the add wins.
            post = {index[a]: 1 for a in g.delete if a in index and a not in g.add}
            post.update({index[a]: 0 for a in g.add if a in index})
            post = {v: val for v, val in post.items() if pre.get(v) != val}
            if not post:
                continue
            prevail = sorted((v, val) for v, val in pre.items() if v not in post)
            op = ["begin_operator", " ".join((g.name, *g.args)), str(len(prevail))]
            op += [f"{v} {val}" for v, val in prevail]
            op.append(str(len(post)))
            op += [f"0 {v} {pre.get(v, -1)} {val}" for v, val in sorted(post.items())]
            op += ["1", "end_operator"]
            operators.append("\n".join(op))
        out.append(str(len(operators)))
        out += operators
        out.append("0")
        return "\n".join(out) + "\n"


def _unreachable_error(missing: Sequence[Atom]) -> NoPlanError:
    return NoPlanError("no plan: unreachable goal predicates: "
                       + " ".join(format_fact(a) for a in missing))


def _one_line(text: str) -> str:
    return " ".join(text.split())


# --- the planner ---------------------------------------------------------------------------------


class Planner:
    """Fast Downward over one domain, built once and called per initial state.

    Args:
        domain: the domain, or its PDDL text (the subset `symbolctl.formats.pddl` writes).
        alias: a Fast Downward driver alias, e.g. `seq-opt-lmcut` (the default), `lama-first`.
        search: a raw `--search` string, e.g. `astar(blind())`; exclusive with `alias`.
        translator: `fast-downward` (default) or `direct` (see the module docstring).
        translate_time_limit, search_time_limit: seconds of wall-clock time, or None. The
            translate limit applies to the `fast-downward` translator (enforced by SIGALRM, so
            only when planning from the main thread); the direct one takes milliseconds.
        memory_limit_mb: address-space limit of the search process, or None.
        invariant_candidates: the Fast Downward translator's `--invariant-generation-max-candidates`
            (see `DEFAULT_INVARIANT_CANDIDATES`).
        binary: the `downward` binary (default: the up-fast-downward wheel's).
    """

    def __init__(self, domain: Domain | str, *, alias: str | None = None,
                 search: str | None = None, translator: str = DEFAULT_TRANSLATOR,
                 translate_time_limit: float | None = None,
                 search_time_limit: float | None = None,
                 memory_limit_mb: int | None = None,
                 invariant_candidates: int = DEFAULT_INVARIANT_CANDIDATES,
                 binary: str | os.PathLike[str] | None = None) -> None:
        if isinstance(domain, str):
            self.domain_text = domain
            self.domain = parse_domain(domain)
        else:
            self.domain = domain
            self.domain_text = domain_pddl(domain)
        if alias is not None and search is not None:
            raise ConfigError("give a Fast Downward alias or a search string, not both")
        if translator not in TRANSLATORS:
            raise ConfigError(f"unknown translator {translator!r}; known: {', '.join(TRANSLATORS)}")
        for name, limit in (("translate time limit", translate_time_limit),
                            ("search time limit", search_time_limit),
                            ("memory limit", memory_limit_mb)):
            if limit is not None and not limit > 0:
                raise ConfigError(f"{name} must be positive, got {limit}")
        if search is not None:
            self.search_options = ["--search", search]
            self.optimal = _is_optimal(search)
            self.name = f"fast-downward --search {search}"
        else:
            alias = alias or DEFAULT_ALIAS
            self.search_options = (["--search", DEFAULT_SEARCH] if alias == DEFAULT_ALIAS
                                   else alias_search_options(alias))
            self.optimal = alias.startswith("seq-opt")
            self.name = f"fast-downward {alias}"
        self.translator = translator
        self.translate_time_limit = translate_time_limit
        self.search_time_limit = search_time_limit
        self.memory_limit_mb = memory_limit_mb
        self.binary = Path(binary) if binary is not None else downward_binary()
        if translator == "direct":
            self._direct = _DirectTranslator(self.domain)
        else:
            self._fd = _FastDownwardTranslator(self.domain_text, invariant_candidates)
        self._names = {n.lower(): n for n in self.domain.constants}

    def problem(self, objects: Sequence[str], init: Iterable[Atom], goal: Iterable[Atom],
                name: str = "task") -> Problem:
        """The problem for this domain; objects that are domain constants are left out."""
        constants = {c.lower() for c in self.domain.constants}
        problem = Problem(name, self.domain.name,
                          tuple(o for o in objects if o.lower() not in constants),
                          frozenset(init), frozenset(goal))
        check_problem(problem, self.domain)
        return problem

    def problem_text(self, objects: Sequence[str], init: Iterable[Atom], goal: Iterable[Atom],
                     name: str = "task") -> str:
        """`problem.pddl` for these objects, initial state and goal."""
        return problem_pddl(self.problem(objects, init, goal, name))

    def plan(self, objects: Sequence[str], init: Iterable[Atom],
             goal: Iterable[Atom]) -> PlanResult:
        """Plan from `init` to `goal`.

        Raises:
            NoPlanError: the goal cannot be reached (the message names unreachable goal atoms
                when the relaxed analysis finds them).
            PlanningError: time or memory limit, crash, missing binary, unsupported input.
        """
        return self.plan_problem(self.problem(objects, init, goal))

    def plan_problem(self, problem: Problem) -> PlanResult:
        """Plan for an already built `Problem` of this domain."""
        start = time.perf_counter()
        check_problem(problem, self.domain)
        if self.translator == "direct":
            sas = self._direct.translate(problem.objects, problem.init, problem.goal)
        else:
            try:
                sas = self._fd.translate(problem_pddl(problem), self.translate_time_limit)
            except NoPlanError:
                missing = unreachable_goals(self.domain, problem.objects, problem.init,
                                            problem.goal)
                if missing:
                    raise _unreachable_error(missing) from None
                raise
        translated = time.perf_counter()
        raw = self._search(sas)
        done = time.perf_counter()
        names = {**self._names, **{o.lower(): o for o in problem.objects}}
        actions, cost = self._parse_plan(raw, names)
        return PlanResult(actions, cost, self.optimal, (translated - start) * 1e3,
                          (done - translated) * 1e3, (done - start) * 1e3, self.name, raw)

    def _search(self, sas: str) -> str:
        """Run `downward` on the SAS text in a temporary directory; the plan file's text."""
        with tempfile.TemporaryDirectory(prefix="symbolctl-fd-") as tmp:
            cmd = [str(self.binary), *self.search_options, "--internal-plan-file", "sas_plan"]
            try:
                proc = subprocess.Popen(cmd, cwd=tmp, stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                        text=True)
            except FileNotFoundError:
                raise PlanningError(f"Fast Downward search binary not found: {self.binary}"
                                    ) from None
            except OSError as exc:
                raise PlanningError(f"cannot run the Fast Downward search binary {self.binary}: "
                                    f"{exc.strerror or exc}") from None
            self._limit(proc.pid)
            try:
                stdout, stderr = proc.communicate(sas, timeout=self.search_time_limit)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()
                raise PlanningError(f"search out of time (limit {self.search_time_limit:g} s)"
                                    ) from None
            except BrokenPipeError:
                stdout, stderr = proc.communicate()
            code = proc.returncode
            if code in _PLAN_FOUND:
                plans = sorted(Path(tmp).glob("sas_plan*"), key=lambda p: natural_plan_key(p.name))
                if not plans:
                    raise PlanningError("Fast Downward reported success but wrote no plan")
                return plans[-1].read_text(encoding="utf-8")
        if code in _NO_PLAN:
            raise NoPlanError("no plan: " + _NO_PLAN[code])
        if code in (22, 24) and self.memory_limit_mb:
            raise PlanningError(f"{_FAILURES[code]} (limit {self.memory_limit_mb} MB)")
        if code in (23, 24) and self.search_time_limit:
            raise PlanningError(f"{_FAILURES[code]} (limit {self.search_time_limit:g} s)")
        if code in _FAILURES:
            detail = _last_line(stderr) or _last_line(stdout)
            raise PlanningError(f"Fast Downward: {_FAILURES[code]}" + (f": {detail}" if detail
                                                                        else ""))
        if code < 0:
            raise PlanningError(f"Fast Downward search crashed: killed by "
                                f"{signal.Signals(-code).name}")
        raise PlanningError(f"Fast Downward search failed with exit code {code}: "
                            f"{_last_line(stderr) or _last_line(stdout)}")

    def _limit(self, pid: int) -> None:
        """Limits on the child, set before it reads its input (so before it allocates much):
        CPU seconds (a backstop: the wall-clock limit is in `communicate`) and address space."""
        if self.search_time_limit is not None:
            seconds = math.ceil(self.search_time_limit) + 1
            resource.prlimit(pid, resource.RLIMIT_CPU, (seconds, seconds + 1))
        if self.memory_limit_mb is not None:
            limit = int(self.memory_limit_mb) * 1024 * 1024
            resource.prlimit(pid, resource.RLIMIT_AS, (limit, limit))

    def _parse_plan(self, text: str, names: dict[str, str]) -> tuple[list[tuple[str, ...]], int]:
        actions: list[tuple[str, ...]] = []
        cost = None
        for line in text.splitlines():
            line = line.strip()
            if line.startswith(";"):
                m = re.search(r"cost\s*=\s*(\d+)", line)
                cost = int(m.group(1)) if m else cost
            elif line:
                parts = line.strip("()").split()
                action = self.domain.action(parts[0])
                try:
                    args = tuple(names[a.lower()] for a in parts[1:])
                except KeyError as exc:
                    raise PlanningError(f"plan step {line}: unknown object {exc}") from None
                actions.append((action.name, *args))
        return actions, cost if cost is not None else len(actions)


def natural_plan_key(name: str) -> tuple[int, str]:
    """`sas_plan` < `sas_plan.1` < `sas_plan.2` < `sas_plan.10` (anytime searches number them)."""
    suffix = name.rpartition(".")[2]
    return (int(suffix) if suffix.isdigit() else 0, name)


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return lines[-1] if lines else ""


# --- unified-planning: other engines and validation ----------------------------------------------


def _up_problem(domain_text: str, problem_text: str) -> Any:
    from unified_planning.io import PDDLReader
    try:
        return PDDLReader().parse_problem_string(domain_text, problem_text)
    except Exception as exc:  # its parser raises many types; the message is what matters
        raise PlanningError(f"unified-planning cannot read the PDDL: {_one_line(str(exc))}"
                            ) from None


def plan_with_unified_planning(domain_text: str, problem_text: str, engine_name: str,
                               timeout: float | None = None) -> PlanResult:
    """Plan with any installed unified-planning engine (`symbolctl plan --engine up:NAME`).

    Note: `fast-downward-opt` reports SOLVED_SATISFICING unless the problem has a plan-length
    metric, so `optimal` is set from the engine's name for the Fast Downward engines.
    """
    start = time.perf_counter()
    import unified_planning.shortcuts as ups
    from unified_planning.engines import PlanGenerationResultStatus as Status

    problem = _up_problem(domain_text, problem_text)
    ups.get_environment().credits_stream = None
    try:
        engine = ups.OneshotPlanner(name=engine_name)
    except Exception as exc:
        raise PlanningError(f"unified-planning engine {engine_name!r}: {_one_line(str(exc))}"
                            ) from None
    solve_start = time.perf_counter()
    with engine:
        result = engine.solve(problem, timeout=timeout)
    done = time.perf_counter()
    if result.status in (Status.UNSOLVABLE_PROVEN, Status.UNSOLVABLE_INCOMPLETELY):
        raise NoPlanError(f"no plan: {engine_name} reports {result.status.name}")
    if result.plan is None:
        raise PlanningError(f"unified-planning engine {engine_name}: {result.status.name}")
    actions = [(ai.action.name, *(str(p) for p in ai.actual_parameters))
               for ai in result.plan.actions]
    optimal = result.status == Status.SOLVED_OPTIMALLY or engine_name == "fast-downward-opt"
    return PlanResult(actions, len(actions), optimal, (solve_start - start) * 1e3,
                      (done - solve_start) * 1e3, (done - start) * 1e3, f"up:{engine_name}",
                      "\n".join("(" + " ".join(a) + ")" for a in actions) + "\n")


def validate_plan(domain_text: str, problem_text: str,
                  actions: Sequence[Sequence[str]]) -> tuple[bool, str]:
    """Check a plan with unified-planning's sequential plan validator.

    Returns:
        (True, "") if the plan is executable and reaches the goal, else (False, the reason).
    """
    import unified_planning.shortcuts as ups
    from unified_planning.engines.plan_validator import SequentialPlanValidator
    from unified_planning.plans import ActionInstance, SequentialPlan

    problem = _up_problem(domain_text, problem_text)
    up_actions = {a.name.lower(): a for a in problem.actions}
    up_objects = {o.name.lower(): o for o in problem.all_objects}
    steps = []
    for i, step in enumerate(actions, start=1):
        name, *args = step
        if name.lower() not in up_actions:
            return False, f"step {i}: unknown action {name}"
        unknown = [a for a in args if a.lower() not in up_objects]
        if unknown:
            return False, f"step {i}: unknown object {unknown[0]}"
        try:
            steps.append(ActionInstance(up_actions[name.lower()],
                                        [up_objects[a.lower()] for a in args]))
        except Exception as exc:
            return False, f"step {i}: {_one_line(str(exc))}"
    ups.get_environment().credits_stream = None
    with SequentialPlanValidator() as validator:
        result = validator.validate(problem, SequentialPlan(steps))
    if result.status.name == "VALID":
        return True, ""
    reason = result.reason.name.lower().replace("_", " ") if result.reason else "invalid"
    if result.inapplicable_action is not None:
        reason += f": {result.inapplicable_action}"
    return False, reason
